// The self-contained web page: the page template built from web/ (three.js and our player
// bundled into one HTML file by `npm run build`) with an exported .glb embedded as base64, so
// the file opens offline in any browser.
//
// The template holds two placeholders, each exactly once: @@OSIMSKIN_TITLE@@ (HTML text) and
// @@OSIMSKIN_GLB_BASE64@@ (inside <script id="osimskin-glb" type="application/octet-stream">).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace osimskin::exporter {

inline constexpr std::string_view kGlbPlaceholder = "@@OSIMSKIN_GLB_BASE64@@";
inline constexpr std::string_view kTitlePlaceholder = "@@OSIMSKIN_TITLE@@";

// The page template to use, in this order: `explicit_path` (--page-template) when not empty,
// $OSIMSKIN_WEB_PAGE when set, `built_in` (the build tree's web/osimskin-page.html, compiled in)
// when not empty. Returns the first of these that is named, or nothing; the caller checks it
// exists (and says how to build it).
std::optional<std::filesystem::path> page_template_path(const std::filesystem::path& explicit_path,
                                                        std::string_view built_in);

// Reads and checks a template: InputError naming the file when it is missing, unreadable, or
// lacks a placeholder (a template from another build).
std::string read_page_template(const std::filesystem::path& file);

// The page: the template with the title (HTML-escaped) and the glb (base64) filled in.
std::string fill_page(std::string_view page_template, std::string_view glb, std::string_view title);

}  // namespace osimskin::exporter
