// Loading shared by the subcommands, with the warnings they print.
#pragma once

#include <filesystem>
#include <initializer_list>

#include "osimskin/app/app.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::app {

// A named path on the command line: the option or argument it came from, and the path.
struct NamedPath {
  const char* name;
  const std::filesystem::path& path;
};

// Refuses (InputError, exit 2) an output that is one of the inputs, or two outputs on one file,
// before anything is read or written: comparing resolved paths (symbolic links followed, `..`
// folded) and, for files that exist, the file itself (a hard link is the same file). Empty paths
// are not given and pass.
void check_output_paths(std::initializer_list<NamedPath> inputs, std::initializer_list<NamedPath> outputs);

// Reads a model and, when `scale_set` is not empty, applies that ScaleSet to it.
osim::Model load_model(const std::filesystem::path& model, const std::filesystem::path& scale_set);

// Reads a motion for `model`; reports the degrees/radians decision and what did not match.
osim::Motion load_motion(const osim::Model& model, const std::filesystem::path& motion, bool degrees, bool radians,
                         const GlobalOptions& g);

}  // namespace osimskin::app

#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::app {

// The fitted body for `model`: read from `fit_file` when given (checked against the model),
// else fitted now with the named template and cached (in the template cache folder, keyed by
// the model file's contents, the scale set and the template) for the next command on the same
// model. With `subdivide`, one level of Loop subdivision (deform/subdivide_body.hpp) is applied after
// reading or fitting; the cache keeps the fit as fitted.
fit::FittedBody load_or_fit(const osim::Model& model, const std::filesystem::path& model_file,
                            const std::filesystem::path& scale_set, const std::filesystem::path& fit_file,
                            const std::string& template_name, const GlobalOptions& g, bool subdivide = false);

// The --subdivide flag, one wording for every command that deforms the fitted body.
CLI::Option* add_subdivide_flag(CLI::App& cmd, bool& subdivide);

// The --volume option (deform/skin_deformer.hpp VolumeMode), for every command that deforms.
CLI::Option* add_volume_option(CLI::App& cmd, std::string& volume);
// The --contact option (deform/skin_deformer.hpp ContactMode), beside --volume.
CLI::Option* add_contact_option(CLI::App& cmd, std::string& contact);

// How muscle activity colours the skin (muscle/intensity.hpp, muscle/colour.hpp), for `render`
// and `view`.
template <typename Args>
void add_muscle_colour_options(CLI::App& cmd, Args& a) {
  cmd.add_option("--muscles", a.muscles, "Show only these muscles (comma-separated names, * wildcards)");
  cmd.add_option("--colour-mode", a.colour_mode, "map (perceptual colour map) or paper (red channel, as BASH)")
      ->check(CLI::IsMember({"map", "paper"}))
      ->capture_default_str();
  cmd.add_option("--colour-map", a.colour_map, "heat or yellow-blue")->capture_default_str();
  cmd.add_option("--scale", a.scale, "force (eq. 5, newtons) or activation")
      ->check(CLI::IsMember({"force", "activation"}))
      ->capture_default_str();
  cmd.add_option("--max-measure", a.max_measure, "C_maxMeasure: the force shown at full colour, N")
      ->capture_default_str();
  cmd.add_option("--max-dist", a.max_dist, "C_maxDist: a muscle's area reaches this far from its path, m")
      ->capture_default_str();
  cmd.add_flag("--falloff", a.falloff, "Fade a muscle's area smoothly with distance instead of a hard edge");
}

// --scale-set, --degrees and --radians: how the model and the motion are read.
template <typename Args>
void add_model_reading_options(CLI::App& cmd, Args& a) {
  cmd.add_option("--scale-set", a.scale_set, "Apply an OpenSim ScaleSet to the model first");
  cmd.add_flag("--degrees", a.degrees, "The motion's angles are degrees, whatever its header says");
  cmd.add_flag("--radians", a.radians, "The motion's angles are radians, whatever its header says");
}

}  // namespace osimskin::app

namespace osimskin::app {

// Writes a skin (vertices V x 3, triangles F x 3) as an OBJ with one object "skin" (atomically).
void write_skin_obj(const std::filesystem::path& file, const MatrixX3dR& vertices, const MatrixX3iR& triangles,
                    const std::string& comment);

}  // namespace osimskin::app

#include <span>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/io/storage.hpp"

namespace osimskin::app {

// An OpenSim BodyKinematics position table for `frames` rows: per body <body>_X/_Y/_Z (m) and
// _Ox/_Oy/_Oz (body-fixed XYZ, deg), then center_of_mass_X/_Y/_Z; times not set.
io::Table body_kinematics_table(const osim::Model& model, std::size_t frames);

// Fills one row from the bodies' transforms in ground: mass centres (or origins) and angles.
void set_body_kinematics_row(const osim::Model& model, std::span<const RigidTransform> x_gb, bool origins,
                             io::Table& table, Eigen::Index row);

}  // namespace osimskin::app
