// Per-frame skin deformation on one core, on a synthetic body of the default template's size: a
// closed chain of 14 tube segments (14 bodies), 13 506 vertices and 27 008 triangles (the
// MakeHuman hm08 skin has about 13 400 and 26 800). Frames cycle through 64 precomputed poses.
//
//   LBS, DQS (positions, and positions + normals), SCAPE space with blended rotations (CHOLMOD and
//   UMFPACK) and with a learned pose model (a synthetic one of BASH's layout), the eq. 4
//   factorisation and back-substitution alone with CHOLMOD and with UMFPACK (also on BASH's own
//   SCAPE template topology, 12 500 vertices, 24 996 triangles), and the quality metrics' costs.
//   Targets: LBS and DQS under 1 ms per frame, SCAPE under 5 ms.
//
// Run single-threaded: OMP_NUM_THREADS=1 (CHOLMOD links OpenMP).
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "support/test_data.hpp"

#include "osimskin/deform/body_regions.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/deformation_gradient_solve.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/scape_deformer.hpp"
#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/deform/subdivide_body.hpp"
#include "osimskin/deform/volume_correction.hpp"
#include "osimskin/fit/fit.hpp"
#include "osimskin/geometry/inside_mesh.hpp"
#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/geometry/self_intersection.hpp"
#include "osimskin/geometry/subdivide.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/osim/motion.hpp"
#include "support/synthetic_body.hpp"

