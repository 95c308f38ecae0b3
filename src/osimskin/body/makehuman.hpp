// The MakeHuman hm08 body (CC0) as a shape space: the assets read once (base mesh, skeleton,
// skin weights, macro and measure targets), and their instantiation for given slider values as
// a BodyTemplate in OpenSim units and axes.
//
// Asset facts (see shared/docs/makehuman-template.md): base.obj has 19 158 vertices in
// decimetres, Y up, face toward +Z, subject's left at +X; the group `body` (vertices 0..13379,
// 13 378 quads) is the closed skin, everything else is helper geometry (joint cubes, eyes,
// teeth, clothes proxies). Targets move all 19 158 vertices, joints are means of vertices
// (mostly joint-cube corners), so the skeleton follows any shape change.
//
// OpenSim frame: p_osim [m] = 0.1 * (z, y, -x) of the MakeHuman point [dm] (a proper rotation
// and a scale, so orientation and cross products carry over).
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "osimskin/body/template.hpp"
#include "osimskin/io/mesh.hpp"

namespace osimskin::body {

// What a target's weight depends on, derived from its file name (-1: not a factor).
struct TargetFactors {
  enum class Kind { universal, ethnic, height, proportions, measure };
  Kind kind = Kind::universal;
  int gender = -1;       // 0 female, 1 male
  int age = -1;          // 0 young, 1 old
  int muscle = -1;       // 0 min, 1 average, 2 max
  int weight = -1;       // 0 min, 1 average, 2 max
  int height = -1;       // 0 min, 1 max
  int proportions = -1;  // 0 uncommon, 1 ideal
  int ethnic = -1;       // 0 african, 1 asian, 2 caucasian
  int measure = -1;      // index into MakeHumanAssets::measure_names
  int direction = 0;     // measure targets: -1 decr, +1 incr
};

// A sparse shape target: entries [first, first + count) of MakeHumanAssets::target_vertices
// (the moved vertices) and of target_deltas (3 offsets per entry, dm, MakeHuman axes), at
// weight 1. The entries of all targets share two arrays so that they load in one piece.
struct ShapeTarget {
  // Path under targets/ without ".target": "macrodetails/universal-female-young-maxmuscle-
  // averageweight", "macrodetails/height/male-old-minmuscle-maxweight-maxheight",
  // "measure/measure-upperleg-height-incr", ...
  std::string name;
  std::size_t first = 0, count = 0;
  TargetFactors factors;  // derived from `name` (not stored in the cache)
};

struct MakeHumanBone {
  std::string name;
  int parent = -1;                       // index into MakeHumanAssets::bones; parents come first
  int head_joint = -1, tail_joint = -1;  // indices into MakeHumanAssets::joint_names
  // The three joints whose plane fixes the bone's roll (default.mhskel `planes`), -1 if none.
  std::array<int, 3> plane_joints{-1, -1, -1};
};

struct MakeHumanAssets {
  MatrixX3dR base_vertices;  // all 19 158 vertices, dm, MakeHuman axes, no target applied
  // The skin: body vertex i is base vertex body_vertices[i] (for hm08: 0..13379, 13 380).
  std::vector<int> body_vertices;
  // The body quads split along their shorter diagonal (measured on the base mesh, so the
  // topology is the same for every shape), indices into body_vertices, outward oriented:
  // 26 756 triangles.
  MatrixX3iR body_triangles;
  // Skeleton joints (326): joint j is the mean of base vertices
  // joint_vertices[joint_offsets[j] .. joint_offsets[j+1]), evaluated after the targets.
  std::vector<std::string> joint_names;
  std::vector<int> joint_offsets{0};
  std::vector<int> joint_vertices;
  std::vector<MakeHumanBone> bones;  // 163, depth-first from the root, children in file order
  SkinWeights weights;               // over body vertices and `bones` (default_weights.mhw)
  // The measure modifiers (modifiers/measurement_modifiers.json, without the "measure-"
  // prefix): "neck-circ", ..., "upperleg-height", ...
  std::vector<std::string> measure_names;
  // Macro targets (universal, ethnic, height, proportions; young and old ages), then measure
  // targets (decr and incr per measure), and their entries (see ShapeTarget).
  std::vector<ShapeTarget> targets;
  std::vector<int> target_vertices;  // indices into base_vertices
  std::vector<float> target_deltas;  // 3 per entry

