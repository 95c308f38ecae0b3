// osimskin: OpenSim simulations as animated human skin. One executable, subcommands.
// Exit codes: 0 success, 2 bad input (the message names the file, the place and what was
// expected), 1 internal failure.
#include <cstdio>
#include <exception>
#include <iostream>

#include "osimskin/app/app.hpp"
#include "osimskin/core/error.hpp"

#ifndef OSIMSKIN_VERSION
#define OSIMSKIN_VERSION "0"
#endif

namespace osimskin::app {

void say(const GlobalOptions& g, const std::string& line) {
  if (!g.quiet && !g.json) std::cout << line << '\n';
}

void warn(const GlobalOptions& g, const std::string& line) {
  if (!g.quiet) std::cerr << "warning: " << line << '\n';
}

// Names from a file may hold bytes that are not UTF-8: replaced (U+FFFD), never an exception.
void print_json(const nlohmann::json& j) {
  std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
}

}  // namespace osimskin::app

int main(int argc, char** argv) {
  using namespace osimskin;
  CLI::App app{"osimskin " OSIMSKIN_VERSION ": OpenSim models and motions as animated human skin", "osimskin"};
  app.set_version_flag("--version", OSIMSKIN_VERSION);
  app.require_subcommand(1);
  app::GlobalOptions g;
  app.add_option("--data", g.data_dir,
                 "Shared data folder (default: $OSIMSKIN_DATA, else ../shared/data beside the repository)");
  app.add_option("--geometry", g.geometry_dirs, "Extra folder(s) to search for bone meshes");
  app.add_flag("-q,--quiet", g.quiet, "Print nothing but errors");
  app.add_flag("--json", g.json, "Print a machine-readable JSON summary on stdout");
  app.fallthrough();
  app::add_info(app, g);
  app::add_kinematics(app, g);
  app::add_muscles(app, g);
  app::add_demo(app, g);
  app::add_ik(app, g);
  app::add_fit(app, g);
  app::add_export(app, g);
  app::add_quality(app, g);
  app::add_render(app, g);
  app::add_view(app, g);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // The same prefix as every other error; the words may quote what was typed, escaped.
    std::cerr << "osimskin: error: " << printable(e.what()) << "\nRun with --help for more information.\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "osimskin: error: " << e.what() << '\n';  // already printable
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "osimskin: internal error: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "osimskin: internal error: " << printable(e.what()) << '\n';
    return 1;
  }
  return 0;
}
