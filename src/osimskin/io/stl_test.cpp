// Tests for the STL reader (and read_mesh's dispatch on .stl).
#include "osimskin/io/stl.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>

#include "osimskin/core/error.hpp"
#include "osimskin/io/mesh.hpp"
#include "support/input_error.hpp"
#include "support/test_data.hpp"

namespace osimskin::io {
namespace {

using test::expect_input_error;

// A unit square in z = 0 as two triangles sharing the edge (1,0,0)-(0,1,0).
constexpr float kSquare[2][3][3] = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {0, 1, 0}}};

std::string binary_stl(std::string header, int triangles = 2) {
  header.resize(80, ' ');
  std::string out = header;
  const auto put32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  };
  put32(static_cast<std::uint32_t>(triangles));
  for (int t = 0; t < triangles; ++t) {
    for (int k = 0; k < 3; ++k) put32(std::bit_cast<std::uint32_t>(k == 2 ? 1.0f : 0.0f));  // normal
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) put32(std::bit_cast<std::uint32_t>(kSquare[t % 2][c][k]));
    }
    out += std::string(2, '\0');  // attribute byte count
  }
  return out;
}

const std::string kAscii =
    "solid square\r\n"
    "  facet normal 0 0 1\r\n    outer loop\r\n      vertex 0 0 0\r\n      vertex 1 0 0\r\n      vertex 0 1 0\r\n"
    "    endloop\r\n  endfacet\r\n"
    "endsolid square\r\n"
    "SOLID second part\n"  // a second solid, upper-case keywords, LF
    "  FACET NORMAL 0.0e0 0 1.0E+00\n    OUTER LOOP\n      VERTEX 1 0 0\n      VERTEX 1 1 0\n      VERTEX 0 1 -0\n"
    "    ENDLOOP\n  ENDFACET\n"
    "ENDSOLID\n";

