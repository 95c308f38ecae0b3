// The osimskin command line: shared options and the subcommands' entry points.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace osimskin::app {

struct GlobalOptions {
  std::optional<std::filesystem::path> data_dir;     // --data
  std::vector<std::filesystem::path> geometry_dirs;  // --geometry
  bool quiet = false;
  bool json = false;
};

// Prints a line on stdout unless --quiet or --json (JSON goes alone on stdout).
void say(const GlobalOptions& g, const std::string& line);
// Prints a warning on stderr unless --quiet.
void warn(const GlobalOptions& g, const std::string& line);
// Prints JSON on stdout (pretty, one object).
void print_json(const nlohmann::json& j);

void add_info(CLI::App& app, GlobalOptions& g);
void add_kinematics(CLI::App& app, GlobalOptions& g);
void add_muscles(CLI::App& app, GlobalOptions& g);
void add_demo(CLI::App& app, GlobalOptions& g);
void add_ik(CLI::App& app, GlobalOptions& g);
void add_fit(CLI::App& app, GlobalOptions& g);
void add_export(CLI::App& app, GlobalOptions& g);
void add_quality(CLI::App& app, GlobalOptions& g);
void add_render(CLI::App& app, GlobalOptions& g);
void add_view(CLI::App& app, GlobalOptions& g);

}  // namespace osimskin::app
