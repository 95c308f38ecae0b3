// Tests for the OpenSim-style geometry file lookup, on folders made here and on the shared data.
#include "osimskin/io/geometry_lookup.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "support/test_data.hpp"

namespace osimskin::io {
namespace {

namespace fs = std::filesystem;

void touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << "x";
}

// model/  model/Geometry/  extra1/  extra2/  data/opensim-models/Geometry/
struct Layout {
  fs::path root, model, geometry, extra1, extra2, data, data_geometry;
  explicit Layout(const std::string& name)
      : root(test::scratch_dir(name)),
        model(root / "model"),
        geometry(model / "Geometry"),
        extra1(root / "extra1"),
        extra2(root / "extra2"),
        data(root / "data"),
        data_geometry(data / "opensim-models" / "Geometry") {
    for (const auto& d : {model, geometry, extra1, extra2, data_geometry}) fs::create_directories(d);
  }
  std::optional<fs::path> find(const std::string& mesh) const {
    return find_geometry_file(mesh, model, {extra1, extra2}, data);
  }
};

TEST(GeometryLookup, OrderModelDirGeometryExtrasDataDir) {
  const Layout l("lookup_order");
  EXPECT_EQ(l.find("bone.vtp"), std::nullopt);
  touch(l.data_geometry / "bone.vtp");
  EXPECT_EQ(l.find("bone.vtp"), l.data_geometry / "bone.vtp");
  touch(l.extra2 / "bone.vtp");
  EXPECT_EQ(l.find("bone.vtp"), l.extra2 / "bone.vtp");
  touch(l.extra1 / "bone.vtp");
  EXPECT_EQ(l.find("bone.vtp"), l.extra1 / "bone.vtp");
  touch(l.geometry / "bone.vtp");
  EXPECT_EQ(l.find("bone.vtp"), l.geometry / "bone.vtp");
  touch(l.model / "bone.vtp");
  EXPECT_EQ(l.find("bone.vtp"), l.model / "bone.vtp");
  // No data dir: that place is skipped.
  EXPECT_EQ(find_geometry_file("only_in_data.vtp", l.model, {}, {}), std::nullopt);
  touch(l.data_geometry / "only_in_data.vtp");
  EXPECT_EQ(find_geometry_file("only_in_data.vtp", l.model, {}, {}), std::nullopt);
  EXPECT_EQ(find_geometry_file("only_in_data.vtp", l.model, {}, l.data), l.data_geometry / "only_in_data.vtp");

  const auto tried = geometry_candidates("bone.vtp", l.model, {l.extra1, l.extra2}, l.data);
  EXPECT_EQ(tried, (std::vector<fs::path>{l.model / "bone.vtp", l.geometry / "bone.vtp", l.extra1 / "bone.vtp",
                                          l.extra2 / "bone.vtp", l.data_geometry / "bone.vtp"}));
}

TEST(GeometryLookup, AbsoluteNamesAndSubfoldersAndBackslashes) {
  const Layout l("lookup_absolute");
  touch(l.extra1 / "abs.vtp");
  touch(l.model / "abs.vtp");
  EXPECT_EQ(l.find((l.extra1 / "abs.vtp").string()), l.extra1 / "abs.vtp");  // as given, not model/
  EXPECT_EQ(l.find((l.extra2 / "abs.vtp").string()), std::nullopt);          // absolute: nowhere else
  touch(l.model / "sub" / "deep.vtp");
  EXPECT_EQ(l.find("sub/deep.vtp"), l.model / "sub" / "deep.vtp");
  EXPECT_EQ(l.find("sub\\deep.vtp"), l.model / "sub" / "deep.vtp");  // written on Windows
  EXPECT_EQ(l.find(""), std::nullopt);
  // A folder with the name is not a file.
  fs::create_directories(l.geometry / "folder.vtp");
  EXPECT_EQ(l.find("folder.vtp"), std::nullopt);
}

TEST(GeometryLookup, CaseInsensitiveFallbackAfterEveryExactMatch) {
  const Layout l("lookup_case");
  touch(l.geometry / "Femur_R.VTP");
  EXPECT_EQ(l.find("femur_r.vtp"), l.geometry / "Femur_R.VTP");
  // An exact match anywhere in the order beats a case-insensitive one earlier in it.
  touch(l.extra2 / "femur_r.vtp");
  EXPECT_EQ(l.find("femur_r.vtp"), l.extra2 / "femur_r.vtp");
  // Several case variants in one folder: the alphabetically first.
  touch(l.extra1 / "TIBIA.vtp");
  touch(l.extra1 / "Tibia.vtp");
  EXPECT_EQ(l.find("tibia.vtp"), l.extra1 / "TIBIA.vtp");
  // Folder components are not case-folded.
  touch(l.model / "Sub" / "x.vtp");
  EXPECT_EQ(l.find("sub/x.vtp"), std::nullopt);
  EXPECT_EQ(l.find("Sub/X.vtp"), l.model / "Sub" / "x.vtp");
  // Absolute names too.
  EXPECT_EQ(l.find((l.geometry / "FEMUR_R.vtp").string()), l.geometry / "Femur_R.VTP");
}

TEST(GeometryLookup, ExtensionsAreNeverSubstituted) {
  const Layout l("lookup_extension");
  touch(l.geometry / "bone.obj");
  touch(l.geometry / "bone.stl");
  EXPECT_EQ(l.find("bone.vtp"), std::nullopt);
  EXPECT_EQ(l.find("bone"), std::nullopt);
  EXPECT_EQ(l.find("bone.obj"), l.geometry / "bone.obj");
}

TEST(GeometryLookup, SharedGeometryFolderViaDataDir) {
  // A model elsewhere finds the OpenSim geometry through the data dir, as through OpenSim's
  // installation Geometry folder.
  const auto dir = test::scratch_dir("lookup_shared");
  const auto found = find_geometry_file("femur_r.vtp", dir, {}, test::data_dir());
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(*found, test::data("opensim-models/Geometry/femur_r.vtp"));
  // gait2392's model folder has no Geometry/ of its own.
  const auto model_dir = test::data("opensim-models/Models/Gait2392_Simbody");
  EXPECT_EQ(find_geometry_file("r_pelvis.vtp", model_dir, {}, test::data_dir()),
            test::data("opensim-models/Geometry/r_pelvis.vtp"));
  EXPECT_EQ(find_geometry_file("R_PELVIS.vtp", model_dir, {}, test::data_dir()),
            test::data("opensim-models/Geometry/r_pelvis.vtp"));
}

}  // namespace
}  // namespace osimskin::io
