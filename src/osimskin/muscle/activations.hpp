// Muscle activations from every source an OpenSim user has, matched to a model's muscles:
//   Static Optimization results     bare muscle names (then reserve actuators, which match nothing)
//   CMC and forward-simulation states  <muscle>.activation (other <muscle>.<state> columns skipped)
//   Moco solutions and 4.x tables   /forceset/<muscle>/activation
//   controls and excitations        <muscle>.excitation, /forceset/<muscle>, or bare names in a
//                                   file whose name or title says "control" or "excitation":
//                                   accepted, with a warning that they are excitations
// Activation columns win over excitation columns in a file that has both (a Moco solution).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/io/storage.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::muscle {

struct Activations {
  std::filesystem::path file;
  bool excitations = false;    // the values are excitations, shown as activations
  std::string source;          // the naming style recognised, in words
  std::vector<double> time;    // the file's times, s
  Eigen::MatrixXd values;      // rows x model.muscles.size(): the file's values, NaN where a muscle has no column
  std::vector<int> column_of;  // per muscle: the table column used, -1 if none
  std::vector<std::string> matched_muscles;
  std::vector<std::string> missing_muscles;    // muscles of the model with no column
  std::vector<std::string> unmatched_columns;  // columns that name no muscle (reserve actuators...)
  std::vector<std::string> warnings;
};

// InputError naming the file when no column matches a muscle of the model (an activation file
// for another model) or the model has no muscles.
Activations activations_from_table(const osim::Model& model, const io::Table& table);
Activations read_activations(const osim::Model& model, const std::filesystem::path& file);

// Activations on the motion's time grid, frames x muscles, every value in [0, 1]: linear in time
// inside the file's time range; zero outside it (not the nearest value) and for muscles with no
// column; NaN zeroed and out-of-range values clamped, all counted. The warnings name both time
// ranges (the activations' and the motion's) when motion frames fall outside the file's.
struct ResampledActivations {
  Eigen::MatrixXd a;               // times.size() x muscles
  std::size_t frames_outside = 0;  // motion frames outside the activation file's time range
  std::size_t nan_values = 0;
  std::size_t clamped_values = 0;
  std::vector<std::string> warnings;
};
ResampledActivations resample_activations(const Activations& activations, const std::vector<double>& times);

}  // namespace osimskin::muscle
