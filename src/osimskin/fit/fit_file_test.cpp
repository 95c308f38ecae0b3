// The fit file: a round trip, and every truncated, bit-flipped or foreign file refused with an
// InputError (exit code 2) naming what was expected, never a crash.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/fit/fit_file.hpp"
#include "support/test_data.hpp"

namespace osimskin::fit {
namespace {

namespace fs = std::filesystem;

// A tetrahedron weighted to two bodies.
FittedBody tetrahedron() {
  FittedBody b;
  b.template_name = "test";
  b.model_name = "two bodies";
  b.body_names = {"ground", "block"};
  b.rest_vertices.resize(4, 3);
  b.rest_vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  b.triangles.resize(4, 3);
  b.triangles << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  b.weight_bodies.resize(4, 4);
  b.weight_bodies << 1, -1, -1, -1, 1, 0, -1, -1, 1, -1, -1, -1, 0, 1, -1, -1;
  b.weight_values.resize(4, 4);
  b.weight_values << 1, 0, 0, 0, 0.5f, 0.5f, 0, 0, 1, 0, 0, 0, 0.25f, 0.75f, 0, 0;
  b.q0 = Eigen::VectorXd::LinSpaced(3, 0.1, 0.3);
  b.bind.assign(2, RigidTransform::identity());
  b.bind[1].translation = Eigen::Vector3d(0.0, 1.0, 0.0);
  return b;
}

std::string bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void expect_input_error(const std::function<void()>& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "expected an InputError mentioning \"" << fragment << "\"";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << "message: " << e.what();
  }
}

// A good fit file's bytes (written once).
const std::string& good_bytes() {
  static const std::string bytes = [] {
    const fs::path file = test::scratch_dir("fit-file-good") / "good.fit";
    write_fit(file, tetrahedron(), nlohmann::json{{"note", "a test"}});
    return bytes_of(file);
  }();
  return bytes;
}

TEST(FitFile, RoundTrips) {
  const fs::path file = test::scratch_dir("fit-file-round-trip") / "body.fit";
  const FittedBody b = tetrahedron();
  write_fit(file, b, nlohmann::json::object());
  const FittedBody back = read_fit(file);
  EXPECT_EQ(back.template_name, b.template_name);
  EXPECT_EQ(back.model_name, b.model_name);
  EXPECT_EQ(back.body_names, b.body_names);
  EXPECT_EQ(back.rest_vertices, b.rest_vertices);
  EXPECT_EQ(back.triangles, b.triangles);
  EXPECT_EQ(back.weight_bodies, b.weight_bodies);
  EXPECT_EQ(back.weight_values, b.weight_values);
  EXPECT_EQ(back.q0, b.q0);
  ASSERT_EQ(back.bind.size(), 2u);
  EXPECT_EQ(back.bind[1].translation, b.bind[1].translation);
  EXPECT_EQ(back.bind[1].rotation, b.bind[1].rotation);
}

TEST(FitFile, EveryTruncationIsAnInputError) {
  const fs::path file = test::scratch_dir("fit-file-truncated") / "cut.fit";
  const std::string& good = good_bytes();
  for (std::size_t n = 0; n < good.size(); ++n) {
    EXPECT_THROW(parse_fit(good.substr(0, n), file), InputError) << "cut to " << n << " of " << good.size() << " bytes";
  }
  write_bytes(file, good.substr(0, good.size() - 1));
  expect_input_error([&] { read_fit(file); }, "truncated");
  write_bytes(file, good + "x");
  expect_input_error([&] { read_fit(file); }, "1 bytes after its arrays");
}

// Each byte flipped (all its bits, then its lowest): the file is refused with an InputError or
// read into a body that holds what a fitted body must (indices in range, finite numbers).
TEST(FitFile, FlippedBytesAreRefusedOrReadWhole) {
  const fs::path file = test::scratch_dir("fit-file-flipped") / "flipped.fit";
  const std::string& good = good_bytes();
  // The arrays start after the 8-byte magic, the 8-byte header length and the header; their
  // checksum refuses any flip there, even one that still reads as a plausible number.
  std::uint64_t header_length = 0;
  std::memcpy(&header_length, good.data() + 8, sizeof header_length);
  const std::size_t arrays = 16 + static_cast<std::size_t>(header_length);
  ASSERT_LT(arrays, good.size());
  int refused = 0, read = 0;
  for (const unsigned char mask : {0xFFu, 0x01u}) {
    for (std::size_t i = 0; i < good.size(); ++i) {
      std::string bad = good;
      bad[i] = static_cast<char>(static_cast<unsigned char>(bad[i]) ^ mask);
      try {
        const FittedBody b = parse_fit(bad, file);
        ++read;
        ASSERT_LT(i, arrays) << "a flipped bit in the arrays was read";
        ASSERT_EQ(b.bind.size(), b.body_names.size()) << "byte " << i;
        ASSERT_TRUE(b.rest_vertices.allFinite()) << "byte " << i;
        if (b.triangles.size() > 0) {
          ASSERT_GE(b.triangles.minCoeff(), 0) << "byte " << i;
          ASSERT_LT(b.triangles.maxCoeff(), b.rest_vertices.rows()) << "byte " << i;
        }
        ASSERT_GE(b.weight_bodies.minCoeff(), -1) << "byte " << i;
        ASSERT_LT(b.weight_bodies.maxCoeff(), static_cast<int>(b.body_names.size())) << "byte " << i;
        ASSERT_TRUE(b.weight_values.allFinite() && b.weight_values.minCoeff() >= 0.0f) << "byte " << i;
      } catch (const InputError&) {
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, 0);
  EXPECT_GT(read, 0);  // a changed number in the header's report that is still a number reads
}

TEST(FitFile, ForeignFilesAreRefusedClearly) {
  const fs::path dir = test::scratch_dir("fit-file-foreign");
  write_bytes(dir / "hello.fit", "hello");
  expect_input_error([&] { read_fit(dir / "hello.fit"); }, "not an osimskin fit file");
  write_bytes(dir / "empty.fit", "");
  expect_input_error([&] { read_fit(dir / "empty.fit"); }, "not an osimskin fit file");
  write_bytes(dir / "garbage.fit", "OSKFIT01garbage");
  expect_input_error([&] { read_fit(dir / "garbage.fit"); }, "truncated");
  std::string other = good_bytes();
  other[7] = '2';
  write_bytes(dir / "v02.fit", other);
  expect_input_error([&] { read_fit(dir / "v02.fit"); }, "another format version (02");
  // A header length far past the end of the file.
  std::string long_header = good_bytes();
  long_header[15] = '\x7f';
  write_bytes(dir / "long.fit", long_header);
  expect_input_error([&] { read_fit(dir / "long.fit"); }, "truncated or corrupt");
  // A header that is not JSON.
  std::string not_json = good_bytes();
  not_json[16] = '#';
  write_bytes(dir / "not_json.fit", not_json);
  expect_input_error([&] { read_fit(dir / "not_json.fit"); }, "header is not the JSON");
  expect_input_error([&] { read_fit(dir); }, "is a folder");
  expect_input_error([&] { read_fit(dir / "missing.fit"); }, "cannot open");
#ifdef __linux__
  expect_input_error([&] { read_fit("/dev/zero"); }, "a device");
#endif
}

TEST(FitFile, ValuesOutOfRangeNameWhatWasExpected) {
  const fs::path dir = test::scratch_dir("fit-file-range");
  FittedBody b = tetrahedron();
  b.triangles(2, 1) = 4;
  write_fit(dir / "triangle.fit", b, {});
  expect_input_error([&] { read_fit(dir / "triangle.fit"); }, "triangle 2 names vertex 4, out of range");
  b = tetrahedron();
  b.rest_vertices(1, 2) = std::nan("");
  write_fit(dir / "vertex.fit", b, {});
  expect_input_error([&] { read_fit(dir / "vertex.fit"); }, "vertex 1 is not finite");
  b = tetrahedron();
  b.weight_bodies(3, 0) = 2;
  write_fit(dir / "body.fit", b, {});
  expect_input_error([&] { read_fit(dir / "body.fit"); }, "weighted to body 2, out of range");
  b = tetrahedron();
  b.weight_values(0, 0) = -1.0f;
  write_fit(dir / "weight.fit", b, {});
  expect_input_error([&] { read_fit(dir / "weight.fit"); }, "skin weight -1");
  b = tetrahedron();
  b.bind.pop_back();
  write_fit(dir / "bind.fit", b, {});
  expect_input_error([&] { read_fit(dir / "bind.fit"); }, "one transform per body");
  b = tetrahedron();
  b.q0[1] = std::numeric_limits<double>::infinity();
  write_fit(dir / "q0.fit", b, {});  // written as null: JSON has no infinity
  expect_input_error([&] { read_fit(dir / "q0.fit"); }, "\"q0\" is not a list of finite numbers");
}

}  // namespace
}  // namespace osimskin::fit
