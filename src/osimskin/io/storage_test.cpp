#include "osimskin/io/storage.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/error.hpp"
#include "support/fuzz_corpus.hpp"
#include "support/test_data.hpp"

namespace osimskin::io {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary);
  out << bytes;
}

std::string to_crlf(const std::string& text) {
  std::string out;
  out.reserve(text.size() + text.size() / 16);
  for (char c : text) {
    if (c == '\n') out.push_back('\r');
    out.push_back(c);
  }
  return out;
}

std::vector<fs::path> folder_contents(const fs::path& folder) {
  std::vector<fs::path> entries;
  for (const auto& entry : fs::directory_iterator(folder)) entries.push_back(entry.path());
  return entries;
}

// Bitwise equality with NaN == NaN, for round trips.
bool same_values(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double x = a.data()[i], y = b.data()[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
    if (x == 0 && std::signbit(x) != std::signbit(y)) return false;
  }
  return true;
}

// The InputError that `parse` throws on `text`; fails the test when there is none.
std::string error_of(std::string_view text, const char* name = "bad.sto") {
  try {
    parse_storage(text, name);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError for:\n" << text;
  return {};
}

bool mentions(const std::vector<std::string>& warnings, std::string_view word) {
  for (const auto& w : warnings) {
    if (w.find(word) != std::string::npos) return true;
  }
  return false;
}

fs::path kinematics_1khz() {
  return test::data("opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_walk1_Kinematics.sto");
}

// Every table in the shared data either reads into a consistent Table or is refused with an
// InputError that names the file; nothing else (no crash, no other exception type).
TEST(Storage, EveryMotAndStoFileUnderTheDataFolderReadsOrIsRefused) {
  std::size_t files = 0;
  std::vector<std::string> refused;
  for (const auto& entry : fs::recursive_directory_iterator(test::data_dir())) {
    const auto ext = entry.path().extension();
    if (!entry.is_regular_file() || (ext != ".mot" && ext != ".sto")) continue;
    ++files;
    try {
      const Table table = read_storage(entry.path());
      EXPECT_EQ(table.values.rows(), static_cast<Eigen::Index>(table.rows())) << entry.path();
      EXPECT_EQ(table.values.cols(), static_cast<Eigen::Index>(table.labels.size())) << entry.path();
      EXPECT_GT(table.rows(), 0u) << entry.path();
      for (std::size_t r = 1; r < table.rows(); ++r) ASSERT_LE(table.time[r - 1], table.time[r]) << entry.path();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(entry.path().string()), std::string::npos) << e.what();
      refused.push_back(e.what());
    }
  }
  EXPECT_GE(files, 40u) << "the shared data folder looks incomplete: " << test::data_dir();
  // Every real file is one OpenSim reads, so none should be refused.
  EXPECT_TRUE(refused.empty()) << ::testing::PrintToString(refused);
}

TEST(Storage, ReadsVersion1KinematicsAt1kHz) {
  const Table t = read_storage(kinematics_1khz());
  EXPECT_EQ(t.name, "Coordinates");
  EXPECT_EQ(t.version, 1);
  EXPECT_EQ(t.header_in_degrees, std::optional<bool>(true));
  EXPECT_EQ(t.data_type, "double");
  ASSERT_EQ(t.rows(), 1500u);
  ASSERT_EQ(t.labels.size(), 23u);
  EXPECT_EQ(t.labels.front(), "pelvis_tilt");
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
  EXPECT_DOUBLE_EQ(t.time.front(), 0.5);
  EXPECT_DOUBLE_EQ(t.time.back(), 1.999);
  EXPECT_NEAR(t.time[1] - t.time[0], 0.001, 1e-12);
  EXPECT_DOUBLE_EQ(t.values(0, 0), 4.52639516);
  EXPECT_DOUBLE_EQ(t.values(0, 1), 0.04444981);
  EXPECT_DOUBLE_EQ(t.values(1499, 2), 4.25705981);
  const std::vector<std::pair<std::string, std::string>> header = {
      {"version", "1"}, {"nRows", "1500"}, {"nColumns", "24"}, {"inDegrees", "yes"}};
  EXPECT_EQ(t.header, header);
}

