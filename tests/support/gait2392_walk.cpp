#include "support/gait2392_walk.hpp"

#include <string>

#include "osimskin/fit/fit.hpp"
#include "osimskin/osim/model.hpp"
#include "support/test_data.hpp"

namespace osimskin::test {

const FittedWalk& fitted_gait2392_walk() {
  static const FittedWalk walk = [] {
    FittedWalk w;
    w.model_file = data(std::string(kGait2392Walk) + "subject01_simbody_adjusted_StaticOp.osim");
    w.model = osim::read_model(w.model_file);
    w.motion = osim::read_motion(w.model, data(std::string(kGait2392Walk) + "subject01_walk1_Kinematics.sto"));
    fit::FitOptions options;
    options.data_dir = data_dir();
    options.cache_dir = std::filesystem::temp_directory_path() / "osimskin-tests-cache";
    w.body = fit::fit_body(w.model, options).body;
    return w;
  }();
  return walk;
}

}  // namespace osimskin::test
