#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/uos_reader.h>
#include <pcl_semantic/io/uos_sensor.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/common/point_types.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
const std::string kSampleDir = std::string(PCL_SEMANTIC_DATA_DIR) + "/3dtk_dat";

std::string
samplePath(const std::string& name)
{
  return kSampleDir + "/" + name;
}

#define REQUIRE_SAMPLES() REQUIRE_SAMPLE_DATA(samplePath("scan000.3d"))

/// A fresh temporary directory, removed at the end of the test.
struct TempDir
{
  fs::path path;
  TempDir()
  {
    std::string pattern = (fs::temp_directory_path() / "uos_reader_XXXXXX").string();
    path = mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path); }
  std::string
  write(const std::string& name, const std::string& text) const
  {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

/// Counts the max-range points of a .3d file directly from its text (independent of the reader).
std::size_t
countMaxRangePoints(const std::string& path, double max_range_cm)
{
  std::ifstream in(path);
  double x, y, z;
  std::size_t count = 0;
  while (in >> x >> y >> z)
    if (std::sqrt(x * x + y * y + z * z) >= max_range_cm)
      ++count;
  return count;
}

std::size_t
countNaN(const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  std::size_t count = 0;
  for (const auto& p : cloud.points)
    if (std::isnan(p.x) || std::isnan(p.y) || std::isnan(p.z))
      ++count;
  return count;
}

template <typename Fn>
std::string
errorMessageOf(Fn&& fn)
{
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// One synthetic raw line: fan indices [first, last] at the given pitch (degrees), 500 cm range.
std::string
syntheticLine(int first, int last, double pitch_deg, double step_deg = 0.5)
{
  std::string text;
  const double pitch = pitch_deg * M_PI / 180.0;
  for (int j = first; j <= last; ++j) {
    const double fan = j * step_deg * M_PI / 180.0;
    const double r = 500.0;
    // 3DTK frame: fan in the plane spanned by +x and the pitched forward direction (0, sin, cos).
    const double x = r * std::cos(fan), y = r * std::sin(fan) * std::sin(pitch), z = r * std::sin(fan) * std::cos(pitch);
    text += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
  }
  return text;
}
} // namespace

TEST(UosReader, RealSamplesGiveOrganized360ProfilesOf226WithNaNForMaxRange)
{
  REQUIRE_SAMPLES();
  for (const std::string name : {"scan000.3d", "scan001.3d", "scan002.3d"}) {
    SCOPED_TRACE(name);
    const UosScan scan = readUosScan(samplePath(name));
    EXPECT_EQ(scan.raw_points, 81360u);
    ASSERT_EQ(scan.cloud->width, 360u);   // profiles (fan indices)
    ASSERT_EQ(scan.cloud->height, 226u);  // raw lines
    EXPECT_TRUE(scan.cloud->isOrganized());
    EXPECT_FALSE(scan.lines_top_down);
    EXPECT_FALSE(scan.cloud->is_dense);
    ASSERT_EQ(scan.line_lengths.size(), 226u);
    for (std::size_t length : scan.line_lengths)
      EXPECT_EQ(length, 360u);
    EXPECT_EQ(scan.unplaced_points, 0u);
    EXPECT_NEAR(scan.fan_step_deg, 0.5, 1e-4);
    const std::size_t max_range = countMaxRangePoints(samplePath(name), UosReadOptions().max_range_cm);
    EXPECT_EQ(scan.max_range_points, max_range);
    EXPECT_EQ(countNaN(*scan.cloud), max_range);
    EXPECT_GT(max_range, 1000u);
  }
  // Regression value from an independent count (python over the file text, range >= 3275 cm).
  EXPECT_EQ(readUosScan(samplePath("scan000.3d")).max_range_points, 1481u);
}

TEST(UosReader, KnownPointOfScan000ConvertedByHand)
{
  REQUIRE_SAMPLES();
  const UosScan scan = readUosScan(samplePath("scan000.3d"));
  // Line 36091 of scan000.3d = raw line 100, fan index 90: "94.6109 4.93323 94.4822" (cm,
  // x right, y up, z forward). Ours: x = z/100, y = -x/100, z = y/100. Column = fan index.
  const pcl::PointXYZ& p = scan.cloud->at(90, 100);
  EXPECT_NEAR(p.x, 0.944822, 1e-6);
  EXPECT_NEAR(p.y, -0.946109, 1e-6);
  EXPECT_NEAR(p.z, 0.0493323, 1e-6);
  // First point of the file: the robot itself, 10.1 cm along 3DTK +x = our -y; kept as a point.
  const pcl::PointXYZ& self_hit = scan.cloud->at(0, 0);
  EXPECT_NEAR(self_hit.x, 0.0, 1e-9);
  EXPECT_NEAR(self_hit.y, -0.101, 1e-6);
  EXPECT_NEAR(self_hit.z, 0.0, 1e-9);
}

TEST(UosReader, PitchIncreasesWithRowAndRowZeroLooksAtTheFloor)
{
  REQUIRE_SAMPLES();
  const UosScan scan = readUosScan(samplePath("scan000.3d"));
  const auto& cloud = *scan.cloud;
  // Column 180 = middle of the fan = forward: one vertical profile. Its pitch atan2(z, x) must
  // rise with the row (DESIGN.md: row 0 = the lowest beam).
  const int forward_column = 180;
  double last_pitch = -1e9;
  int valid = 0;
  for (std::uint32_t row = 0; row < cloud.height; ++row) {
    const auto& p = cloud.at(forward_column, row);
    if (!std::isfinite(p.x))
      continue;
    const double pitch = std::atan2(p.z, p.x) * 180.0 / M_PI;
    EXPECT_GT(pitch, last_pitch) << "row " << row;
    last_pitch = pitch;
    ++valid;
  }
  EXPECT_GT(valid, 200);
  // Row 0 looks 48.7° down and sees the floor about 0.38 m below the scanner; the top row
  // looks 67.6° up.
  const auto& lowest = cloud.at(forward_column, 0);
  const auto& highest = cloud.at(forward_column, 225);
  EXPECT_NEAR(std::atan2(lowest.z, lowest.x) * 180.0 / M_PI, -48.7, 0.01);
  EXPECT_NEAR(lowest.z, -0.381642, 1e-5);
  EXPECT_NEAR(std::atan2(highest.z, highest.x) * 180.0 / M_PI, 67.6, 0.01);
}

TEST(UosReader, ClassifierLabelsEqualThoseOfTheOldRowsLayout)
{
  REQUIRE_SAMPLES();
  // Before issue 12 the raw lines were the columns and the classifier was told
  // ProfileAxis::Rows. The new layout with the default axis must give every point the same label.
  using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;
  const UosScan scan = readUosScan(samplePath("scan000.3d"));
  const auto& cloud = *scan.cloud;
  auto old_layout = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(cloud.height, cloud.width);
  for (std::uint32_t row = 0; row < cloud.height; ++row)
    for (std::uint32_t column = 0; column < cloud.width; ++column)
      old_layout->at(row, column) = cloud.at(column, row);
  old_layout->is_dense = false;

  pcl::PointCloud<PointXYZSemantic> labels, old_labels;
  Classifier by_columns;
  by_columns.setInputCloud(scan.cloud);
  by_columns.filter(labels);
  Classifier by_rows;
  by_rows.setProfileAxis(Classifier::ProfileAxis::Rows);
  by_rows.setInputCloud(old_layout);
  by_rows.filter(old_labels);
  ASSERT_EQ(labels.width, 360u);
  ASSERT_EQ(old_labels.width, 226u);
  std::size_t differing = 0, floor = 0, ceiling = 0;
  for (std::uint32_t row = 0; row < cloud.height; ++row)
    for (std::uint32_t column = 0; column < cloud.width; ++column) {
      const std::uint32_t label = labels.at(column, row).label;
      differing += label != old_labels.at(row, column).label ? 1 : 0;
      floor += label == static_cast<std::uint32_t>(SemanticLabel::Floor) ? 1 : 0;
      ceiling += label == static_cast<std::uint32_t>(SemanticLabel::Ceiling) ? 1 : 0;
    }
  EXPECT_EQ(differing, 0u);
  // And they are real labels: 0.2.0 labelled 17889 points floor and 9072 ceiling in this scan.
  EXPECT_GT(floor, 15000u);
  EXPECT_GT(ceiling, 7000u);
}

TEST(UosReader, ScannerNoddingDownStillPutsTheLowestLineInRowZero)
{
  TempDir dir;
  // Lines from +10° down to 0°: the file's last line is the lowest, so it becomes row 0.
  std::string text;
  for (int line = 0; line < 5; ++line)
    text += syntheticLine(0, 359, 10.0 - 2.5 * line);
  const UosScan scan = readUosScan(dir.write("scan000.3d", text));
  EXPECT_TRUE(scan.lines_top_down);
  ASSERT_EQ(scan.cloud->width, 360u);
  ASSERT_EQ(scan.cloud->height, 5u);
  for (std::uint32_t row = 0; row < 5; ++row) {
    const auto& p = scan.cloud->at(180, row);  // forward: pitch = elevation
    EXPECT_NEAR(std::atan2(p.z, p.x) * 180.0 / M_PI, 2.5 * row, 1e-3) << "row " << row;
  }
}

TEST(UosReader, EulerToMatrixIsRxRyRzAsIn3DTK)
{
  const Eigen::Vector3d angles(0.3, -0.7, 1.1);
  const Eigen::Vector3d t(10.0, -20.0, 30.0);
  const Eigen::Isometry3d pose = uosEulerToMatrix(t, angles);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(angles.x(), Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(angles.y(), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(angles.z(), Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
  EXPECT_LT((pose.linear() - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((pose.translation() - t).norm(), 1e-12);
  // globals.icc element alignxf[8] (row 0, column 2) = sin(θy).
  EXPECT_NEAR(pose.linear()(0, 2), std::sin(-0.7), 1e-12);
}

TEST(UosReader, PoseOfScan001ConvertedByHand)
{
  REQUIRE_SAMPLES();
  // scan001.pose: "-3.10605 -7.50803 156.917" / "1.35694 -0.852409 -0.56224".
  const Eigen::Isometry3d pose = readUosPose(samplePath("scan001.pose"));
  // Translation: (z, -x, y) / 100.
  EXPECT_NEAR(pose.translation().x(), 1.56917, 1e-9);
  EXPECT_NEAR(pose.translation().y(), 0.0310605, 1e-9);
  EXPECT_NEAR(pose.translation().z(), -0.0750803, 1e-9);
  // Rotation C Rx Ry Rz C^T, worked out by hand (python, independent of the reader).
  Eigen::Matrix3d expected;
  expected << 0.999608935, -0.014639532, 0.023825659,
              0.014876795, 0.999841193, -0.009811696,
             -0.023678236, 0.010162308, 0.999667979;
  EXPECT_LT((pose.linear() - expected).cwiseAbs().maxCoeff(), 1e-8);
  // The same by axes: 3DTK x = our -y, y = our z, z = our x, and C is a reflection, so
  // Rx(a) Ry(b) Rz(c) becomes Ry(a) Rz(-b) Rx(-c) in our axes.
  const double deg = M_PI / 180.0;
  const Eigen::Matrix3d by_axes = (Eigen::AngleAxisd(1.35694 * deg, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(0.852409 * deg, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(0.56224 * deg, Eigen::Vector3d::UnitX()))
                                      .toRotationMatrix();
  EXPECT_LT((pose.linear() - by_axes).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(pose.linear().determinant(), 1.0, 1e-12);
  // scan000.pose is all zeros: identity.
  EXPECT_TRUE(readUosPose(samplePath("scan000.pose")).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(UosReader, PointThroughTheirPoseEqualsConvertedPointThroughConvertedPose)
{
  const double deg = M_PI / 180.0;
  const Eigen::Isometry3d their_pose = uosEulerToMatrix(Eigen::Vector3d(-3.10605, -7.50803, 156.917),
                                                        Eigen::Vector3d(1.35694, -0.852409, -0.56224) * deg);
  // Raw line 100, index 90 of scan001.3d (cm, 3DTK frame).
  const Eigen::Vector3d p(96.2372, 5.01803, 96.1063);
  const Eigen::Vector3d via_their_frame = uosPointToProjectFrame(their_pose * p);
  const Eigen::Vector3d via_our_frame = uosPoseToProjectFrame(their_pose) * uosPointToProjectFrame(p);
  // Hand computation (python): R p + t = (91.7353486, -5.7452859, 254.5141416) cm.
  const Eigen::Vector3d expected(2.545141415653086, -0.9173534855545072, -0.057452858500545184);
  EXPECT_LT((via_their_frame - expected).norm(), 1e-9);
  EXPECT_LT((via_our_frame - expected).norm(), 1e-9);
}

TEST(UosReader, ShortLinesArePaddedAndLineBreaksFoundWithoutAssuming360)
{
  TempDir dir;
  // Three lines of a 0.5° fan: line 0 full (0..359), line 1 stops at index 199, line 2 starts
  // at index 250 (so only the pitch change reveals the break), plus one max-range point.
  std::string text = syntheticLine(0, 359, -10.0) + syntheticLine(0, 199, -9.5) + syntheticLine(250, 359, -9.0);
  text += "0 2000 2500\n";  // fan 90° after 179.5°: a 4th line of one max-range (32 m) point
  const std::string path = dir.write("scan000.3d", text);
  UosReadOptions options;
  options.max_range_cm = 3000.0;
  const UosScan scan = readUosScan(path, options);
  ASSERT_EQ(scan.cloud->width, 360u);
  ASSERT_EQ(scan.cloud->height, 4u);
  EXPECT_FALSE(scan.lines_top_down);
  ASSERT_EQ(scan.line_lengths.size(), 4u);
  EXPECT_EQ(scan.line_lengths[0], 360u);
  EXPECT_EQ(scan.line_lengths[1], 200u);
  EXPECT_EQ(scan.line_lengths[2], 110u);
  EXPECT_EQ(scan.line_lengths[3], 1u);
  EXPECT_EQ(scan.max_range_points, 1u);
  EXPECT_EQ(scan.unplaced_points, 0u);
  EXPECT_TRUE(std::isfinite(scan.cloud->at(199, 1).x));
  EXPECT_TRUE(std::isnan(scan.cloud->at(200, 1).x));
  EXPECT_TRUE(std::isnan(scan.cloud->at(249, 2).x));
  EXPECT_TRUE(std::isfinite(scan.cloud->at(250, 2).x));
  EXPECT_TRUE(std::isnan(scan.cloud->at(180, 3).x));  // the max-range point's cell (90° -> 180)
  // 360 + 200 + 110 valid; everything else NaN.
  EXPECT_EQ(countNaN(*scan.cloud), 4u * 360u - 670u);
  // Point (line 1, index 100): fan 50°, pitch -9.5°, 5 m.
  const auto& p = scan.cloud->at(100, 1);
  EXPECT_NEAR(p.y, -5.0 * std::cos(50.0 * M_PI / 180.0), 1e-5);
  EXPECT_NEAR(p.z, 5.0 * std::sin(50.0 * M_PI / 180.0) * std::sin(-9.5 * M_PI / 180.0), 1e-5);
}

TEST(UosReader, CorruptInputNamesFileAndLine)
{
  TempDir dir;
  const std::string good = "1 2 3\n4 5 6\n";
  const std::string non_numeric = dir.write("scan000.3d", good + "1.0 abc 3.0\n");
  std::string msg = errorMessageOf([&] { readUosScan(non_numeric); });
  EXPECT_NE(msg.find(non_numeric + ":3"), std::string::npos) << msg;
  EXPECT_THROW(readUosScan(non_numeric), InputError);

  const std::string truncated = dir.write("scan001.3d", good + "7 8\n");
  msg = errorMessageOf([&] { readUosScan(truncated); });
  EXPECT_NE(msg.find(truncated + ":3"), std::string::npos) << msg;
  EXPECT_THROW(readUosScan(truncated), InputError);

  const std::string extra = dir.write("scan002.3d", "1 2 3 4\n");
  EXPECT_THROW(readUosScan(extra), InputError);
  const std::string comma = dir.write("scan003.3d", "1,5 2 3\n");
  EXPECT_THROW(readUosScan(comma), InputError);

  const std::string empty = dir.write("scan004.3d", "");
  EXPECT_THROW(readUosScan(empty), InputError);
  msg = errorMessageOf([&] { readUosScan(empty); });
  EXPECT_NE(msg.find(empty), std::string::npos) << msg;

  const std::string missing = (dir.path / "scan999.3d").string();
  EXPECT_THROW(readUosScan(missing), IoError);
  msg = errorMessageOf([&] { readUosScan(missing); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  EXPECT_THROW(readUosScan(dir.path.string()), IoError);
}

TEST(UosReader, CorruptPoseFiles)
{
  TempDir dir;
  EXPECT_THROW(readUosPose(dir.write("a.pose", "1 2 3\n4 5\n")), InputError);
  EXPECT_THROW(readUosPose(dir.write("b.pose", "1 2 3\n4 5 x\n")), InputError);
  EXPECT_THROW(readUosPose(dir.write("c.pose", "1 2 3\n4 5 6\n7\n")), InputError);
  EXPECT_THROW(readUosPose(dir.write("d.pose", "1 2 3\n4 5 nan\n")), InputError);
  EXPECT_THROW(readUosPose((dir.path / "missing.pose").string()), IoError);
  const std::string msg = errorMessageOf([&] { readUosPose(dir.write("e.pose", "")); });
  EXPECT_NE(msg.find("e.pose"), std::string::npos) << msg;
  const Eigen::Isometry3d pose = readUosPose(dir.write("f.pose", "100 200 300\n0 90 0\n"));
  // 90° about 3DTK's up axis y is -90° about our z: Ry(90°) maps 3DTK z (0,0,1) to (1,0,0) =
  // 3DTK x, i.e. our forward (x) goes to our right (-y).
  EXPECT_LT((pose.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
  EXPECT_LT((pose.translation() - Eigen::Vector3d(3.0, -1.0, 2.0)).norm(), 1e-12);
}

TEST(UosReader, ScanThatDropsItsMissingReturnsIsReadUnorganizedWithEveryReturn)
{
  TempDir dir;
  // A yawing scanner 87.3 cm above the points' origin, missing returns dropped (as Hannover1):
  // no grid fits the point order, so every written point comes back, in file order.
  const std::string path = dir.path.string() + "/scan000.3d";
  const std::size_t written = test_support::writeYawingUosScan(path, 87.3);
  ASSERT_GT(written, 5000u);
  const UosScan scan = readUosScan(path);
  EXPECT_FALSE(scan.organized);
  EXPECT_NE(scan.layout_note.find("no scan grid fits"), std::string::npos) << scan.layout_note;
  EXPECT_EQ(scan.layout_note.find('\n'), std::string::npos);
  EXPECT_EQ(scan.raw_points, written);
  ASSERT_EQ(scan.cloud->height, 1u);
  ASSERT_EQ(scan.cloud->size(), written);
  EXPECT_TRUE(scan.cloud->is_dense);
  EXPECT_EQ(countNaN(*scan.cloud), 0u);
  const std::vector<Eigen::Vector3d> raw = readUosPoints(path);
  ASSERT_EQ(raw.size(), written);
  for (std::size_t k = 0; k < raw.size(); k += 97) {
    const Eigen::Vector3d q = uosPointToProjectFrame(raw[k]);
    EXPECT_NEAR(scan.cloud->points[k].x, q.x(), 1e-5);
    EXPECT_NEAR(scan.cloud->points[k].y, q.y(), 1e-5);
    EXPECT_NEAR(scan.cloud->points[k].z, q.z(), 1e-5);
  }
  // The ground lies at z = 0 in the project frame (3DTK y = 0), below the scanner.
  const auto lowest = std::min_element(scan.cloud->points.begin(), scan.cloud->points.end(),
                                       [](const auto& a, const auto& b) { return a.z < b.z; });
  EXPECT_NEAR(lowest->z, 0.0, 1e-3);
}

TEST(UosReader, NoReturnsAndOriginPointsAreDroppedFromAnUnorganizedScan)
{
  TempDir dir;
  std::string text = "0 0 0\n";  // no direction
  for (int k = 0; k < 50; ++k)
    text += std::to_string(100 + 37 * k % 400) + " " + std::to_string(-50 + 13 * k % 90) + " " +
            std::to_string(200 - 7 * k) + "\n";
  text += "0 2000 2600\n";  // 32.8 m: the no-return value
  const UosScan scan = readUosScan(dir.write("scan000.3d", text));
  ASSERT_FALSE(scan.organized) << scan.layout_note;
  EXPECT_EQ(scan.raw_points, 52u);
  EXPECT_EQ(scan.max_range_points, 1u);
  EXPECT_EQ(scan.unplaced_points, 1u);
  EXPECT_EQ(scan.cloud->size(), 50u);
  EXPECT_EQ(scan.cloud->height, 1u);
}

TEST(UosReader, SensorHeightOfAYawingScannerWithDroppedReturns)
{
  TempDir dir;
  for (const double height : {87.3, 142.0}) {
    SCOPED_TRACE(height);
    const std::string path = dir.path.string() + "/scan.3d";
    test_support::writeYawingUosScan(path, height);
    const UosSensorEstimate estimate = estimateUosSensorHeight(readUosPoints(path));
    ASSERT_TRUE(estimate.found) << estimate.reason;
    EXPECT_NEAR(estimate.height_cm, height, 2.0);
    EXPECT_NEAR(estimate.step_deg, 1.0, 0.01);
    EXPECT_LT(estimate.relative_spread, 0.05);
    EXPECT_GT(estimate.profiles, 150u);  // 180 fans, the sky and every 7th beam missing
  }
}

TEST(UosReader, SensorEstimateOfTheOrganizedSamplesIsTheOrigin)
{
  REQUIRE_SAMPLES();
  // Their pitching scanner sits at the points' origin: the fans converge there.
  for (const std::string name : {"scan000.3d", "scan001.3d", "scan002.3d"}) {
    SCOPED_TRACE(name);
    const UosSensorEstimate estimate = estimateUosSensorHeight(readUosPoints(samplePath(name)));
    ASSERT_TRUE(estimate.found) << estimate.reason;
    EXPECT_NEAR(estimate.height_cm, 0.0, 1.0);
    EXPECT_NEAR(estimate.step_deg, 0.5, 1e-3);
  }
}

TEST(UosReader, SensorEstimateRefusesToGuessWithoutFans)
{
  // Points in no beam order: no height makes consecutive points one step apart.
  std::vector<Eigen::Vector3d> scattered;
  test_support::Lcg rng{42};
  for (int k = 0; k < 3000; ++k)
    scattered.emplace_back(100.0 * rng.dyadic(8), 50.0 * rng.dyadic(4), 100.0 * rng.dyadic(8));
  const UosSensorEstimate estimate = estimateUosSensorHeight(scattered);
  EXPECT_FALSE(estimate.found);
  EXPECT_FALSE(estimate.reason.empty());
  // Too few points: no estimate either.
  const UosSensorEstimate few = estimateUosSensorHeight({Eigen::Vector3d(100, 0, 100), Eigen::Vector3d(100, 1, 100)});
  EXPECT_FALSE(few.found);

  // A folder: the median of the scans that found one, only if most did and they agree.
  UosSensorEstimate at = [] { UosSensorEstimate e; e.found = true; e.profiles = 10; return e; }();
  std::vector<UosSensorEstimate> scans(5, at);
  for (std::size_t k = 0; k < scans.size(); ++k)
    scans[k].height_cm = 108.0 + k;
  UosFolderSensor folder = combineUosSensorEstimates(scans);
  ASSERT_TRUE(folder.found) << folder.reason;
  EXPECT_NEAR(folder.position.z(), 1.10, 1e-12);
  EXPECT_EQ(folder.position.head<2>(), Eigen::Vector2d::Zero());
  EXPECT_EQ(folder.profiles, 50u);
  scans[0].height_cm = scans[1].height_cm = 20.0;
  scans[2].height_cm = 300.0;
  EXPECT_FALSE(combineUosSensorEstimates(scans).found);  // they disagree
  std::vector<UosSensorEstimate> mostly_none(3);
  mostly_none[0] = at;
  folder = combineUosSensorEstimates(mostly_none);
  EXPECT_FALSE(folder.found);
  EXPECT_NE(folder.reason.find("1 of 3"), std::string::npos) << folder.reason;
}