// The header says inDegrees=no, yet the angles are degrees: the reader reports the claim and
// returns the numbers as written.
TEST(Storage, ReportsInDegreesNoAndKeepsTheValuesAsWritten) {
  const Table t = read_storage(test::data(
      "opensim-models/Pipelines/Gait2392_Simbody/OutputReference/ResultsForward/subject01_walk1_Kinematics_q.sto"));
  EXPECT_EQ(t.header_in_degrees, std::optional<bool>(false));
  ASSERT_EQ(t.rows(), 175u);
  EXPECT_EQ(t.labels.front(), "pelvis_tx");
  ASSERT_GE(t.column("pelvis_tilt"), 0);
  EXPECT_DOUBLE_EQ(t.values(0, t.column("pelvis_tilt")), 4.57909802);
  EXPECT_DOUBLE_EQ(t.time.front(), 0.8);
}

TEST(Storage, ReadsSimmHeaderWithoutVersionLine) {
  const Table t =
      read_storage(test::data("opensim-core/Applications/Analyze/tests/resources/arm26_InverseKinematics.mot"));
  EXPECT_EQ(t.name, "inverse kinematics");
  EXPECT_EQ(t.version, 0);
  EXPECT_FALSE(t.header_in_degrees.has_value());
  const std::vector<std::pair<std::string, std::string>> header = {
      {"nRows", "121"},    {"nColumns", "12"}, {"name", "inverse kinematics"}, {"datacolumns", "12"},
      {"datarows", "121"}, {"otherdata", "1"}, {"range", "0.000000 1.000000"}};
  EXPECT_EQ(t.header, header);
  ASSERT_EQ(t.rows(), 121u);
  ASSERT_EQ(t.labels.size(), 11u);
  EXPECT_EQ(t.labels[0], "r_shoulder_elev");
  // Cells padded with spaces as well as tabs.
  EXPECT_DOUBLE_EQ(t.values(0, 0), -0.36571172);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);

  const Table ik =
      read_storage(test::data("opensim-models/Pipelines/Gait2392_Simbody/OutputReference/subject01_walk1_ik.mot"));
  EXPECT_EQ(ik.name, "first trial");
  EXPECT_EQ(ik.labels.size(), 164u);
  EXPECT_EQ(ik.rows(), 211u);
}

TEST(Storage, ReadsOpenSim4LabelsWithSlashesAndBars) {
  const Table states = read_storage(
      test::data("opensim-core/Applications/CMC/tests/resources/gait10dof18musc_std_walk_subject_states_unix.sto"));
  EXPECT_EQ(states.column("/jointset/ground_pelvis/pelvis_tilt/value"), 0);
  EXPECT_GT(states.column("/forceset/soleus_r/activation"), 0);
  EXPECT_EQ(states.column("soleus_r.activation"), -1);

  const Table lengths = read_storage(
      test::data("opensim-core/OpenSim/Tests/Wrapping/std_testGeometryPathWrapping_walk_gait1018_muscle_lengths.sto"));
  EXPECT_EQ(lengths.version, 3);
  EXPECT_EQ(lengths.data_type, "double");
  EXPECT_TRUE(lengths.name.empty());
  ASSERT_EQ(lengths.header.size(), 3u);
  EXPECT_EQ(lengths.header[2].first, "OpenSimVersion");
  EXPECT_EQ(lengths.header[2].second, "4.4.1-2023-07-13-a6f1af567");
  EXPECT_EQ(lengths.column("/forceset/hamstrings_r|length"), 0);
  EXPECT_DOUBLE_EQ(lengths.values(0, 0), 0.4510537601596267);
}

TEST(Storage, ReadsMocoHeaderWithKeysInAnyOrderAndNoNameLine) {
  const Table t =
      read_storage(test::data("opensim-core/OpenSim/Moco/Test/std_testMocoInverse_subject_18musc_solution.sto"));
  EXPECT_TRUE(t.name.empty());
  EXPECT_EQ(t.version, 3);
  EXPECT_EQ(t.header_in_degrees, std::optional<bool>(false));
  ASSERT_FALSE(t.header.empty());
  EXPECT_EQ(t.header.front().first, "inDegrees");
  EXPECT_EQ(t.header[1], (std::pair<std::string, std::string>{"num_controls", "33"}));
  EXPECT_EQ(t.column("/forceset/bifemsh_r/activation"), 0);
  EXPECT_DOUBLE_EQ(t.time.front(), 0.45);
}

