// The glTF and web page export, shared by `osimskin export` and `osimskin demo`.
#pragma once

#include <filesystem>
#include <string>

#include "osimskin/app/app.hpp"
#include "osimskin/app/input_options.hpp"

namespace osimskin::app {

struct ExportArgs : InputArgs {
  std::filesystem::path out, bones, page_template;
  bool bones_given = false;
  std::string form;      // skinned | baked; default by output type
  std::string compress;  // none | meshopt; default by form
  std::string frames;    // FROM:TO motion rows
  std::string muscles;   // --muscles a,b,c
  std::string colour_mode = "map", colour_map = "heat", intensity_scale = "force";
  std::string title;
  double fps = 30.0;
  long max_frames = 240;
  long frame = 0;
  bool muscle_lines = false, no_colour_fallback = false, falloff = false;
};

// Writes a.out as .glb/.gltf (html false) or as a self-contained .html page (html true).
void run_gltf_export(const ExportArgs& a, const GlobalOptions& g, bool html);

}  // namespace osimskin::app
