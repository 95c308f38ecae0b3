#include "osimskin/export/web_page.hpp"

#include <cstdlib>

#include "osimskin/core/error.hpp"
#include "osimskin/export/gltf_document.hpp"
#include "osimskin/io/mesh.hpp"

namespace osimskin::exporter {

std::optional<std::filesystem::path> page_template_path(const std::filesystem::path& explicit_path,
                                                        std::string_view built_in) {
  if (!explicit_path.empty()) return explicit_path;
  if (const char* env = std::getenv("OSIMSKIN_WEB_PAGE"); env && *env) return std::filesystem::path(env);
  if (!built_in.empty()) return std::filesystem::path(built_in);
  return std::nullopt;
}

std::string read_page_template(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw InputError(
        file.string(), "",
        "the web page template is not built (run `scripts/web-build.sh`, or `npm ci && npm run build` in web/, "
        "or build the osimskin_web target; or pass --page-template FILE)");
  }
  std::string t = io::read_file_bytes(file);
  for (const auto placeholder : {kGlbPlaceholder, kTitlePlaceholder}) {
    if (t.find(placeholder) == std::string::npos) {
      throw InputError(file.string(), "", fmt::format("not an osimskin page template: no {} in it", placeholder));
    }
  }
  return t;
}

std::string fill_page(std::string_view page_template, std::string_view glb, std::string_view title) {
  std::string escaped;
  for (const char c : title) {
    switch (c) {
      case '&': escaped += "&amp;"; break;
      case '<': escaped += "&lt;"; break;
      case '>': escaped += "&gt;"; break;
      case '"': escaped += "&quot;"; break;
      default: escaped += c;
    }
  }
  std::string page(page_template);
  // Title first: the base64 text cannot contain '@', so the glb cannot fake a placeholder.
  if (const auto at = page.find(kTitlePlaceholder); at != std::string::npos)
    page.replace(at, kTitlePlaceholder.size(), escaped);
  if (const auto at = page.find(kGlbPlaceholder); at != std::string::npos)
    page.replace(at, kGlbPlaceholder.size(), gltf::base64(glb));
  return page;
}

}  // namespace osimskin::exporter
