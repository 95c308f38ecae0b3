// Loading shared by the subcommands, with the warnings they print.
#pragma once

#include <filesystem>

#include "osimskin/app/app.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::app {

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
// model. With `subdivide`, one level of Loop subdivision (deform/subdivide.hpp) is applied after
// reading or fitting; the cache keeps the fit as fitted.
fit::FittedBody load_or_fit(const osim::Model& model, const std::filesystem::path& model_file,
                            const std::filesystem::path& scale_set, const std::filesystem::path& fit_file,
                            const std::string& template_name, const GlobalOptions& g, bool subdivide = false);

// The --subdivide flag, one wording for every command that deforms the fitted body.
CLI::Option* add_subdivide_flag(CLI::App& cmd, bool& subdivide);

}  // namespace osimskin::app

namespace osimskin::app {

// Writes a skin (vertices V x 3, triangles F x 3) as an OBJ with one object "skin" (atomically).
void write_skin_obj(const std::filesystem::path& file, const fit::MatrixX3dR& vertices, const fit::MatrixX3iR& triangles,
                    const std::string& comment);

// Deforms the fitted body to coordinates q with "lbs", "dqs" or "scape"; returns the method as
// run (for scape, with the source of its deformation gradients).
std::string deform_frame(const osim::Model& model, const fit::FittedBody& body, const double* q, const std::string& method,
                         fit::MatrixX3dR& out);

}  // namespace osimskin::app

#include <span>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/io/storage.hpp"

namespace osimskin::app {

// An OpenSim BodyKinematics position table for `frames` rows: per body <body>_X/_Y/_Z (m) and
// _Ox/_Oy/_Oz (body-fixed XYZ, deg), then center_of_mass_X/_Y/_Z; times not set.
io::Table body_kinematics_table(const osim::Model& model, std::size_t frames);

// Fills one row from the bodies' transforms in ground: mass centres (or origins) and angles.
void set_body_kinematics_row(const osim::Model& model, std::span<const RigidTransform> x_gb, bool origins, io::Table& table,
                             Eigen::Index row);

}  // namespace osimskin::app