void expect_square(const TriangleMesh& mesh) {
  // Corners welded: 4 distinct vertices (-0 equals 0), two triangles on the shared edge.
  ASSERT_EQ(mesh.vertices.rows(), 4);
  ASSERT_EQ(mesh.triangles.rows(), 2);
  EXPECT_EQ(mesh.triangles.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(mesh.triangles.row(1), Eigen::RowVector3i(1, 3, 2));
  EXPECT_EQ(mesh.vertices.row(3), Eigen::RowVector3d(1, 1, 0));
  EXPECT_EQ(mesh.normals.rows(), 0);
}

TEST(Stl, BinaryWrittenHereEvenWithASolidHeader) {
  // Many exporters start binary headers with "solid": the size decides, not the keyword.
  expect_square(parse_stl(binary_stl("solid square exported as binary"), "square.stl"));
  expect_square(parse_stl(binary_stl("Some exporter"), "square.stl"));
}

TEST(Stl, AsciiWrittenHereWithCrlfCaseAndTwoSolids) { expect_square(parse_stl(kAscii, "square.stl")); }

TEST(Stl, AsciiPolygonLoopIsFanTriangulated) {
  const std::string quad =
      "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\n"
      "endloop\nendfacet\nendsolid q\n";
  const auto mesh = parse_stl(quad, "quad.stl");
  ASSERT_EQ(mesh.triangles.rows(), 2);
  EXPECT_EQ(mesh.triangles.row(1), Eigen::RowVector3i(0, 2, 3));
}

TEST(Stl, ReadMeshDispatchesOnUpperCaseExtension) {
  const auto dir = test::scratch_dir("stl_dispatch");
  { std::ofstream(dir / "SQUARE.STL", std::ios::binary) << binary_stl("x"); }
  expect_square(read_mesh(dir / "SQUARE.STL"));
}

TEST(Stl, SharedBinaryEllipsoid) {
  // 354084 bytes = 84 + 50 x 7080. VTK's vtkSTLReader (merging coincident points) gives 3542
  // points and 7080 triangles for this file.
  const auto mesh = read_stl(test::data("opensim-models/Geometry/ellipsoid.stl"));
  EXPECT_EQ(mesh.triangles.rows(), 7080);
  EXPECT_EQ(mesh.vertices.rows(), 3542);
  // Welded into a closed surface: every edge is shared by exactly two triangles.
  std::map<std::pair<int, int>, int> edges;
  for (Eigen::Index t = 0; t < mesh.triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles(t, k), b = mesh.triangles(t, (k + 1) % 3);
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  }
  for (const auto& [edge, count] : edges) ASSERT_EQ(count, 2) << edge.first << "-" << edge.second;
  EXPECT_EQ(mesh.vertices.rows() - static_cast<Eigen::Index>(edges.size()) + mesh.triangles.rows(), 2);  // genus 0
  EXPECT_LT(bounding_box(mesh).sizes().maxCoeff(), 1.0);
}

TEST(StlMalformed, Inputs) {
  // Binary size that does not match the count, without "solid": neither format.
  std::string wrong = binary_stl("x");
  wrong.pop_back();
  expect_input_error([&] { parse_stl(wrong, "x.stl"); }, "not an STL file");
  expect_input_error([&] { parse_stl("abc", "x.stl"); }, "too short");
  expect_input_error([&] { parse_stl("", "x.stl"); }, "too short");
  // A binary file whose count claims more triangles than it holds.
  std::string lying = binary_stl("x");
  lying[80] = '\x7F';
  expect_input_error([&] { parse_stl(lying, "x.stl"); }, "not an STL file");
  // Non-finite binary coordinate.
  std::string nan = binary_stl("x");
  const auto bits = std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN());
  for (int i = 0; i < 4; ++i) nan[84 + 12 + i] = static_cast<char>((bits >> (8 * i)) & 0xFF);
  expect_input_error([&] { parse_stl(nan, "x.stl"); }, "not finite");
  // ASCII errors carry the line.
  const auto edit = [](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  expect_input_error([&] { parse_stl(edit(kAscii, "vertex 1 0 0", "vertex 1 zero 0"), "x.stl"); },
                     "x.stl:5: expected a number (vertex y)");
  expect_input_error([&] { parse_stl(edit(kAscii, "vertex 1 0 0", "vertex 1 0 inf"), "x.stl"); },
                     "x.stl:5: vertex coordinate is not finite");
  expect_input_error([&] { parse_stl(edit(kAscii, "      vertex 0 1 0\r\n", ""), "x.stl"); }, "at least 3 vertices");
  expect_input_error([&] { parse_stl(edit(kAscii, "endfacet", "endfact"), "x.stl"); },
                     "x.stl:8: expected \"endfacet\"");
  expect_input_error([&] { parse_stl(edit(kAscii, "outer loop", "outer"), "x.stl"); }, "expected \"loop\"");
  expect_input_error([&] { parse_stl(edit(kAscii, "ENDSOLID\n", ""), "x.stl"); }, "got the end of the file");
  expect_input_error([&] { parse_stl(kAscii + "garbage", "x.stl"); }, "expected \"solid\" or the end of the file");
  expect_input_error([] { read_stl("/nonexistent/x.stl"); }, "cannot open");
}

TEST(StlMalformed, EveryTruncationIsAnInputError) {
  // Cut anywhere before the first "endsolid", the file is incomplete; after it, a prefix may
  // be a whole file (one solid) and must then parse. Either way: no crash, no other exception.
  const std::size_t complete = kAscii.find("endsolid");
  for (std::size_t n = 0; n < kAscii.size(); ++n) {
    try {
      parse_stl(std::string_view(kAscii).substr(0, n), "prefix.stl");
      EXPECT_GE(n, complete) << "a truncated file parsed (" << n << " bytes)";
    } catch (const InputError&) {
    }
  }
}

}  // namespace
}  // namespace osimskin::io