namespace {

namespace fs = std::filesystem;
using namespace osimskin;
using namespace osimskin::deform;

using osimskin::test::data;  // $OSIMSKIN_DATA or ../shared/data

constexpr int kFrames = 64;

struct Scene {
  test::TubeChainSpec spec;
  fit::FittedBody body;
  std::vector<std::vector<RigidTransform>> bones;  // per frame, one per body
  std::vector<MatrixX3dR> lbs;                     // per frame
  MatrixX3dR normals;                              // rest normals (radial)
};

const Scene& scene() {
  static const Scene s = [] {
    Scene k;
    k.spec.segments = 14;
    k.spec.segment_length = 0.12;
    k.spec.radius = 0.05;
    k.spec.ring_vertices = 64;
    k.spec.rings_per_segment = 15;
    k.spec.blend = 0.4;
    k.body = test::tube_chain(k.spec);
    const auto inv = inverse_bind(k.body.bind);
    for (int f = 0; f < kFrames; ++f) {
      std::vector<Eigen::Matrix3d> joints;
      for (int j = 0; j < k.spec.segments; ++j) {
        const double t = 2.0 * 3.14159265358979 * f / kFrames;
        const double bend = 0.6 * std::sin(t + 0.7 * j), twist = 0.5 * std::cos(1.3 * t + j);
        joints.push_back(axis_angle_rotation(Eigen::Vector3d::UnitZ(), bend) *
                         axis_angle_rotation(Eigen::Vector3d::UnitX(), twist));
      }
      std::vector<RigidTransform> m(k.body.bind.size());
      bone_transforms(test::tube_chain_ground_transforms(k.spec, joints), inv, m);
      MatrixX3dR v(k.body.rest_vertices.rows(), 3);
      linear_blend_skinning(k.body, m, v);
      k.bones.push_back(std::move(m));
      k.lbs.push_back(std::move(v));
    }
    k.normals = k.body.rest_vertices;
    k.normals.col(0).setZero();
    k.normals.rowwise().normalize();
    k.normals.bottomRows(2) << -1, 0, 0, 1, 0, 0;
    return k;
  }();
  return s;
}

void set_counters(benchmark::State& state) {
  state.counters["vertices"] = static_cast<double>(scene().body.rest_vertices.rows());
  state.counters["triangles"] = static_cast<double>(scene().body.triangles.rows());
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_LinearBlendSkinning(benchmark::State& state) {
  const Scene& s = scene();
  MatrixX3dR out(s.body.rest_vertices.rows(), 3);
  std::size_t f = 0;
  for (auto _ : state) {
    linear_blend_skinning(s.body, s.bones[f], out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    f = (f + 1) % kFrames;
  }
  set_counters(state);
}

void BM_LinearBlendSkinning_WithNormals(benchmark::State& state) {
  const Scene& s = scene();
  MatrixX3dR out(s.body.rest_vertices.rows(), 3), n(out.rows(), 3);
  std::size_t f = 0;
  for (auto _ : state) {
    linear_blend_skinning(s.body, s.bones[f], out);
    linear_blend_skinning_normals(s.normals, s.body.weight_bodies, s.body.weight_values, s.bones[f], n);
    benchmark::DoNotOptimize(out.data());
    benchmark::DoNotOptimize(n.data());
    benchmark::ClobberMemory();
    f = (f + 1) % kFrames;
  }
  set_counters(state);
}

void BM_DualQuaternionSkinning(benchmark::State& state) {
  const Scene& s = scene();
  MatrixX3dR out(s.body.rest_vertices.rows(), 3);
  std::vector<DualQuaternion> q(s.body.bind.size());
  std::size_t f = 0;
  for (auto _ : state) {
    bone_dual_quaternions(s.bones[f], q);
    dual_quaternion_skinning(s.body, q, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    f = (f + 1) % kFrames;
  }
  set_counters(state);
}

// DQS then the volume correction at the chain's 13 joints (volume_correction.hpp): the normals
// and the joints' Jacobian once, then three chord steps re-measuring the cone volumes.
void BM_DualQuaternionSkinning_KeepVolume(benchmark::State& state) {
  const Scene& s = scene();
  std::vector<SkinJoint> joints;
  for (int j = 1; j < s.spec.segments; ++j)
    joints.push_back({j, j + 1, Eigen::Vector3d(j * s.spec.segment_length, 0, 0)});
  VolumeCorrection correction(s.body, joints);
  MatrixX3dR out(s.body.rest_vertices.rows(), 3);
  std::vector<DualQuaternion> q(s.body.bind.size());
  std::size_t f = 0;
  for (auto _ : state) {
    bone_dual_quaternions(s.bones[f], q);
    dual_quaternion_skinning(s.body, q, out);
    correction.apply(s.bones[f], out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    f = (f + 1) % kFrames;
  }
  set_counters(state);
}

void BM_DualQuaternionSkinning_WithNormals(benchmark::State& state) {
  const Scene& s = scene();
  MatrixX3dR out(s.body.rest_vertices.rows(), 3), n(out.rows(), 3);
  std::vector<DualQuaternion> q(s.body.bind.size());
  std::size_t f = 0;
  for (auto _ : state) {
    bone_dual_quaternions(s.bones[f], q);
    dual_quaternion_skinning(s.body, q, out);
    dual_quaternion_skinning_normals(s.normals, s.body.weight_bodies, s.body.weight_values, q, n);
    benchmark::DoNotOptimize(out.data());
    benchmark::DoNotOptimize(n.data());
    benchmark::ClobberMemory();
    f = (f + 1) % kFrames;
  }
  set_counters(state);
}

// SCAPE space per frame, from the frame's LBS skin (LBS itself is BM_LinearBlendSkinning).
void scape(benchmark::State& state, const ScapeModel* model, SparseSolver solver, PartRotationSource rotations) {
  const Scene& s = scene();
  ScapeDeformerOptions options;
  options.solver = solver;
  options.blended_rotations = rotations;
  ScapeDeformer d(s.body, model, options);
  MatrixX3dR out(s.body.rest_vertices.rows(), 3);
  std::size_t f = 0;
  for (auto _ : state) {
    d.deform(s.lbs[f], s.bones[f], out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    f = (f + 1) % kFrames;
  }
  set_counters(state);
  state.counters["supernodal"] = d.solver().supernodal() ? 1 : 0;
  state.SetLabel(d.source_name());
}

void BM_Scape_Blended_Cholmod(benchmark::State& state) {
  scape(state, nullptr, SparseSolver::cholmod, PartRotationSource::bone_transforms);
}
void BM_Scape_Blended_Umfpack(benchmark::State& state) {
  scape(state, nullptr, SparseSolver::umfpack, PartRotationSource::bone_transforms);
}
void BM_Scape_BlendedKabsch_Cholmod(benchmark::State& state) {
  scape(state, nullptr, SparseSolver::cholmod, PartRotationSource::kabsch);
}

// A learned model over the scene's own vertices: one part per body (its rigidly bound
// vertices), one joint per pair of neighbouring segments, a regression near identity.
const ScapeModel& learned_model() {
  static const ScapeModel m = [] {
    const Scene& s = scene();
    ScapeModel k;
    k.file = "synthetic";
    k.vertices = s.body.rest_vertices;
    k.triangles = s.body.triangles;
    const int parts = s.spec.segments;
    k.parts.resize(static_cast<std::size_t>(parts));
    for (Eigen::Index v = 0; v < s.body.rest_vertices.rows(); ++v)
      if (s.body.weight_values(v, 0) == 1.0f)
        k.parts[static_cast<std::size_t>(s.body.weight_bodies(v, 0) - 1)].vertices.push_back(static_cast<int>(v));
    for (int j = 0; j + 1 < parts; ++j) {
      ScapeJoint joint;
      joint.id = j;
      joint.part0 = j;
      joint.part1 = j + 1;
      k.joints.push_back(joint);
      k.joint_bases.push_back(Eigen::Matrix3d::Identity());
    }
    const std::vector<int> dominant = triangle_dominant_body(s.body);
    const Eigen::Index nt = s.body.triangles.rows();
    k.triangle_parts.resize(static_cast<std::size_t>(nt));
    k.triangle_joints.resize(nt, 2);
    k.regression.assign(static_cast<std::size_t>(nt) * 63, 0.0);
    std::mt19937 rng(1);
    std::normal_distribution<double> n(0.0, 0.01);
    for (Eigen::Index f = 0; f < nt; ++f) {
      const int part = dominant[static_cast<std::size_t>(f)] - 1;
      k.triangle_parts[static_cast<std::size_t>(f)] = part;
      k.triangle_joints(f, 0) = std::min(part, parts - 2);
      k.triangle_joints(f, 1) = part > 0 && part < parts - 1 ? part - 1 : -1;
      double* a = k.regression.data() + static_cast<std::size_t>(f) * 63;
      for (int i = 0; i < 63; ++i) a[i] = n(rng);
      for (int i = 0; i < 3; ++i) a[(i * 3 + i) * 7 + 6] += 1.0;
    }
    return k;
  }();
  return m;
}

void BM_Scape_Learned_Cholmod(benchmark::State& state) {
  scape(state, &learned_model(), SparseSolver::cholmod, PartRotationSource::bone_transforms);
}

// The eq. 4 matrix alone: factorisation (precompute) and one frame's solve (right-hand side +
// 3-column back-substitution), on the scene and on BASH's SCAPE template topology.
struct Topology {
  MatrixX3dR vertices;
  MatrixX3iR triangles;
};
const Topology& topology(int which) {
  static const Topology synthetic{scene().body.rest_vertices, scene().body.triangles};
  static const Topology bash = [] {
    const io::TriangleMesh m = io::read_mesh(data("bash-model/data/SCAPE/SCAPE.obj"));
    return Topology{m.vertices, m.triangles};
  }();
  return which == 0 ? synthetic : bash;
}

void factor(benchmark::State& state, SparseSolver solver) {
  const Topology& t = topology(static_cast<int>(state.range(0)));
  double factor_time = 0.0, nnz = 0.0;
  bool super = false;
  for (auto _ : state) {
    DeformationGradientSolver s;
    s.precompute(t.vertices, t.triangles, solver);
    factor_time += s.factor_seconds();
    nnz = s.factor_nonzeros();
    super = s.supernodal();
  }
  state.counters["factor_ms"] = 1e3 * factor_time / static_cast<double>(state.iterations());
  state.counters["factor_nnz"] = nnz;
  state.counters["supernodal"] = super ? 1 : 0;
  state.SetLabel(state.range(0) == 0 ? "synthetic 14-body chain" : "BASH SCAPE template");
}
void BM_Eq4Factor_Cholmod(benchmark::State& state) { factor(state, SparseSolver::cholmod); }
void BM_Eq4Factor_Umfpack(benchmark::State& state) { factor(state, SparseSolver::umfpack); }

std::vector<Eigen::Matrix3d> some_gradients(Eigen::Index n) {
  std::vector<Eigen::Matrix3d> g(static_cast<std::size_t>(n));
  for (Eigen::Index f = 0; f < n; ++f)
    g[static_cast<std::size_t>(f)] =
        axis_angle_rotation(Eigen::Vector3d(1, 2, 3).normalized(), 1e-4 * static_cast<double>(f));
  return g;
}

void solve(benchmark::State& state, SparseSolver solver) {
  const Topology& t = topology(static_cast<int>(state.range(0)));
  DeformationGradientSolver s;
  s.precompute(t.vertices, t.triangles, solver);
  const auto g = some_gradients(t.triangles.rows());
  MatrixX3dR out(t.vertices.rows(), 3);
  for (auto _ : state) {
    s.solve(g, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(state.range(0) == 0 ? "synthetic 14-body chain" : "BASH SCAPE template");
}
void BM_Eq4Solve_Cholmod(benchmark::State& state) { solve(state, SparseSolver::cholmod); }
void BM_Eq4Solve_Umfpack(benchmark::State& state) { solve(state, SparseSolver::umfpack); }

// Both factorisations side by side in one run, with the ratios as counters.
void BM_Eq4_UmfpackOverCholmod(benchmark::State& state) {
  const Topology& t = topology(static_cast<int>(state.range(0)));
  const auto g = some_gradients(t.triangles.rows());
  MatrixX3dR out(t.vertices.rows(), 3);
  double fc = 0, fu = 0, sc = 0, su = 0;
  for (auto _ : state) {
    DeformationGradientSolver c, u;
    c.precompute(t.vertices, t.triangles, SparseSolver::cholmod);
    u.precompute(t.vertices, t.triangles, SparseSolver::umfpack);
    fc += c.factor_seconds();
    fu += u.factor_seconds();
    auto time = [&](DeformationGradientSolver& s) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < 20; ++i) s.solve(g, out);
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 20.0;
    };
    sc += time(c);
    su += time(u);
    benchmark::DoNotOptimize(out.data());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["cholmod_factor_ms"] = 1e3 * fc / n;
  state.counters["umfpack_factor_ms"] = 1e3 * fu / n;
  state.counters["cholmod_solve_ms"] = 1e3 * sc / n;
  state.counters["umfpack_solve_ms"] = 1e3 * su / n;
  state.counters["factor_ratio"] = fu / fc;
  state.counters["solve_ratio"] = su / sc;
  state.SetLabel(state.range(0) == 0 ? "synthetic 14-body chain" : "BASH SCAPE template");
}

// Quality metrics at frame scale.
void BM_InsideTest_50kPoints(benchmark::State& state) {
  const Scene& s = scene();
  std::mt19937 rng(2);
  const Eigen::AlignedBox3d box = io::bounding_box(s.lbs[0]);
  std::uniform_real_distribution<double> ux(box.min().x(), box.max().x()), uy(box.min().y(), box.max().y()),
      uz(box.min().z(), box.max().z());
  MatrixX3dR points(50000, 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) points.row(i) << ux(rng), uy(rng), uz(rng);
  geometry::InsideMeshTester t;
  std::vector<std::uint8_t> in(50000);
  std::size_t f = 0, inside = 0;
  for (auto _ : state) {
    t.build(s.lbs[f], s.body.triangles);
    inside += t.classify(points, in);
    f = (f + 1) % kFrames;
  }
  state.counters["inside_fraction"] = static_cast<double>(inside) / (50000.0 * static_cast<double>(state.iterations()));
  set_counters(state);
}

void BM_SelfIntersections(benchmark::State& state) {
  const Scene& s = scene();
  std::size_t f = 0, pairs = 0;
  for (auto _ : state) {
    pairs += geometry::count_self_intersections(s.lbs[f], s.body.triangles);
    f = (f + 1) % kFrames;
  }
  state.counters["pairs_per_frame"] = static_cast<double>(pairs) / static_cast<double>(state.iterations());
  set_counters(state);
}

void BM_RegionVolumes(benchmark::State& state) {
  const Scene& s = scene();
  const std::vector<int> regions = triangle_dominant_body(s.body);
  std::size_t f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(geometry::region_volumes(s.lbs[f], s.body.triangles, regions, 15));
    f = (f + 1) % kFrames;
  }
  set_counters(state);
}

void BM_LoopSubdivide(benchmark::State& state) {
  const Scene& s = scene();
  for (auto _ : state) benchmark::DoNotOptimize(loop_subdivide(s.body));
  set_counters(state);
}

// The whole per-frame deformation (forward kinematics, bone transforms, the method, the volume
// correction and contact when they run) on the MakeHuman template fitted to the Hamner model, over the
// Hamner run: what `render` and `view` pay a frame. Arg: 0 lbs, 1 dqs, 2 dqs + volume,
// 3 scape + volume, 4 dqs + volume + contact (the default), 5 scape + volume + contact.
struct Fitted {
  osim::Model model;
  fit::FittedBody body;
  osim::Motion motion;
};
const Fitted& hamner() {
  static const Fitted f = [] {
    Fitted k;
    k.model = osim::read_model(data("opensim-models/Models/Hamner/FullBodyModel_Hamner2010_v2_0.osim"));
    fit::FitOptions o;
    o.data_dir = osimskin::test::data_dir();
    o.cache_dir = std::filesystem::temp_directory_path() / "osimskin-bench-cache";
    k.body = fit::fit_body(k.model, o).body;
    k.motion = osim::read_motion(
        k.model, data("opensim-models/Pipelines/Hamner/outputReference/ResultsIK/subject02_running_ik.mot"));
    return k;
  }();
  return f;
}
void BM_SkinDeformer_Hamner(benchmark::State& state) {
  const Fitted& f = hamner();
  const Method methods[] = {Method::lbs, Method::dqs, Method::dqs, Method::scape, Method::dqs, Method::scape};
  const VolumeMode volumes[] = {VolumeMode::free, VolumeMode::free, VolumeMode::keep,
                                VolumeMode::keep, VolumeMode::keep, VolumeMode::keep};
  const ContactMode contacts[] = {ContactMode::off, ContactMode::off, ContactMode::off,
                                  ContactMode::off, ContactMode::on,  ContactMode::on};
  SkinDeformer deformer(f.model, f.body, methods[state.range(0)], volumes[state.range(0)], contacts[state.range(0)]);
  MatrixX3dR out(f.body.rest_vertices.rows(), 3);
  std::size_t frame = 0;
  for (auto _ : state) {
    deformer.deform(f.motion.frame(frame), out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    frame = (frame + 7) % f.motion.frames();
  }
  state.SetLabel(deformer.description());
  state.counters["vertices"] = static_cast<double>(f.body.rest_vertices.rows());
}

// Finding the skin's crossing triangle pairs on a frame of the run (DQS, volume kept): Arg 0 a
// fresh hierarchy (count_self_intersections, what quality pays), 1 the hierarchy built once at
// rest and refitted (what the contact step's first pass pays), rigid parts not tested.
void BM_SelfIntersections_Hamner(benchmark::State& state) {
  const Fitted& f = hamner();
  SkinDeformer deformer(f.model, f.body, Method::dqs, VolumeMode::keep, ContactMode::off);
  MatrixX3dR out(f.body.rest_vertices.rows(), 3);
  deformer.deform(f.motion.frame(180), out);
  geometry::SelfIntersectionTree tree;
  tree.build(f.body.rest_vertices, f.body.triangles);
  std::vector<std::pair<int, int>> pairs;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      geometry::count_self_intersections(out, f.body.triangles, &pairs);
    } else {
      tree.refit(out);
      tree.all_pairs(out, &pairs);
    }
    benchmark::DoNotOptimize(pairs.data());
  }
  state.counters["pairs"] = static_cast<double>(pairs.size());
}

BENCHMARK(BM_LinearBlendSkinning)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LinearBlendSkinning_WithNormals)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DualQuaternionSkinning)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DualQuaternionSkinning_WithNormals)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DualQuaternionSkinning_KeepVolume)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Scape_Blended_Cholmod)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scape_Blended_Umfpack)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scape_BlendedKabsch_Cholmod)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scape_Learned_Cholmod)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Eq4Factor_Cholmod)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Eq4Factor_Umfpack)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Eq4Solve_Cholmod)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Eq4Solve_Umfpack)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Eq4_UmfpackOverCholmod)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_InsideTest_50kPoints)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SelfIntersections)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RegionVolumes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoopSubdivide)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SkinDeformer_Hamner)->DenseRange(0, 5)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SelfIntersections_Hamner)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