TEST(Storage, ReadsStaticOptimizationActivationsWithReserveColumns) {
  const Table t = read_storage(
      test::data("opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/OutputReference/ResultsStaticOptimization/"
                 "subject01_StaticOptimization_activation.sto"));
  EXPECT_EQ(t.name, "Static Optimization");
  EXPECT_EQ(t.header_in_degrees, std::optional<bool>(false));
  ASSERT_EQ(t.labels.size(), 98u);
  EXPECT_EQ(t.labels.front(), "glut_med1_r");
  EXPECT_EQ(t.labels.back(), "MZ");
  ASSERT_EQ(t.rows(), 151u);
  EXPECT_NEAR(t.time[1] - t.time[0], 0.01, 1e-12);
  EXPECT_DOUBLE_EQ(t.values(0, 0), 0.04125781643263973925);
  EXPECT_DOUBLE_EQ(t.values(150, 1), 0.19003274661010721713);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
}

TEST(Storage, ReadsVec3ColumnsAsSuffixedComponents) {
  const Table t = read_storage(test::data("opensim-core/OpenSim/Common/Test/sampleOutputsVec3.sto"));
  EXPECT_EQ(t.data_type, "Vec3");
  EXPECT_EQ(t.version, 2);
  const std::vector<std::string> labels = {"/model/ball|linear_velocity_1",      "/model/ball|linear_velocity_2",
                                           "/model/ball|linear_velocity_3",      "/model/ball|angular_acceleration_1",
                                           "/model/ball|angular_acceleration_2", "/model/ball|angular_acceleration_3"};
  EXPECT_EQ(t.labels, labels);
  ASSERT_GE(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.values(1, 0), -0.02576128568566367);
  EXPECT_EQ(t.values(1, 1), 0.0);
  EXPECT_DOUBLE_EQ(t.time.back(), 0.5);
  EXPECT_DOUBLE_EQ(t.values(t.rows() - 1, 0), 2.067560653664895);
}

TEST(Storage, ReadsQuotedHeaderLinesPaddedWithTabs) {
  const Table t =
      read_storage(test::data("opensim-core/Applications/Analyze/tests/resources/DoublePendulum_controls.sto"));
  EXPECT_EQ(t.name, "arm26_controls");
  ASSERT_EQ(t.labels.size(), 6u);
  EXPECT_EQ(t.labels.front(), "TRIlong.excitation");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.time.back(), 10.0);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);  // "Nrows=2" is nRows
}

TEST(Storage, WarnsWhenNRowsDisagreesWithTheData) {
  const Table t = read_storage(test::data("opensim-models/Tutorials/Intro_to_Musculoskeletal_Modeling/crouch2.mot"));
  EXPECT_EQ(t.name, "crouch2_gait");
  EXPECT_EQ(t.version, 1);
  EXPECT_EQ(t.header_in_degrees, std::optional<bool>(true));
  EXPECT_EQ(t.labels.size(), 17u);
  EXPECT_EQ(t.rows(), 101u);  // the header says nRows=120
  EXPECT_TRUE(mentions(t.warnings, "nRows=120")) << ::testing::PrintToString(t.warnings);
}

TEST(Storage, SurvivesTheHeaderAndRowQuirks) {
  // Leading blank line, no version line, keys in another order, header padded with tabs,
  // CRLF, tab-separated labels with dots, space-separated data, NaN spellings, trailing
  // whitespace on rows and blank lines at the end.
  const std::string text =
      "\r\n"
      "my motion\t\t\r\n"
      "inDegrees=yes\t\r\n"
      "nColumns=4\r\n"
      "nRows=3\t\t\r\n"
      "Units are S.I. units\r\n"
      "endheader\t\r\n"
      "Time\tR.ASIS_tx\tpelvis_tilt\tjoint|value\r\n"
      "0.0 1.5 NaN 3e2 \t\r\n"
      "0.1   -1.#IND  nan  -inf\r\n"
      "0.1\t2\t3\t4\t\r\n"
      "\r\n"
      "   \r\n";
  const Table t = parse_storage(text, "quirks.mot");
  EXPECT_EQ(t.file, fs::path("quirks.mot"));
  EXPECT_EQ(t.name, "my motion");
  EXPECT_EQ(t.version, 0);
  EXPECT_EQ(t.header_in_degrees, std::optional<bool>(true));
  EXPECT_EQ(t.labels, (std::vector<std::string>{"R.ASIS_tx", "pelvis_tilt", "joint|value"}));
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.time, (std::vector<double>{0.0, 0.1, 0.1}));  // equal neighbours are allowed
  EXPECT_EQ(t.values(0, 0), 1.5);
  EXPECT_TRUE(std::isnan(t.values(0, 1)));
  EXPECT_EQ(t.values(0, 2), 300.0);
  EXPECT_TRUE(std::isnan(t.values(1, 0)));
  EXPECT_TRUE(std::isnan(t.values(1, 1)));
  EXPECT_EQ(t.values(1, 2), -kInf);
  EXPECT_EQ(t.values(2, 2), 4.0);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
}

