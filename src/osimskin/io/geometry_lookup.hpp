// Finding the mesh file a model's <mesh_file> names, the way OpenSim does.
//
// Reference: OpenSim's ModelVisualizer::findGeometryFile (opensim-core,
// OpenSim/Simulation/Model/ModelVisualizer.cpp): an absolute name is used as it is; a relative
// one is tried in the model's folder, then in its Geometry/ subfolder, then in each geometry
// search path, the installation's Geometry folder last.
//
// Search order for a relative mesh_file (backslashes are read as folder separators, for
// models written on Windows), first pass with exact names:
//   1. model_dir / mesh_file
//   2. model_dir / "Geometry" / mesh_file
//   3. each of extra_dirs / mesh_file, in the order given (--geometry DIR)
//   4. data_dir / "opensim-models" / "Geometry" / mesh_file (skipped when data_dir is empty)
// then, only if nothing matched exactly, a second pass over the same candidates in the same
// order that matches the file name case-insensitively within its folder (models written on
// Windows often differ in case from the files on disk; when several names match, the
// alphabetically first wins). Folder components are never case-folded. An absolute mesh_file
// is tried as it is and then case-insensitively in its folder; nothing else.
//
// The extension is never substituted: OpenSim models often name a .vtp that exists only as
// .obj or .stl (or the reverse), and that is reported as not found, not silently replaced.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace osimskin::io {

// The full path of the first existing regular file in the order above, or nullopt.
std::optional<std::filesystem::path> find_geometry_file(const std::string& mesh_file,
                                                        const std::filesystem::path& model_dir,
                                                        const std::vector<std::filesystem::path>& extra_dirs,
                                                        const std::filesystem::path& data_dir);

// The candidate paths of the first pass, in order (for "not found; tried ..." messages).
std::vector<std::filesystem::path> geometry_candidates(const std::string& mesh_file,
                                                       const std::filesystem::path& model_dir,
                                                       const std::vector<std::filesystem::path>& extra_dirs,
                                                       const std::filesystem::path& data_dir);

}  // namespace osimskin::io