  std::span<const int> vertices_of(const ShapeTarget& t) const { return {target_vertices.data() + t.first, t.count}; }
  std::span<const float> deltas_of(const ShapeTarget& t) const {
    return {target_deltas.data() + 3 * t.first, 3 * t.count};
  }

  int joint_index(std::string_view name) const;    // -1 if none
  int measure_index(std::string_view name) const;  // -1 if none
};

// Reads the text assets from `makehuman_data_dir` (.../makehuman/makehuman/data):
// 3dobjs/base.obj, rigs/default.mhskel, rigs/default_weights.mhw,
// modifiers/measurement_modifiers.json, and under targets/: the 36 macrodetails/universal-*,
// 12 ethnic, 72 height/* and 72 proportions/* targets for the young and old ages, and
// measure/measure-<m>-{decr,incr} for every measure modifier. (Baby and child targets, where
// present, are not read.) InputError naming the file for a missing or malformed asset, and for
// a skin that is not a closed surface or a body vertex without skin weight.
MakeHumanAssets load_makehuman_assets(const std::filesystem::path& makehuman_data_dir);

// The folder for compiled caches: $XDG_CACHE_HOME/osimskin, else ~/.cache/osimskin, else
// <temp>/osimskin-cache.
std::filesystem::path default_cache_dir();

struct CacheReport {
  enum class Outcome {
    hit,              // read from the cache
    built,            // no cache file yet: read the text assets and wrote one
    rebuilt_stale,    // a source file changed (size or modification time): rebuilt
    rebuilt_corrupt,  // the cache file was truncated, corrupt or of another format: rebuilt
  };
  Outcome outcome = Outcome::hit;
  std::filesystem::path file;  // the cache file
  std::string warning;         // set when the cache could not be written (the assets are still returned)
};

// The assets as load_makehuman_assets reads them, through a compact binary cache
// cache_dir/makehuman-hm08-<hash of the data folder's path>.bin. The cache has a versioned
// header, the size and modification time of every source file, and a checksum of its
// contents; it is rebuilt (and written atomically) when a source changes or when it is
// truncated or corrupt, and never trusted otherwise. A cache that cannot be written is reported
// in `report->warning`, not thrown. Missing sources are InputErrors as for the text load.
// The cache makes the load some twenty times faster (figures in docs/performance.md).
MakeHumanAssets load_makehuman_cached(const std::filesystem::path& makehuman_data_dir,
                                      const std::filesystem::path& cache_dir, CacheReport* report = nullptr);

// MakeHuman's macro sliders (all in [0, 1], 0.5 the default) and measure modifiers.
struct ShapeParameters {
  double gender = 0.5;  // 0 female, 1 male
  double age = 0.5;     // 0.5 = 25 years, 1 = 90 years (below 0.5: see target_weights)
  double muscle = 0.5;
  double weight = 0.5;
  double height = 0.5;
  double proportions = 0.5;
  // Used as given; MakeHuman keeps the three summing to 1. All three 0 (with the other
  // sliders at 0.5 and no measures) is the base mesh with no target applied.
  double african = 1.0 / 3.0, asian = 1.0 / 3.0, caucasian = 1.0 / 3.0;
  // Measure modifier -> value in [-1, 1]: negative applies measure-<m>-decr at weight |v|,
  // positive measure-<m>-incr at weight v. Keys as in MakeHumanAssets::measure_names.
  std::map<std::string, double> measures;
};

// The weight of every target (parallel to assets.targets): the product of the factors its name
// names, with male = g, female = 1 - g; old = 2a - 1 and young = 1 - old for a >= 0.5;
// muscle and weight: max = max(0, 2v - 1), min = max(0, 1 - 2v), average = 1 - max - min;
// height: max = max(0, 2h - 1), min = max(0, 1 - 2h); proportions: ideal = max(0, 2p - 1),
// uncommon = max(0, 1 - 2p); ethnic targets also carry the ethnic value; measures max(0, +-v).
// Only young and old targets exist in the shared data, so for a < 0.5 young = 1 and old = 0
// (MakeHuman would blend in child and baby targets there): the age slider has no effect below
// 0.5. InputError (no file) for a value out of range or an unknown measure.
std::vector<double> target_weights(const MakeHumanAssets& assets, const ShapeParameters& shape);

// All base vertices with the targets applied (dm, MakeHuman axes), helpers included.
MatrixX3dR shaped_vertices(const MakeHumanAssets& assets, const ShapeParameters& shape);

// MakeHuman point [dm] -> OpenSim point [m]: 0.1 * (z, y, -x).
inline Eigen::Vector3d makehuman_to_opensim(const Eigen::Vector3d& p) {
  return 0.1 * Eigen::Vector3d(p.z(), p.y(), -p.x());
}

// The body for `shape`: targets applied to all vertices, joints computed (in the order of
// assets.joint_names), then the skin kept and converted to OpenSim units and axes; bones' head
// and tail are their joints, roll_reference follows MakeHuman's rotation planes (the plane's
// normal n = (p3 - p2) x (p2 - p1) is the bone's x axis; roll_reference = head + |bone| *
// normalize(n x y)); NaN where the plane is degenerate.
BodyTemplate instantiate(const MakeHumanAssets& assets, const ShapeParameters& shape);

// ---- The shape space for least-squares fits ----------------------------------------------
//
// Parameters, in this order: gender, age, muscle, weight, height, proportions, african, asian,
// caucasian, then every measure (named as in assets.measure_names).
std::vector<std::string> shape_parameter_names(const MakeHumanAssets& assets);
Eigen::VectorXd shape_parameter_vector(const MakeHumanAssets& assets, const ShapeParameters& shape);
ShapeParameters shape_parameters_from_vector(const MakeHumanAssets& assets, const Eigen::VectorXd& p);
// The bounds of each parameter ([0, 1] for sliders, [-1, 1] for measures).
Eigen::VectorXd shape_parameter_lower_bounds(const MakeHumanAssets& assets);
Eigen::VectorXd shape_parameter_upper_bounds(const MakeHumanAssets& assets);

// Body-vertex and joint positions (OpenSim, m) as an affine function of the parameter vector
// near `at`: x(p) ~= x(at) + D (p - at). The target weights are piecewise multilinear in the
// sliders, so D is their exact analytic derivative (chain rule through the products), not a
// finite difference; changing one parameter while staying on one side of its kinks (0.5 for
// the sliders, 0 for measures) is exactly linear. At a kink D is the mean of the two one-sided
// derivatives (what central differences give).
struct ShapeLinearization {
  std::vector<std::string> parameters;  // shape_parameter_names
  Eigen::VectorXd at;                   // P
  MatrixX3dR vertices;                  // body vertices at `at` (V x 3)
  MatrixX3dR joints;                    // joints at `at` (J x 3, order of assets.joint_names)
  Eigen::MatrixXd d_vertices;           // 3V x P: row 3 v + axis
  Eigen::MatrixXd d_joints;             // 3J x P: row 3 j + axis
};
ShapeLinearization linearize_shape(const MakeHumanAssets& assets, const ShapeParameters& at);

// x(at) + D (p - at), as V x 3 / J x 3.
MatrixX3dR predict_vertices(const ShapeLinearization& lin, const Eigen::VectorXd& p);
MatrixX3dR predict_joints(const ShapeLinearization& lin, const Eigen::VectorXd& p);

}  // namespace osimskin::body