TEST(Storage, SplitsLabelsOnSpacesWhenTheLineHasNoTabs) {
  const Table t = parse_storage("endheader\ntime  a b\n0 1 2\n1 3 4", "spaces.sto");
  EXPECT_TRUE(t.name.empty());
  EXPECT_EQ(t.labels, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(t.values(1, 1), 4.0);
}

// OpenSim's own storage test file testDiff.sto (OpenSim/Common/Test), byte for byte: a version 0
// header, whitespace lines after endheader, a label line mixing a tab and a space, rows mixing
// them too. Storage splits labels on spaces and tabs alike: time, v1, v2.
TEST(Storage, SplitsAVersion1LabelLineOnTabsAndSpacesAsOpenSimsStorageDoes) {
  const Table t = parse_storage(
      "testStorage\nnRows=2\nnColumns=3\nendheader\n\t\t\n\t\t  \n \ntime\tv1 v2\n1.\t10\t20.\n2. 20\t\t40\n",
      "testDiff.sto");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"v1", "v2"}));
  EXPECT_EQ(t.time, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(t.values(0, 0), 10.0);
  EXPECT_EQ(t.values(0, 1), 20.0);
  EXPECT_EQ(t.values(1, 0), 20.0);
  EXPECT_EQ(t.values(1, 1), 40.0);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
  // A doubled tab separates two labels, not an empty one.
  EXPECT_EQ(parse_storage("endheader\ntime\t\ta\n0\t1\n", "tabs.sto").labels, (std::vector<std::string>{"a"}));
}

// STOFileAdapter (version 2 and later) splits labels on tabs alone and drops empty ones, so a
// label may hold a space; where the version's rule does not fit the rows and the other does
// (a version 1 file whose labels hold spaces), the other is used and a warning says so.
TEST(Storage, SplitsAVersion2LabelLineOnTabsAloneAsSTOFileAdapterDoes) {
  const Table v2 = parse_storage("version=2\nDataType=double\nendheader\ntime\tABC DEF\tc\t\n0\t1\t2\n", "v2.sto");
  EXPECT_EQ(v2.labels, (std::vector<std::string>{"ABC DEF", "c"}));
  EXPECT_TRUE(v2.warnings.empty()) << ::testing::PrintToString(v2.warnings);
  const Table v1 = parse_storage("version=1\nendheader\ntime\thip flexion\tknee\n0\t1\t2\n", "v1.sto");
  EXPECT_EQ(v1.labels, (std::vector<std::string>{"hip flexion", "knee"}));
  ASSERT_EQ(v1.warnings.size(), 1u);
  EXPECT_NE(v1.warnings[0].find("line 3"), std::string::npos) << v1.warnings[0];
  EXPECT_NE(v1.warnings[0].find("Storage"), std::string::npos) << v1.warnings[0];
  const Table spaced = parse_storage("version=3\nendheader\ntime a b\n0 1 2\n", "spaced.sto");
  EXPECT_EQ(spaced.labels, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(spaced.warnings.size(), 1u);
}

TEST(Storage, ReadsLoneCarriageReturnLineEndings) {
  const Table t = parse_storage("walk\rversion=1\rendheader\rtime\tq\r0\t1\r1\t2\r", "cr.sto");
  EXPECT_EQ(t.name, "walk");
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.values(1, 0), 2.0);
}

TEST(Storage, SkipsAUtf8ByteOrderMark) {
  const Table t = parse_storage("\xEF\xBB\xBFwalk\nendheader\ntime\tq\n0\t1\n", "bom.sto");
  EXPECT_EQ(t.name, "walk");
  EXPECT_EQ(t.labels, std::vector<std::string>{"q"});
}

