#include "osimskin/io/trc.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "support/fuzz_corpus.hpp"
#include "support/test_data.hpp"

namespace osimskin::io {
namespace {

namespace fs = std::filesystem;

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool same_values(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double x = a.data()[i], y = b.data()[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
  }
  return true;
}

bool mentions(const std::vector<std::string>& warnings, std::string_view word) {
  for (const auto& w : warnings) {
    if (w.find(word) != std::string::npos) return true;
  }
  return false;
}

// A two-marker file in `units` with `rows` appended under the header.
std::string small_trc(const std::string& units, const std::string& rows, const std::string& num_frames = "2") {
  return "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n"
         "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
         "100\t100\t" +
         num_frames + "\t2\t" + units + "\t100\t1\t" + num_frames +
         "\n"
         "Frame#\tTime\tA\t\t\tB\t\t\n"
         "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
         "\n" +
         rows;
}

std::string error_of(std::string_view text) {
  try {
    parse_trc(text, "bad.trc");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError for:\n" << text;
  return {};
}

void expect_position(const MarkerTable& t, std::size_t frame, std::size_t marker, double x, double y, double z) {
  const Eigen::Vector3d p = t.position(frame, marker);
  EXPECT_NEAR(p.x(), x, 1e-12) << "frame " << frame << " marker " << t.markers[marker];
  EXPECT_NEAR(p.y(), y, 1e-12) << "frame " << frame << " marker " << t.markers[marker];
  EXPECT_NEAR(p.z(), z, 1e-12) << "frame " << frame << " marker " << t.markers[marker];
}

TEST(Trc, EveryTrcFileUnderTheDataFolderReads) {
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(test::data_dir())) {
    if (!entry.is_regular_file() || entry.path().extension() != ".trc") continue;
    ++files;
    SCOPED_TRACE(entry.path().string());
    MarkerTable t;
    ASSERT_NO_THROW(t = read_trc(entry.path()));
    EXPECT_GT(t.frames(), 0u);
    EXPECT_GT(t.markers.size(), 0u);
    EXPECT_EQ(t.xyz.rows(), static_cast<Eigen::Index>(t.frames()));
    EXPECT_EQ(t.xyz.cols(), static_cast<Eigen::Index>(3 * t.markers.size()));
    EXPECT_EQ(t.frame_numbers.size(), t.frames());
    EXPECT_GT(t.data_rate_hz, 0.0);
    EXPECT_TRUE(t.metres_per_unit == 0.001 || t.metres_per_unit == 1.0) << t.units;
    // Markers on a person in a lab: within 10 m of the origin once in metres.
    EXPECT_LT(t.xyz.array().isNaN().select(0.0, t.xyz.array()).abs().maxCoeff(), 10.0);
    for (std::size_t f = 1; f < t.frames(); ++f) ASSERT_LE(t.time[f - 1], t.time[f]);
  }
  EXPECT_GE(files, 9u) << "the shared data folder looks incomplete: " << test::data_dir();
}

TEST(Trc, ConvertsMillimetresToMetresForGait2354Walking) {
  const MarkerTable t = read_trc(test::data("opensim-models/Pipelines/Gait2354_Simbody/subject01_walk1.trc"));
  EXPECT_EQ(t.units, "mm");
  EXPECT_EQ(t.metres_per_unit, 0.001);
  EXPECT_EQ(t.data_rate_hz, 60.0);
  EXPECT_EQ(t.camera_rate_hz, 60.0);
  ASSERT_EQ(t.markers.size(), 41u);
  EXPECT_EQ(t.markers.front(), "R.ASIS");
  EXPECT_EQ(t.marker_index("V.Sacral"), 2);
  EXPECT_EQ(t.marker_index("no such marker"), -1);
  ASSERT_EQ(t.frames(), 151u);
  EXPECT_EQ(t.frame_numbers.front(), 1);
  EXPECT_EQ(t.frame_numbers.back(), 151);
  EXPECT_EQ(t.time.back(), 2.5);
  expect_position(t, 0, 0, 0.61724762, 1.05527502, 0.17078198);
  expect_position(t, 150, 40, 0.61413971, 1.77627051, 0.02329867);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
}

TEST(Trc, ConvertsMillimetresToMetresForHamnerRunning) {
  const MarkerTable t = read_trc(test::data("opensim-models/Pipelines/Hamner/subject02_running.trc"));
  EXPECT_EQ(t.metres_per_unit, 0.001);
  ASSERT_EQ(t.frames(), 600u);
  ASSERT_EQ(t.markers.size(), 41u);
  expect_position(t, 0, 0, 0.8090094, 1.03451831, -0.06461081);
  expect_position(t, 599, 0, 0.86784558, 1.04180701, -0.06799052);
  EXPECT_EQ(t.time.back(), 9.983);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
}

// The values line pads with empty cells that the keys line does not have.
TEST(Trc, MapsHeaderKeysToValuesByNameDespitePadding) {
  const MarkerTable t = read_trc(test::data("opensim-models/Pipelines/Rajagopal/ExpData/motion_capture_walk.trc"));
  EXPECT_EQ(t.data_rate_hz, 100.0);
  EXPECT_EQ(t.units, "mm");
  ASSERT_EQ(t.frames(), 238u);
  ASSERT_EQ(t.markers.size(), 41u);
  EXPECT_EQ(t.markers.front(), "R.Shoulder");
  expect_position(t, 0, 0, -0.65263, 1.529542, -0.09452);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
}

TEST(Trc, ReadsBlankCellsAndNaNSpellingsAsMissing) {
  const MarkerTable t = read_trc(test::data("opensim-core/OpenSim/Common/Test/exampleFormat.trc"));
  EXPECT_EQ(t.units, "m");
  EXPECT_EQ(t.metres_per_unit, 1.0);
  ASSERT_EQ(t.frames(), 5u);
  EXPECT_TRUE(t.position(0, 0).array().isNaN().all());  // blank cells
  expect_position(t, 0, 1, -0.152, 0.245, -1.71);
  EXPECT_TRUE(t.position(2, 1).array().isNaN().all());  // Nan nan NAN
  expect_position(t, 4, 2, -0.0517, 0.305, -1.7);       // last line has no line end

  const MarkerTable cases = read_trc(test::data("opensim-core/OpenSim/Common/Test/dataWithNaNsOfDifferentCases.trc"));
  const int thigh = cases.marker_index("thigh");
  ASSERT_EQ(thigh, 8);
  for (std::size_t f = 0; f < cases.frames(); ++f) EXPECT_TRUE(cases.position(f, thigh).array().isNaN().all()) << f;
  expect_position(cases, 0, 0, 0.175798014, -0.333753526, 0.033121135);
}

TEST(Trc, ReadsENotation) {
  const MarkerTable t = read_trc(test::data("opensim-core/OpenSim/Common/Test/dataWithEformat.trc"));
  EXPECT_NEAR(t.data_rate_hz, 119.88012, 1e-12);
  ASSERT_EQ(t.markers.size(), 14u);
  expect_position(t, 0, 0, -0.273, 0.0746, -1.57);
}

TEST(Trc, ReadsACrlfCopyLikeTheOriginal) {
  const fs::path original = test::data("opensim-models/Pipelines/Gait2354_Simbody/subject01_walk1.trc");
  std::string crlf;
  for (char c : read_bytes(original)) {
    if (c == '\n') crlf.push_back('\r');
    crlf.push_back(c);
  }
  const fs::path copy = test::scratch_dir("trc-crlf") / "walk_crlf.trc";
  std::ofstream(copy, std::ios::binary) << crlf;
  const MarkerTable a = read_trc(original);
  const MarkerTable b = read_trc(copy);
  EXPECT_EQ(a.markers, b.markers);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.frame_numbers, b.frame_numbers);
  EXPECT_TRUE(same_values(a.xyz, b.xyz));
  EXPECT_TRUE(b.warnings.empty()) << ::testing::PrintToString(b.warnings);
}

TEST(Trc, ConvertsEveryUnitSpelling) {
  for (const auto& [units, metres] : std::vector<std::pair<std::string, double>>{{"mm", 0.001},
                                                                                 {"MM", 0.001},
                                                                                 {"Mm", 0.001},
                                                                                 {"cm", 0.01},
                                                                                 {"CM", 0.01},
                                                                                 {"m", 1.0},
                                                                                 {"M", 1.0},
                                                                                 {"meters", 1.0},
                                                                                 {"millimetres", 0.001}}) {
    const MarkerTable t = parse_trc(small_trc(units, "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t4\t5\t6\n"), "u.trc");
    EXPECT_EQ(t.units, units);
    EXPECT_EQ(t.metres_per_unit, metres) << units;
    EXPECT_DOUBLE_EQ(t.xyz(0, 5), 6 * metres) << units;
  }
}

TEST(Trc, FillsShortRowsWithNaNAndWarnsAboutCounts) {
  const MarkerTable t = parse_trc(small_trc("mm",
                                            "1\t0\t1000\t2000\t3000\n"  // B left out
                                            "2\t0.01\t\t\t\t4000\t\t6000\t\t\t\n"
                                            "3\t0.02\n"  // no markers at all
                                            "\n\n",
                                            "5"),
                                  "short.trc");
  ASSERT_EQ(t.frames(), 3u);
  expect_position(t, 0, 0, 1.0, 2.0, 3.0);
  EXPECT_TRUE(t.position(0, 1).array().isNaN().all());
  EXPECT_TRUE(t.position(1, 0).array().isNaN().all());
  EXPECT_EQ(t.position(1, 1).x(), 4.0);
  EXPECT_TRUE(std::isnan(t.position(1, 1).y()));  // each coordinate on its own
  EXPECT_EQ(t.position(1, 1).z(), 6.0);
  EXPECT_TRUE(t.xyz.row(2).array().isNaN().all());
  EXPECT_TRUE(mentions(t.warnings, "NumFrames says 5 but the file has 3")) << ::testing::PrintToString(t.warnings);
  EXPECT_EQ(t.warnings.size(), 1u);
  EXPECT_THROW(t.position(3, 0), std::out_of_range);
  EXPECT_THROW(t.position(0, 2), std::out_of_range);
}

TEST(Trc, ReadsSpaceSeparatedRowsAndHeaderWithoutTheEmptyLine) {
  const std::string text =
      "PathFileType 4 (X/Y/Z) spaces.trc\r\n"
      "DataRate CameraRate NumFrames NumMarkers Units\r\n"
      "50 60 1 3 m\r\n"
      "Frame#\tTime\tA\t\t\tA\t\t\r\n"
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\r\n"
      "7  0.5  1e-1 2E+0 -3.5e-1   4 5 6  \r\n";
  const MarkerTable t = parse_trc(text, "spaces.trc");
  EXPECT_EQ(t.data_rate_hz, 50.0);
  EXPECT_EQ(t.camera_rate_hz, 60.0);
  EXPECT_EQ(t.frame_numbers, std::vector<int>{7});
  expect_position(t, 0, 0, 0.1, 2.0, -0.35);
  expect_position(t, 0, 1, 4, 5, 6);
  EXPECT_EQ(t.marker_index("A"), 0);
  EXPECT_TRUE(mentions(t.warnings, "NumMarkers says 3 but line 4 names 2")) << ::testing::PrintToString(t.warnings);
  EXPECT_TRUE(mentions(t.warnings, "duplicate marker names: A"));
}

TEST(Trc, SkipsAUtf8ByteOrderMarkAndReadsLoneCarriageReturns) {
  std::string text = "\xEF\xBB\xBF" + small_trc("m", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t7\t8\t9\n");
  std::replace(text.begin(), text.end(), '\n', '\r');
  const MarkerTable t = parse_trc(text, "cr.trc");
  ASSERT_EQ(t.frames(), 2u);
  expect_position(t, 1, 0, 7, 8, 9);
  EXPECT_TRUE(t.position(1, 1).array().isNaN().all());
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
}

TEST(Trc, RefusesMalformedFilesNamingTheLine) {
  const std::string full = small_trc("mm", "1\t0\t1\t2\t3\t4\t5\t6\n");
  // Truncated after each header line.
  std::size_t cut = 0;
  for (int line = 1; line <= 3; ++line) {
    cut = full.find('\n', cut) + 1;
    const std::string e = error_of(full.substr(0, cut));
    EXPECT_NE(e.find("bad.trc:" + std::to_string(line + 1) + ": the header ends early"), std::string::npos) << e;
  }
  cut = full.find('\n', cut) + 1;
  std::string e = error_of(full.substr(0, cut));
  EXPECT_NE(e.find("bad.trc:5: expected the coordinate line"), std::string::npos) << e;
  EXPECT_NE(e.find("found the end of the file"), std::string::npos) << e;

  e = error_of("");
  EXPECT_NE(e.find("bad.trc:1: the header ends early"), std::string::npos) << e;

  e = error_of(small_trc("mm", "1\t0\t1\t2\t3\t4\tfive\t6\n"));
  EXPECT_NE(e.find("bad.trc:7: cell 7 ('five', Y of marker 'B') is not a number"), std::string::npos) << e;

  e = error_of(small_trc("mm", "1\t0\t1\t2\t3\t4\t5\t6\t7\n"));
  EXPECT_NE(e.find("bad.trc:7:"), std::string::npos) << e;
  EXPECT_NE(e.find("at most 8 cells"), std::string::npos) << e;

  e = error_of(small_trc("ft", "1\t0\n"));
  EXPECT_NE(e.find("bad.trc:3: unknown Units 'ft'"), std::string::npos) << e;

  e = error_of(small_trc("mm", "1\t0.1\n2\t0.05\n"));
  EXPECT_NE(e.find("bad.trc:8:"), std::string::npos) << e;
  EXPECT_NE(e.find("never decrease"), std::string::npos) << e;

  e = error_of(small_trc("mm", "1.5\t0\n"));
  EXPECT_NE(e.find("bad.trc:7: frame number '1.5'"), std::string::npos) << e;

  e = error_of(small_trc("mm", "\t0\t1\n"));
  EXPECT_NE(e.find("bad.trc:7: frame number ''"), std::string::npos) << e;

  e = error_of(small_trc("mm", "1\n"));
  EXPECT_NE(e.find("bad.trc:7: row ends after the frame number"), std::string::npos) << e;

  e = error_of(small_trc("mm", "1\tnan\n"));
  EXPECT_NE(e.find("bad.trc:7: time 'nan'"), std::string::npos) << e;

  e = error_of("PathFileType\t4\nDataRate\tUnits\n0\tmm\nFrame#\tTime\n");
  EXPECT_NE(e.find("bad.trc:3: DataRate '0' is not a positive number"), std::string::npos) << e;

  e = error_of("PathFileType\t4\nDataRate\tUnits\n100\nFrame#\tTime\n");
  EXPECT_NE(e.find("bad.trc:3: no value for the header key Units"), std::string::npos) << e;

  e = error_of("PathFileType\t4\nDataRate\tNumFrames\n100\t1\nFrame#\tTime\n");
  EXPECT_NE(e.find("bad.trc:2: no Units key"), std::string::npos) << e;

  e = error_of("Frame#\tTime\tA\n");
  EXPECT_NE(e.find("bad.trc:1: expected the first line to start with PathFileType"), std::string::npos) << e;

  e = error_of("PathFileType\t4\n100\t100\t1\nFrame#\tTime\n");
  EXPECT_NE(e.find("bad.trc:2: expected the header keys"), std::string::npos) << e;

  e = error_of("PathFileType\t4\nDataRate\tUnits\n100\tmm\nTime\tA\n");
  EXPECT_NE(e.find("bad.trc:4: expected the marker-name line"), std::string::npos) << e;

  e = error_of("PathFileType\t4\nDataRate\tUnits\n100\tmm\nFrame#\tTime\tA\n1\t0\t1\t2\t3\n");
  EXPECT_NE(e.find("bad.trc:5: expected the coordinate line"), std::string::npos) << e;
}

TEST(Trc, AcceptsAHeaderWithNoMarkersOrNoFrames) {
  const MarkerTable none =
      parse_trc("PathFileType\t4\nDataRate\tUnits\n30\tm\nFrame#\tTime\n1\t0\n2\t0.5\n", "none.trc");
  EXPECT_TRUE(none.markers.empty());
  EXPECT_EQ(none.frames(), 2u);
  EXPECT_EQ(none.xyz.cols(), 0);
  EXPECT_EQ(none.camera_rate_hz, 30.0);  // DataRate when CameraRate is absent

  const MarkerTable empty = parse_trc(small_trc("mm", ""), "empty.trc");
  EXPECT_EQ(empty.frames(), 0u);
  EXPECT_EQ(empty.xyz.rows(), 0);
  EXPECT_EQ(empty.xyz.cols(), 6);
  EXPECT_TRUE(mentions(empty.warnings, "NumFrames says 2 but the file has 0"));
}

TEST(Trc, FuzzRegressionInputsReadOrAreRefused) {
  for (const fs::path& file : test::fuzz_corpus("trc")) {
    SCOPED_TRACE(file.string());
    try {
      const MarkerTable t = parse_trc(read_bytes(file), file);
      EXPECT_EQ(t.xyz.cols(), static_cast<Eigen::Index>(3 * t.markers.size()));
      EXPECT_EQ(t.xyz.rows(), static_cast<Eigen::Index>(t.frames()));
      EXPECT_EQ(t.frame_numbers.size(), t.frames());
      if (t.frames() > 0 && !t.markers.empty()) (void)t.position(t.frames() - 1, t.markers.size() - 1);
    } catch (const InputError&) {
    }
  }
}

}  // namespace
}  // namespace osimskin::io
