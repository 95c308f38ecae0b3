// Body templates on one core: reading the MakeHuman hm08 text assets (base mesh, skeleton,
// weights, 232 targets, 58 MB), reading them from the compiled cache, instantiating a body
// (default sliders: 6 targets; every slider off its default: about 60 targets), the shape
// Jacobian, and reading BASH's baseline model.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "support/test_data.hpp"

#include "osimskin/body/bash_template.hpp"
#include "osimskin/body/makehuman.hpp"

namespace {

namespace fs = std::filesystem;
using namespace osimskin;

using osimskin::test::data;  // $OSIMSKIN_DATA or ../shared/data

fs::path makehuman_dir() { return data("makehuman/makehuman/data"); }

// A cache folder of the benchmark's own (not the user's), filled once.
fs::path bench_cache_dir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / "osimskin-bench-cache";
    fs::create_directories(d);
    body::load_makehuman_cached(makehuman_dir(), d);
    return d;
  }();
  return dir;
}

const body::MakeHumanAssets& assets() {
  static const body::MakeHumanAssets a = body::load_makehuman_cached(makehuman_dir(), bench_cache_dir());
  return a;
}

body::ShapeParameters varied_shape() {
  body::ShapeParameters s;
  s.gender = 0.3, s.age = 0.7, s.muscle = 0.65, s.weight = 0.3, s.height = 0.8, s.proportions = 0.6;
  s.african = 0.2, s.asian = 0.3, s.caucasian = 0.5;
  for (const auto& m : assets().measure_names) s.measures[m] = 0.2;
  return s;
}

void BM_MakeHuman_TextLoad(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(body::load_makehuman_assets(makehuman_dir()));
}

void BM_MakeHuman_CachedLoad(benchmark::State& state) {
  const fs::path cache = bench_cache_dir();
  body::CacheReport report;
  for (auto _ : state) benchmark::DoNotOptimize(body::load_makehuman_cached(makehuman_dir(), cache, &report));
  if (report.outcome != body::CacheReport::Outcome::hit) state.SkipWithError("the cache was not hit");
}

void BM_MakeHuman_CachedLoadAndInstantiate(benchmark::State& state) {
  const fs::path cache = bench_cache_dir();
  for (auto _ : state) {
    const body::MakeHumanAssets a = body::load_makehuman_cached(makehuman_dir(), cache);
    benchmark::DoNotOptimize(body::instantiate(a, body::ShapeParameters{}));
  }
}

void BM_MakeHuman_Instantiate_Default(benchmark::State& state) {
  const body::MakeHumanAssets& a = assets();
  for (auto _ : state) benchmark::DoNotOptimize(body::instantiate(a, body::ShapeParameters{}));
}

void BM_MakeHuman_Instantiate_Varied(benchmark::State& state) {
  const body::MakeHumanAssets& a = assets();
  const body::ShapeParameters s = varied_shape();
  for (auto _ : state) benchmark::DoNotOptimize(body::instantiate(a, s));
}

void BM_MakeHuman_LinearizeShape(benchmark::State& state) {
  const body::MakeHumanAssets& a = assets();
  const body::ShapeParameters s = varied_shape();
  for (auto _ : state) benchmark::DoNotOptimize(body::linearize_shape(a, s));
}

void BM_Bash_Load(benchmark::State& state) {
  const fs::path dir = data("bash-model/data/baselineModel");
  for (auto _ : state) benchmark::DoNotOptimize(body::load_bash_template(dir));
}

BENCHMARK(BM_MakeHuman_TextLoad)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_MakeHuman_CachedLoad)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeHuman_CachedLoadAndInstantiate)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeHuman_Instantiate_Default)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeHuman_Instantiate_Varied)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeHuman_LinearizeShape)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Bash_Load)->Unit(benchmark::kMillisecond);

}  // namespace