TEST(Storage, ReadsAPureSimmHeader) {
  const Table t = parse_storage(
      "name walk\ndatacolumns 2\ndatarows 3\notherdata 1\nrange 0 1\nendheader\ntime\tknee\n0\t1\n0.5\t2\n1\t3\n",
      "simm.mot");
  EXPECT_EQ(t.name, "walk");
  EXPECT_EQ(t.rows(), 3u);
  EXPECT_TRUE(t.warnings.empty()) << ::testing::PrintToString(t.warnings);
  // Free text starting with a SIMM word is description, not an entry.
  const Table text = parse_storage("range of motion study\nendheader\ntime\tq\n0\t1\n", "text.mot");
  EXPECT_EQ(text.name, "range of motion study");
  EXPECT_TRUE(text.header.empty());
}

TEST(Storage, WarnsAboutWrongCountsDuplicateLabelsAndInnerBlankLines) {
  const Table t =
      parse_storage("x\nnRows=5\nnColumns=9\nendheader\ntime\ta\tb\ta\n0\t1\t2\t3\n\n1\t4\t5\t6\n", "w.sto");
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.labels.size(), 3u);  // duplicates kept
  EXPECT_EQ(t.column("a"), 0);     // the first of them
  EXPECT_EQ(t.column("b"), 1);
  EXPECT_EQ(t.column("c"), -1);
  EXPECT_TRUE(mentions(t.warnings, "nRows=5")) << ::testing::PrintToString(t.warnings);
  EXPECT_TRUE(mentions(t.warnings, "nColumns=9"));
  EXPECT_TRUE(mentions(t.warnings, "duplicate column labels: a"));
  EXPECT_TRUE(mentions(t.warnings, "line 7"));  // the blank line
  EXPECT_EQ(t.warnings.size(), 4u);
}

