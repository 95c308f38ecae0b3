// Tests for the Wavefront OBJ reader, on the body-template files and on small files written here.
#include "osimskin/io/obj.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <set>
#include <string>
#include <utility>

#include "osimskin/core/error.hpp"
#include "osimskin/io/mesh.hpp"
#include "support/fuzz_corpus.hpp"
#include "support/input_error.hpp"
#include "support/test_data.hpp"

namespace osimskin::io {
namespace {

namespace fs = std::filesystem;

using test::expect_input_error;

int group_of(const ObjMesh& obj, const std::string& name) {
  const auto it = std::find(obj.group_names.begin(), obj.group_names.end(), name);
  return it == obj.group_names.end() ? -1 : static_cast<int>(it - obj.group_names.begin());
}

TEST(Obj, MakeHumanBaseMesh) {
  const fs::path file = test::data("makehuman/makehuman/data/3dobjs/base.obj");
  const std::string bytes = read_file_bytes(file);
  // Best of three, to report the parse itself (the file is in the page cache after the first).
  double best = 1e9;
  ObjMesh obj;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    obj = parse_obj(bytes, file);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::cout << "[ info     ] base.obj parsed in " << best * 1000 << " ms\n";

  EXPECT_EQ(obj.positions.rows(), 19158);
  EXPECT_EQ(obj.texcoords.rows(), 21334);
  ASSERT_EQ(obj.face_count(), 18486);
  for (int f = 0; f < obj.face_count(); ++f) ASSERT_EQ(obj.face_size(f), 4) << "face " << f;
  ASSERT_EQ(obj.face_texcoords.size(), obj.face_vertices.size());
  EXPECT_TRUE(std::none_of(obj.face_texcoords.begin(), obj.face_texcoords.end(), [](int t) { return t < 0; }));
  EXPECT_TRUE(obj.face_normals.empty());
  // "f 4849/1 1/2 2/3 4848/4", the first face.
  EXPECT_EQ(obj.face_vertices[0], 4848);
  EXPECT_EQ(obj.face_vertices[3], 4847);
  EXPECT_EQ(obj.face_texcoords[1], 1);
  // The first vertex "v -0.3492 7.3299 1.4076".
  EXPECT_EQ(obj.positions.row(0), Eigen::RowVector3d(-0.3492, 7.3299, 1.4076));

  // 172 `g` statements name 139 distinct groups (helper-tights and the eyelashes recur).
  EXPECT_EQ(obj.group_names.size(), 139u);
  EXPECT_EQ(group_of(obj, "default"), -1) << "no face precedes the first g";
  EXPECT_GE(group_of(obj, "helper-tights"), 0);
  ASSERT_EQ(obj.face_groups.size(), 18486u);
  EXPECT_TRUE(obj.object_names.empty());
  EXPECT_TRUE(std::all_of(obj.face_objects.begin(), obj.face_objects.end(), [](int o) { return o == -1; }));

  // Group "body": 13378 quads over exactly the vertices 0..13379, a closed genus-0 surface.
  const int body = group_of(obj, "body");
  ASSERT_EQ(body, 0);
  std::set<int> vertices;
  std::set<std::pair<int, int>> edges;
  int faces = 0;
  for (int f = 0; f < obj.face_count(); ++f) {
    if (obj.face_groups[f] != body) continue;
    ++faces;
    for (int k = obj.face_offsets[f]; k < obj.face_offsets[f + 1]; ++k) {
      const int a = obj.face_vertices[k];
      const int b = obj.face_vertices[k + 1 < obj.face_offsets[f + 1] ? k + 1 : obj.face_offsets[f]];
      vertices.insert(a);
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  }
  EXPECT_EQ(faces, 13378);
  ASSERT_EQ(vertices.size(), 13380u);
  EXPECT_EQ(*vertices.begin(), 0);
  EXPECT_EQ(*vertices.rbegin(), 13379);
  EXPECT_EQ(static_cast<long>(vertices.size()) - static_cast<long>(edges.size()) + faces, 2);

  const TriangleMesh mesh = to_triangle_mesh(obj);
  EXPECT_EQ(mesh.vertices.rows(), 19158);
  ASSERT_EQ(mesh.triangles.rows(), 2 * 18486);
  EXPECT_EQ(mesh.triangles.row(0), Eigen::RowVector3i(4848, 0, 1));
  EXPECT_EQ(mesh.triangles.row(1), Eigen::RowVector3i(4848, 1, 4847));
  EXPECT_EQ(mesh.normals.rows(), 0);
}

TEST(Obj, BashFixMesh) {
  const ObjMesh obj = read_obj(test::data("bash-model/data/baselineModel/fix_mesh.obj"));
  EXPECT_EQ(obj.positions.rows(), 12500);
  EXPECT_EQ(obj.face_count(), 24996);
  ASSERT_EQ(obj.object_names, std::vector<std::string>{"SCAPE"});
  ASSERT_EQ(obj.group_names, std::vector<std::string>{"default"});  // faces with no `g`
  EXPECT_TRUE(obj.face_texcoords.empty());
  const TriangleMesh mesh = read_mesh(test::data("bash-model/data/baselineModel/fix_mesh.obj"));
  ASSERT_EQ(mesh.triangles.rows(), 24996);
  EXPECT_EQ(mesh.triangles.row(0), Eigen::RowVector3i(511, 435, 473));  // "f 512 436 474"
  EXPECT_EQ(mesh.triangles.minCoeff(), 0);
  EXPECT_EQ(mesh.triangles.maxCoeff(), 12499);
  // OpenSim frame, metres: a standing adult.
  const auto box = bounding_box(mesh);
  EXPECT_GT(box.sizes().y(), 1.4);
  EXPECT_LT(box.sizes().maxCoeff(), 2.2);
}

TEST(Obj, BashMarkers) {
  const ObjMesh obj = read_obj(test::data("bash-model/data/baselineModel/markers.obj"));
  ASSERT_EQ(obj.object_names.size(), 46u);
  ASSERT_EQ(obj.positions.rows(), 46);
  ASSERT_EQ(obj.face_count(), 46);
  EXPECT_EQ(obj.object_names[0], "AnkL");
  EXPECT_EQ(obj.object_names[2], "C7");
  EXPECT_EQ(obj.positions.row(0), Eigen::RowVector3d(-0.110544, -0.76028, 0.246441));
  for (int i = 0; i < 46; ++i) {
    EXPECT_EQ(obj.vertex_objects[i], i);  // one vertex per named object
    EXPECT_EQ(obj.face_size(i), 1);
    EXPECT_EQ(obj.face_objects[i], i);
    EXPECT_EQ(obj.face_vertices[i], i);
  }
  EXPECT_EQ(to_triangle_mesh(obj).triangles.rows(), 0);  // one-corner faces make no triangles
}

TEST(Obj, SharedOpenSimObjWithFaceNormals) {
  // blockMesh.obj: 98 v, 26 vn, 192 faces "a//n" (flat shading: a vertex meets several normals).
  const ObjMesh obj = read_obj(test::data("opensim-models/Geometry/blockMesh.obj"));
  EXPECT_EQ(obj.positions.rows(), 98);
  EXPECT_EQ(obj.normals.rows(), 26);
  EXPECT_EQ(obj.face_count(), 192);
  EXPECT_TRUE(obj.face_texcoords.empty());
  ASSERT_EQ(obj.face_normals.size(), obj.face_vertices.size());
  EXPECT_EQ(obj.face_vertices[0], 26);  // "f 27//9 28//9 50//9"
  EXPECT_EQ(obj.face_normals[0], 8);
  const TriangleMesh mesh = to_triangle_mesh(obj);
  EXPECT_EQ(mesh.triangles.rows(), 192);
  ASSERT_EQ(mesh.normals.rows(), 98);  // averaged per vertex, unit length
  for (Eigen::Index v = 0; v < 98; ++v) EXPECT_NEAR(mesh.normals.row(v).norm(), 1.0, 1e-12);
}

const std::string kSmall =
    "# a comment line\r\n"
    "mtllib none.mtl\r\n"
    "v 0 0 0\r\n"
    "v 1 0 0 1.0\r\n"          // optional w
    "v 1 1 0 0.5 0.5 0.5\r\n"  // vertex colours
    "v 0 1 0   # trailing comment\r\n"
    "vt 0 0\r\nvt 1 0\r\nvt 1 1 0\r\nvt 0.5\r\n"
    "vn 0 0 1\r\n"
    "f 1 2 3\r\n"  // before any g: group "default", before any o: object -1
    "o first thing\r\n"
    "g left arm\r\n"  // two names: one group "left arm"
    "usemtl skin\r\ns 1\r\n"
    "f -4/-4/-1 -3/-3/-1 -2/-2/-1 -1/-1/-1\r\n"  // relative indices, a quad
    "g other\r\n"
    "f 1//1 3//1 4//1\r\n"
    "g left arm\r\n"  // continues the group
    "o second\r\n"
    "fo 4/4 1/1 2/2\r\n"
    "l 1 2\r\np 3\r\n"
    "f 5 1 2\r\n"  // forward reference to the vertex on the next line
    "v 2 2 2\r\n";

TEST(Obj, SmallFileWrittenHere) {
  const ObjMesh obj = parse_obj(kSmall, "small.obj");
  ASSERT_EQ(obj.positions.rows(), 5);
  EXPECT_EQ(obj.positions.row(1), Eigen::RowVector3d(1, 0, 0));
  EXPECT_EQ(obj.positions.row(3), Eigen::RowVector3d(0, 1, 0));
  ASSERT_EQ(obj.texcoords.rows(), 4);
  EXPECT_EQ(obj.texcoords.row(2), Eigen::RowVector2d(1, 1));
  EXPECT_EQ(obj.texcoords.row(3), Eigen::RowVector2d(0.5, 0));
  ASSERT_EQ(obj.face_count(), 5);
  EXPECT_EQ(obj.face_offsets, (std::vector<int>{0, 3, 7, 10, 13, 16}));
  EXPECT_EQ(obj.face_vertices, (std::vector<int>{0, 1, 2, 0, 1, 2, 3, 0, 2, 3, 3, 0, 1, 4, 0, 1}));
  EXPECT_EQ(obj.face_texcoords, (std::vector<int>{-1, -1, -1, 0, 1, 2, 3, -1, -1, -1, 3, 0, 1, -1, -1, -1}));
  EXPECT_EQ(obj.face_normals, (std::vector<int>{-1, -1, -1, 0, 0, 0, 0, 0, 0, 0, -1, -1, -1, -1, -1, -1}));
  EXPECT_EQ(obj.group_names, (std::vector<std::string>{"default", "left arm", "other"}));
  EXPECT_EQ(obj.face_groups, (std::vector<int>{0, 1, 2, 1, 1}));
  EXPECT_EQ(obj.object_names, (std::vector<std::string>{"first thing", "second"}));
  EXPECT_EQ(obj.face_objects, (std::vector<int>{-1, 0, 0, 1, 1}));
  EXPECT_EQ(obj.vertex_objects, (std::vector<int>{-1, -1, -1, -1, 1}));

  const TriangleMesh mesh = to_triangle_mesh(obj);
  ASSERT_EQ(mesh.triangles.rows(), 1 + 2 + 1 + 1 + 1);
  EXPECT_EQ(mesh.triangles.row(1), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(mesh.triangles.row(2), Eigen::RowVector3i(0, 2, 3));
  EXPECT_EQ(mesh.normals.rows(), 0) << "not every corner has a normal";
}

TEST(Obj, NormalsPerVertexWhenConsistent) {
  const auto obj = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nvn 0 0 1\nf 1//1 2//1 3//2\n", "n.obj");
  const auto mesh = to_triangle_mesh(obj);
  ASSERT_EQ(mesh.normals.rows(), 3);
  EXPECT_EQ(mesh.normals.row(0), Eigen::RowVector3d(0, 0, 1));
  // A vertex used by no face: no per-vertex normals.
  EXPECT_EQ(to_triangle_mesh(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nvn 0 0 1\nf 1//1 2//1 3//1\n", "n.obj"))
                .normals.rows(),
            0);
}

TEST(Obj, ReadMeshDispatch) {
  const auto dir = test::scratch_dir("obj_dispatch");
  {
    std::ofstream(dir / "tri.OBJ") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::ofstream(dir / "tri.ply") << "ply\n";
    std::ofstream(dir / "noext") << "v 0 0 0\n";
  }
  EXPECT_EQ(read_mesh(dir / "tri.OBJ").triangles.rows(), 1);
  expect_input_error([&] { read_mesh(dir / "tri.ply"); },
                     "unsupported mesh format \".ply\": expected .vtp (VTK XML PolyData), .stl or .obj");
  expect_input_error([&] { read_mesh(dir / "noext"); }, "(no extension)");
  expect_input_error([&] { read_mesh(dir / "missing.obj"); }, "cannot open");
}

TEST(ObjMalformed, Inputs) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  ASSERT_NO_THROW(parse_obj(tri + "f 1 2 3\n", "x.obj"));
  expect_input_error([&] { parse_obj(tri + "f 1 2 0\n", "x.obj"); }, "x.obj:4: vertex index 0");
  expect_input_error([&] { parse_obj(tri + "f 1 2 3\nf 1 2 4\nf 1 2 3\n", "x.obj"); },
                     "x.obj:5: vertex index 4 is out of range: the file has 3 vertices");
  expect_input_error([&] { parse_obj(tri + "f 1 2 -4\n", "x.obj"); }, "x.obj:4: relative vertex index -4");
  expect_input_error([&] { parse_obj(tri + "f 1/1 2/1 3/1\n", "x.obj"); },
                     "texture coordinate index 1 is out of range");
  expect_input_error([&] { parse_obj(tri + "vn 0 0 1\nf 1//2 2//1 3//1\n", "x.obj"); },
                     "normal index 2 is out of range");
  expect_input_error([&] { parse_obj(tri + "f 1 2 99999999999\n", "x.obj"); }, "too large");
  expect_input_error([&] { parse_obj(tri + "f 1 2 x\n", "x.obj"); }, "expected a vertex index");
  expect_input_error([&] { parse_obj(tri + "f 1/1/1/1 2 3\n", "x.obj"); }, "expected a face corner");
  expect_input_error([&] { parse_obj(tri + "f 1// 2 3\n", "x.obj"); }, "expected a face corner");
  expect_input_error([&] { parse_obj(tri + "f 1/ 2 3\n", "x.obj"); }, "expected a face corner");
  expect_input_error([&] { parse_obj(tri + "f\n", "x.obj"); }, "at least one vertex");
  expect_input_error([&] { parse_obj("v 0 0\n", "x.obj"); }, "x.obj:1: expected 3 numbers (vertex coordinate)");
  expect_input_error([&] { parse_obj("v 0 0 zero\n", "x.obj"); }, "expected a number");
  expect_input_error([&] { parse_obj("v 0 0 nan\n", "x.obj"); }, "not finite");
  expect_input_error([&] { parse_obj("vt\n", "x.obj"); }, "expected 1 number (texture coordinate)");
  expect_input_error([&] { parse_obj("v 0 0 \\\n 0\n", "x.obj"); }, "line continuation");
  EXPECT_NO_THROW(parse_obj("# a comment ending in \\\n", "x.obj"));
  EXPECT_EQ(parse_obj("", "empty.obj").face_count(), 0);
}

TEST(ObjFuzzCorpus, ValidOnesParseHostileOnesAreInputErrors) {
  // Files named valid-* must parse; every other one is a hostile input that must be rejected
  // with an InputError (a crash, another exception or silent acceptance fails).
  for (const fs::path& file : test::fuzz_corpus("obj")) {
    SCOPED_TRACE(file.string());
    const bool valid = test::must_be_read(file);
    try {
      const auto mesh = to_triangle_mesh(parse_obj(read_file_bytes(file), file));
      if (mesh.triangles.size()) {
        EXPECT_GE(mesh.triangles.minCoeff(), 0);
        EXPECT_LT(mesh.triangles.maxCoeff(), mesh.vertices.rows());
      }
      EXPECT_TRUE(valid) << "a hostile input was accepted";
    } catch (const InputError& e) {
      EXPECT_FALSE(valid) << e.what();
    }
  }
}

}  // namespace
}  // namespace osimskin::io