TEST(Storage, RefusesMalformedTablesNamingTheLine) {
  std::string e = error_of("x\nendheader\ntime\ta\tb\n0\t1\t2\n1\t2\n");
  EXPECT_NE(e.find("bad.sto:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("expected 3"), std::string::npos) << e;

  e = error_of("x\nendheader\ntime\ta\tb\n0\t1\t2\n1\t2\t3\t4\n");
  EXPECT_NE(e.find("bad.sto:5: row has 4 cells, expected 3"), std::string::npos) << e;

  e = error_of("x\nendheader\ntime\ta\n0\t1\n0.5\t1\n0.2\t1\n");
  EXPECT_NE(e.find("bad.sto:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("never decrease"), std::string::npos) << e;

  e = error_of("x\nendheader\ntime\ta\tknee\n0\t1\tabc\n");
  EXPECT_NE(e.find("bad.sto:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("'abc', column 'knee'"), std::string::npos) << e;

  e = error_of("x\nendheader\ntime\ta\nNaN\t1\n");
  EXPECT_NE(e.find("bad.sto:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("finite"), std::string::npos) << e;

  e = error_of("x\nversion=1\ntime\ta\n0\t1\n");
  EXPECT_NE(e.find("bad.sto:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("endheader"), std::string::npos) << e;

  e = error_of("");
  EXPECT_NE(e.find("bad.sto:1:"), std::string::npos) << e;

  e = error_of("x\nendheader\n\n");
  EXPECT_NE(e.find("column labels"), std::string::npos) << e;

  e = error_of("x\nendheader\n0\t1\t2\n");
  EXPECT_NE(e.find("bad.sto:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("found numbers"), std::string::npos) << e;

  e = error_of("x\nendheader\ntime\t\"\"\ta\n0\t1\t2\n");
  EXPECT_NE(e.find("bad.sto:3: column 2 of the label line has no label"), std::string::npos) << e;

  e = error_of("DataType=Mat33\nendheader\ntime\ta\n0\t1\n");
  EXPECT_NE(e.find("bad.sto:1: unsupported DataType 'Mat33'"), std::string::npos) << e;

  e = error_of("DataType=Vec3\nendheader\ntime\ta\n0\t1,2\n");
  EXPECT_NE(e.find("bad.sto:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("3 comma-separated components"), std::string::npos) << e;

  e = error_of("DataType=Vec3\nendheader\ntime\ta\n0\t1,2,3,4\n");
  EXPECT_NE(e.find("3 comma-separated components"), std::string::npos) << e;

  e = error_of("DataType=Quaternion\nendheader\ntime\ta\n0\t1,,3,4\n");
  EXPECT_NE(e.find("component '' that is not a number"), std::string::npos) << e;
}

TEST(Storage, ReadsEveryVectorDataType) {
  const Table q = parse_storage("DataType=Quaternion\nversion=3\nendheader\ntime\tq\n0\t1,0,0,0\n", "q.sto");
  EXPECT_EQ(q.labels, (std::vector<std::string>{"q_1", "q_2", "q_3", "q_4"}));
  const Table s = parse_storage("DataType=SpatialVec\nendheader\ntime\tf\n0\t1,2,3,4,5,6\n", "s.sto");
  ASSERT_EQ(s.labels.size(), 6u);
  EXPECT_EQ(s.values(0, 5), 6.0);
  const Table v = parse_storage("DataType=Vec6\nendheader\ntime\ta\tb\n0\t1,2,3,4,5,6\tnan,0,0,0,0,-1e-3\n", "v.sto");
  ASSERT_EQ(v.labels.size(), 12u);
  EXPECT_EQ(v.labels[6], "b_1");
  EXPECT_TRUE(std::isnan(v.values(0, 6)));
  EXPECT_EQ(v.values(0, 11), -1e-3);
  const Table u = parse_storage("DataType=UnitVec3\nendheader\ntime\tn\n0\t0,1,0\n", "u.sto");
  EXPECT_EQ(u.values(0, 1), 1.0);
}

TEST(Storage, ReadsCrlfCopiesOfRealFilesLikeTheOriginals) {
  const fs::path scratch = test::scratch_dir("storage-crlf");
  for (const fs::path& original :
       {kinematics_1khz(), test::data("opensim-core/Applications/Analyze/tests/resources/arm26_InverseKinematics.mot"),
        test::data("opensim-core/OpenSim/Common/Test/sampleOutputsVec3.sto")}) {
    const fs::path copy = scratch / original.filename();
    write_bytes(copy, to_crlf(read_bytes(original)));
    ASSERT_NE(read_bytes(copy).find("\r\n"), std::string::npos);
    const Table a = read_storage(original);
    const Table b = read_storage(copy);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.header, b.header);
    EXPECT_EQ(a.labels, b.labels);
    EXPECT_EQ(a.time, b.time);
    EXPECT_TRUE(same_values(a.values, b.values)) << original;
    EXPECT_EQ(a.warnings, b.warnings);
  }
}

TEST(Storage, WriteThenReadGivesTheSameTable) {
  const fs::path scratch = test::scratch_dir("storage-round-trip");
  const Table original = read_storage(kinematics_1khz());
  const fs::path out = scratch / "kinematics.mot";
  write_storage(out, original);
  const Table back = read_storage(out);
  EXPECT_EQ(back.name, original.name);
  EXPECT_EQ(back.version, 1);
  EXPECT_EQ(back.header_in_degrees, std::optional<bool>(true));
  EXPECT_EQ(back.labels, original.labels);
  EXPECT_EQ(back.time, original.time);
  EXPECT_TRUE(same_values(back.values, original.values));
  EXPECT_TRUE(back.warnings.empty()) << ::testing::PrintToString(back.warnings);

  // Awkward numbers survive bit for bit; the header is the documented one.
  Table odd;
  odd.labels = {"a", "b.c", "/forceset/m|length"};
  odd.time = {0.0, 1.0 / 3.0, 1.0 / 3.0, 2.5};
  odd.values.resize(4, 3);
  odd.values << kNaN, kInf, -kInf,        //
      -0.0, 1e-300, 4.9e-324,             //
      0.1, 123456789.123456789, -2.5e17,  //
      std::numeric_limits<double>::max(), 1.0 / 7.0, 0.0;
  const fs::path odd_file = scratch / "odd.sto";
  write_storage(odd_file, odd);
  const std::string text = read_bytes(odd_file);
  EXPECT_EQ(text.substr(0, text.find("time")), "osimskin\nversion=1\nnRows=4\nnColumns=4\ninDegrees=no\nendheader\n");
  EXPECT_NE(text.find("time\ta\tb.c\t/forceset/m|length\n"), std::string::npos);
  EXPECT_NE(text.find("\n0\tNaN\tInf\t-Inf\n"), std::string::npos);
  const Table odd_back = read_storage(odd_file);
  EXPECT_EQ(odd_back.header_in_degrees, std::optional<bool>(false));
  EXPECT_EQ(odd_back.labels, odd.labels);
  EXPECT_EQ(odd_back.time, odd.time);
  EXPECT_TRUE(same_values(odd_back.values, odd.values));
}

TEST(Storage, WriteRefusesTablesItCouldNotWriteReadably) {
  const fs::path scratch = test::scratch_dir("storage-bad-table");
  Table t;
  t.labels = {"a"};
  t.time = {0.0};
  t.values = Eigen::MatrixXd::Zero(1, 2);
  EXPECT_THROW(write_storage(scratch / "x.sto", t), std::invalid_argument);
  t.values = Eigen::MatrixXd::Zero(1, 1);
  for (const char* label : {"a\tb", "", " a", "a\n", "\"a\""}) {
    t.labels = {label};
    EXPECT_THROW(write_storage(scratch / "x.sto", t), std::invalid_argument) << label;
  }
  t.labels = {"a"};
  t.time = {kNaN};
  EXPECT_THROW(write_storage(scratch / "x.sto", t), std::invalid_argument);
  EXPECT_TRUE(folder_contents(scratch).empty());
}

TEST(AtomicFile, LeavesNothingWhenTheWriterThrows) {
  const fs::path scratch = test::scratch_dir("atomic-writer-throws");
  const fs::path out = scratch / "out.sto";
  EXPECT_THROW(write_file_atomically(out,
                                     [](std::ostream& s) {
                                       s << "partial";
                                       throw std::runtime_error("writer failed");
                                     }),
               std::runtime_error);
  EXPECT_TRUE(folder_contents(scratch).empty()) << ::testing::PrintToString(folder_contents(scratch));

  // An existing file is left as it was.
  write_bytes(out, "old contents");
  EXPECT_THROW(write_file_atomically(out,
                                     [](std::ostream& s) {
                                       s << "new";
                                       throw InputError("in", "", "bad input");
                                     }),
               InputError);
  EXPECT_EQ(read_bytes(out), "old contents");
  EXPECT_EQ(folder_contents(scratch).size(), 1u);

  // A stream the writer broke counts as a failure too.
  EXPECT_THROW(write_file_atomically(out, [](std::ostream& s) { s.setstate(std::ios::badbit); }), InputError);
  EXPECT_EQ(read_bytes(out), "old contents");
  EXPECT_EQ(folder_contents(scratch).size(), 1u);
}

TEST(AtomicFile, ReplacesAnExistingFileAndKeepsItsPermissions) {
  const fs::path scratch = test::scratch_dir("atomic-replace");
  const fs::path out = scratch / "out.txt";
  write_bytes(out, "old");
  fs::permissions(out, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace);
  write_file_atomically(out, [](std::ostream& s) { s << "new contents\n"; });
  EXPECT_EQ(read_bytes(out), "new contents\n");
  EXPECT_EQ(fs::status(out).permissions(), fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(folder_contents(scratch).size(), 1u);
}

TEST(AtomicFile, RefusesAMissingOrUnwritableFolderWithAnInputError) {
  const fs::path scratch = test::scratch_dir("atomic-missing-folder");
  const fs::path out = scratch / "no" / "such" / "folder" / "out.sto";
  try {
    write_file_atomically(out, [](std::ostream& s) { s << "x"; });
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), out.string());
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  Table t;
  t.labels = {"a"};
  t.time = {0.0};
  t.values = Eigen::MatrixXd::Ones(1, 1);
  EXPECT_THROW(write_storage(out, t), InputError);
  EXPECT_FALSE(fs::exists(scratch / "no"));
  EXPECT_THROW(write_file_atomically(scratch, [](std::ostream&) {}), InputError);  // a folder, not a file

  // Permissions do not stop root, so only check them as another user.
  if (::geteuid() != 0) {
    const fs::path locked = scratch / "locked";
    fs::create_directory(locked);
    fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec, fs::perm_options::replace);
    EXPECT_THROW(write_storage(locked / "out.sto", t), InputError);
    fs::permissions(locked, fs::perms::owner_all, fs::perm_options::replace);
    EXPECT_TRUE(folder_contents(locked).empty());
  }
}

Table steps_table() {
  // Times 0, 1, 1, 2: a repeated stamp at 1, where the values jump from 10 to 20.
  Table t;
  t.file = "steps.sto";
  t.labels = {"a", "b"};
  t.time = {0.0, 1.0, 1.0, 2.0};
  t.values.resize(4, 2);
  t.values << 0.0, 5.0,  //
      10.0, kNaN,        //
      20.0, 7.0,         //
      40.0, 9.0;
  return t;
}

TEST(Storage, ResamplesLinearlyClampsAndStepsAtRepeatedTimes) {
  const Table t = steps_table();
  const Eigen::MatrixXd r = resample_linear(t, {-1.0, 0.0, 0.25, 1.0, 1.5, 2.0, 3.0, kNaN});
  ASSERT_EQ(r.rows(), 8);
  ASSERT_EQ(r.cols(), 2);
  EXPECT_EQ(r(0, 0), 0.0);  // clamped before the start
  EXPECT_EQ(r(0, 1), 5.0);
  EXPECT_EQ(r(1, 0), 0.0);           // a sample time gives that row exactly
  EXPECT_EQ(r(2, 0), 2.5);           // toward the first row stamped 1
  EXPECT_TRUE(std::isnan(r(2, 1)));  // which holds NaN in b
  EXPECT_EQ(r(3, 0), 20.0);          // at the repeated stamp: the last of the repeats
  EXPECT_EQ(r(3, 1), 7.0);           // so the NaN before it does not leak in
  EXPECT_EQ(r(4, 0), 30.0);
  EXPECT_EQ(r(4, 1), 8.0);
  EXPECT_EQ(r(5, 0), 40.0);
  EXPECT_EQ(r(6, 0), 40.0);  // clamped after the end
  EXPECT_TRUE(std::isnan(r(7, 0)));
  EXPECT_TRUE(std::isnan(r(7, 1)));
  EXPECT_EQ(resample_linear(t, {}).rows(), 0);

  // Only a time column: a rows x 0 result.
  const Table times_only = parse_storage("x\nendheader\ntime\n0\n1\n", "times.sto");
  EXPECT_EQ(resample_linear(times_only, {0.5, 2.0}).rows(), 2);
  EXPECT_EQ(resample_linear(times_only, {0.5, 2.0}).cols(), 0);

  Table empty;
  empty.file = "empty.sto";
  empty.labels = {"a"};
  empty.values.resize(0, 1);
  EXPECT_THROW(resample_linear(empty, {0.0}), InputError);
}

// The demo's pairing: 100 Hz activations onto the 1 kHz motion's time stamps.
TEST(Storage, ResamplesActivationsOntoTheMotionTimes) {
  const Table motion = read_storage(kinematics_1khz());
  const Table activation = read_storage(
      test::data("opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/OutputReference/ResultsStaticOptimization/"
                 "subject01_StaticOptimization_activation.sto"));
  const Eigen::MatrixXd r = resample_linear(activation, motion.time);
  ASSERT_EQ(r.rows(), static_cast<Eigen::Index>(motion.rows()));
  ASSERT_EQ(r.cols(), static_cast<Eigen::Index>(activation.labels.size()));
  // Both start at 0.5 s: the first rows agree; 5 ms later is halfway between the first two.
  EXPECT_EQ(r.row(0), activation.values.row(0));
  ASSERT_NEAR(motion.time[5], 0.505, 1e-12);
  const Eigen::RowVectorXd halfway = 0.5 * (activation.values.row(0) + activation.values.row(1));
  EXPECT_LT((r.row(5) - halfway).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE(r.maxCoeff(), activation.values.maxCoeff());
  EXPECT_GE(r.minCoeff(), activation.values.minCoeff());
}

// Inputs the fuzzer found (and the hand-made edge cases kept beside them) read or are
// refused with an InputError; anything else escapes and fails the test.
TEST(Storage, FuzzRegressionInputsReadOrAreRefused) {
  for (const fs::path& file : test::fuzz_corpus("storage")) {
    SCOPED_TRACE(file.string());
    try {
      const Table t = parse_storage(read_bytes(file), file);
      EXPECT_EQ(t.values.rows(), static_cast<Eigen::Index>(t.rows()));
      EXPECT_EQ(t.values.cols(), static_cast<Eigen::Index>(t.labels.size()));
      // What the fuzz target does with a table that reads.
      if (t.rows() > 0) {
        const Eigen::MatrixXd r =
            resample_linear(t, {t.time.front() - 1, t.time.front(), t.time.back(), t.time.back() + 1});
        EXPECT_EQ(r.cols(), t.values.cols());
      }
    } catch (const InputError&) {
    }
  }
}

}  // namespace
}  // namespace osimskin::io
