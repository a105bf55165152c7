#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/kitti_reader.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
constexpr double kDeg = M_PI / 180.0;

struct TempDir
{
  fs::path path;
  TempDir()
  {
    std::string pattern = (fs::temp_directory_path() / "kitti_reader_XXXXXX").string();
    path = mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path); }
  std::string
  writeFloats(const std::string& name, const std::vector<float>& values) const
  {
    std::ofstream out(path / name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(float)));
    return (path / name).string();
  }
  std::string
  writeText(const std::string& name, const std::string& text) const
  {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

/// HDL-64E-like elevations, top first: upper block +2° down in 1/3° steps, lower block from
/// -8.83° down in 1/2° steps.
std::vector<double>
hdl64Elevations()
{
  std::vector<double> elevations;
  for (int k = 0; k < 32; ++k)
    elevations.push_back(2.0 - k / 3.0);
  for (int k = 0; k < 32; ++k)
    elevations.push_back(-8.83 - 0.5 * k);
  return elevations;
}

struct SyntheticSweep
{
  pcl::PointCloud<pcl::PointXYZI> cloud;
  std::vector<int> ring;             ///< file ring of each point
  std::vector<double> azimuth_deg;   ///< true azimuth of each point
  std::vector<double> elevations;    ///< per file ring
};

/// 64 rings in firing order, each one revolution of 2000 firings (0.18°) starting near the rear
/// (azimuth ±180°) with a per-ring start jitter of up to ±0.4° (so some rings begin before the
/// previous one), 5% of the returns dropped at random, and on four upper rings a 120° stretch
/// without returns (sky).
SyntheticSweep
makeSweep(bool clockwise, bool top_first, unsigned seed = 7)
{
  SyntheticSweep sweep;
  sweep.elevations = hdl64Elevations();
  if (!top_first)
    std::reverse(sweep.elevations.begin(), sweep.elevations.end());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.4, 0.4), range(4.0, 60.0), unit(0.0, 1.0);
  const double step = 0.18;
  const double turn = clockwise ? -1.0 : 1.0;
  for (int r = 0; r < 64; ++r) {
    const double start = 180.0 + jitter(rng);
    const bool sky_gap = (r % 16) == 3;
    for (int k = 0; k < 2000; ++k) {
      if (unit(rng) < 0.05)
        continue;
      if (sky_gap && k > 600 && k < 600 + 120 / step)
        continue;
      double azimuth = std::remainder(start + turn * k * step, 360.0);
      const double e = sweep.elevations[r] * kDeg, a = azimuth * kDeg, d = range(rng);
      pcl::PointXYZI p;
      p.x = float(d * std::cos(e) * std::cos(a));
      p.y = float(d * std::cos(e) * std::sin(a));
      p.z = float(d * std::sin(e));
      p.intensity = float(unit(rng));
      sweep.cloud.push_back(p);
      sweep.ring.push_back(r);
      sweep.azimuth_deg.push_back(std::atan2(p.y, p.x) / kDeg);
    }
  }
  return sweep;
}

void
checkOrganized(const SyntheticSweep& sweep, bool top_first, bool clockwise)
{
  const OrganizedVelodyne result = organizeVelodyne(sweep.cloud);
  const auto& cloud = *result.cloud;
  ASSERT_EQ(cloud.width, 2048u);
  ASSERT_EQ(cloud.height, 64u);
  EXPECT_EQ(result.clockwise, clockwise);
  EXPECT_EQ(result.valid_points + result.unplaced_points, sweep.cloud.size());
  EXPECT_EQ(result.unplaced_points, 0u);  // 0.18° firings never share a 0.176° bin
  EXPECT_GT(result.boundary_corrections, 0u);  // the jitter made some rings start early
  // Every point in the ring it was fired by: row 0 = lowest elevation.
  std::size_t wrong_rows = 0, off_by_one_columns = 0;
  for (std::size_t k = 0; k < sweep.cloud.size(); ++k) {
    const int file_ring = sweep.ring[k];
    const int expected_row = top_first ? 63 - file_ring : file_ring;
    if (result.row_of_point[k] != expected_row)
      ++wrong_rows;
    const int expected_column = int(std::floor((sweep.azimuth_deg[k] + 180.0) / 360.0 * 2048)) % 2048;
    const int column = result.column_of_point[k];
    const int diff = std::abs(column - expected_column);
    ASSERT_TRUE(diff == 0 || diff == 1 || diff == 2047) << "point " << k;
    if (diff != 0)
      ++off_by_one_columns;
  }
  EXPECT_EQ(wrong_rows, 0u);
  EXPECT_EQ(off_by_one_columns, result.neighbour_bin_points);
  const std::vector<double> elevations = hdl64Elevations();  // top first
  for (int row = 0; row < 64; ++row)
    EXPECT_NEAR(result.ring_elevation_deg[row], elevations[63 - row], 1e-3) << "row " << row;
  // Spot check the layout: point k sits at cloud.at(column, row).
  const std::size_t k = sweep.cloud.size() / 3;
  const auto& p = cloud.at(result.column_of_point[k], result.row_of_point[k]);
  EXPECT_EQ(p.x, sweep.cloud[k].x);
  EXPECT_EQ(p.z, sweep.cloud[k].z);
}
} // namespace

TEST(KittiReader, OrganizesAClockwiseTopFirstSweep)
{
  const SyntheticSweep sweep = makeSweep(/*clockwise=*/true, /*top_first=*/true);
  checkOrganized(sweep, true, true);
}

TEST(KittiReader, OrganizesACounterClockwiseBottomFirstSweep)
{
  const SyntheticSweep sweep = makeSweep(/*clockwise=*/false, /*top_first=*/false, 11);
  checkOrganized(sweep, false, false);
}

TEST(KittiReader, AzimuthNoiseSendsCollisionsToTheNeighbourBin)
{
  SyntheticSweep sweep = makeSweep(true, true, 3);
  // Jitter each azimuth by up to ±0.05°: some firings now share a bin.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  for (auto& p : sweep.cloud.points) {
    const double a = std::atan2(p.y, p.x) + noise(rng) * kDeg, h = std::hypot(p.x, p.y);
    p.x = float(h * std::cos(a));
    p.y = float(h * std::sin(a));
  }
  const OrganizedVelodyne result = organizeVelodyne(sweep.cloud);
  EXPECT_GT(result.neighbour_bin_points, 0u);
  EXPECT_LT(result.unplaced_points, sweep.cloud.size() / 200);  // < 0.5 %
  std::size_t wrong_rows = 0;
  for (std::size_t k = 0; k < sweep.cloud.size(); ++k)
    if (result.row_of_point[k] != -1 && result.row_of_point[k] != 63 - sweep.ring[k])
      ++wrong_rows;
  EXPECT_EQ(wrong_rows, 0u);
}

TEST(KittiReader, WrongRingCountIsAnError)
{
  SyntheticSweep sweep = makeSweep(true, true);
  pcl::PointCloud<pcl::PointXYZI> fewer;
  for (std::size_t k = 0; k < sweep.cloud.size(); ++k)
    if (sweep.ring[k] != 10)
      fewer.push_back(sweep.cloud[k]);
  try {
    organizeVelodyne(fewer, VelodyneOrganizerOptions(), "000042.bin");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000042.bin"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("63 rings"), std::string::npos) << e.what();
  }
  VelodyneOrganizerOptions options;
  options.rings = 63;
  EXPECT_EQ(organizeVelodyne(fewer, options).cloud->height, 63u);
  EXPECT_THROW(organizeVelodyne(pcl::PointCloud<pcl::PointXYZI>()), InputError);
}

TEST(KittiReader, ReadsBinFilesAndRejectsBadOnes)
{
  TempDir dir;
  const std::string good = dir.writeFloats("000000.bin", {1.f, 2.f, 3.f, 0.5f, -4.f, 5.5f, -6.f, 0.25f});
  const auto cloud = readKittiBin(good);
  ASSERT_EQ(cloud->size(), 2u);
  EXPECT_EQ((*cloud)[1].x, -4.f);
  EXPECT_EQ((*cloud)[1].y, 5.5f);
  EXPECT_EQ((*cloud)[1].z, -6.f);
  EXPECT_EQ((*cloud)[1].intensity, 0.25f);
  EXPECT_EQ((*cloud)[0].intensity, 0.5f);

  const std::string odd = dir.writeFloats("odd.bin", {1.f, 2.f, 3.f, 4.f, 5.f});
  EXPECT_THROW(readKittiBin(odd), IoError);
  try {
    readKittiBin(odd);
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(odd), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("20 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readKittiBin(dir.writeFloats("empty.bin", {})), InputError);
  const std::string with_nan =
      dir.writeFloats("nan.bin", {1.f, 2.f, 3.f, 0.f, 1.f, std::numeric_limits<float>::quiet_NaN(), 3.f, 0.f});
  try {
    readKittiBin(with_nan);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("point 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readKittiBin((dir.path / "missing.bin").string()), IoError);
  EXPECT_THROW(readKittiBin(dir.path.string()), IoError);
}

TEST(KittiReader, ReadsKittiPoseFiles)
{
  TempDir dir;
  // Line 0: identity; line 1: 90° about z, t = (1, 2, 3).
  const std::string path = dir.writeText("poses.txt",
                                         "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                         "\n"
                                         "0 -1 0 1 1 0 0 2 0 0 1 3\n");
  const PoseList poses = readKittiPoses(path);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].first, 0);
  EXPECT_EQ(poses[1].first, 1);
  EXPECT_TRUE(poses[0].second.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_LT((poses[1].second * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 3, 3)).norm(), 1e-12);
  const std::string short_line = dir.writeText("short.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n");
  try {
    readKittiPoses(short_line);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(short_line + ":2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readKittiPoses(dir.writeText("scaled.txt", "2 0 0 0 0 2 0 0 0 0 2 0\n")), InputError);
  EXPECT_THROW(readKittiPoses(dir.writeText("long.txt", "1 0 0 0 0 1 0 0 0 0 1 0 9\n")), InputError);
  EXPECT_THROW(readKittiPoses((dir.path / "missing.txt").string()), IoError);
}

TEST(KittiReader, ReadsTrFromCalibAndRejectsBadCalibFiles)
{
  TempDir dir;
  // Tr of a Velodyne whose x (forward) is the camera's z, y (left) the camera's -x, z (up) the
  // camera's -y, mounted 0.27 m behind and 0.08 m above the camera.
  const std::string calib = dir.writeText("calib.txt",
                                          "P0: 1 0 0 0 0 1 0 0 0 0 1 0\n"
                                          "Tr: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n");
  const Eigen::Isometry3d tr = readKittiVelodyneToCamera(calib);
  EXPECT_LT((tr * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, -0.08, 0.73)).norm(), 1e-12);  // 1 m ahead
  EXPECT_LT((tr * Eigen::Vector3d(0, 0, 1) - Eigen::Vector3d(0, -1.08, -0.27)).norm(), 1e-12);  // 1 m up
  EXPECT_TRUE(readKittiVelodyneToCamera(dir.writeText("raw.txt", "Tr_velo_to_cam: 1 0 0 0 0 1 0 0 0 0 1 0\n"))
                  .isApprox(Eigen::Isometry3d::Identity()));

  auto messageOf = [](const std::string& path) -> std::string {
    try {
      readKittiVelodyneToCamera(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no InputError";
  };
  const std::string no_tr = dir.writeText("no_tr.txt", "P0: 1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_NE(messageOf(no_tr).find(no_tr + ": no 'Tr:' line"), std::string::npos) << messageOf(no_tr);
  const std::string short_tr = dir.writeText("short_tr.txt", "P0: 1\nTr: 1 0 0 0 0 1 0 0 0 0 1\n");
  EXPECT_NE(messageOf(short_tr).find(short_tr + ":2: Tr needs 12 numbers"), std::string::npos)
      << messageOf(short_tr);
  const std::string scaled = dir.writeText("scaled_tr.txt", "Tr: 2 0 0 0 0 2 0 0 0 0 2 0\n");
  EXPECT_NE(messageOf(scaled).find("not a rotation"), std::string::npos) << messageOf(scaled);
  EXPECT_THROW(readKittiVelodyneToCamera((dir.path / "missing.txt").string()), IoError);
  EXPECT_THROW(readKittiVelodyneToCamera(dir.path.string()), IoError);
}

TEST(KittiReader, CameraPosesBecomeVelodynePosesWithForwardAlongX)
{
  // The camera moves 0.5 m along its z (forward) and turns 10° to the left (about its -y).
  const Eigen::Isometry3d tr = [] {
    Eigen::Matrix<double, 3, 4> m;
    m << 0, -1, 0, 0, 0, 0, -1, -0.08, 1, 0, 0, -0.27;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.matrix().topRows<3>() = m;
    return t;
  }();
  Eigen::Isometry3d p1 = Eigen::Isometry3d::Identity();
  p1.translate(Eigen::Vector3d(0, 0, 0.5));
  p1.rotate(Eigen::AngleAxisd(10 * kDeg, -Eigen::Vector3d::UnitY()));
  const PoseList velodyne = cameraPosesToVelodyne({{0, Eigen::Isometry3d::Identity()}, {7, p1}}, tr);
  ASSERT_EQ(velodyne.size(), 2u);
  EXPECT_EQ(velodyne[1].first, 7);
  EXPECT_TRUE(velodyne[0].second.isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  // In the Velodyne frame: 0.5 m forward (+x) and 10° about +z (left turn). The Velodyne sits
  // 0.27 m behind the camera, so the turn swings it to the right (-y) and a little forward.
  const Eigen::Isometry3d& v1 = velodyne[1].second;
  const Eigen::AngleAxisd rotation(v1.rotation());
  EXPECT_NEAR(rotation.angle(), 10 * kDeg, 1e-12);
  EXPECT_LT((rotation.axis() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_NEAR(v1.translation().x(), 0.5 + 0.27 * (1.0 - std::cos(10 * kDeg)), 1e-12);
  EXPECT_NEAR(v1.translation().y(), -0.27 * std::sin(10 * kDeg), 1e-12);
  EXPECT_NEAR(v1.translation().z(), 0.0, 1e-12);
  // The defining identity: Tr * T_velo = P * Tr.
  EXPECT_TRUE((tr * v1).isApprox(p1 * tr, 1e-12));
}

TEST(KittiReader, SharedFrames94And95MoveTheCar47CentimetresForward)
{
  const std::string folder = std::string(PCL_SEMANTIC_DATA_DIR) + "/kitti00_frames_94_95";
  REQUIRE_SAMPLE_DATA(folder + "/poses.txt");
  const PoseList velodyne =
      cameraPosesToVelodyne(readKittiPoses(folder + "/poses.txt"), readKittiVelodyneToCamera(folder + "/calib.txt"));
  ASSERT_EQ(velodyne.size(), 2u);
  const Eigen::Isometry3d relative = velodyne[0].second.inverse() * velodyne[1].second;
  // T_94_95 as SOURCE.txt gives it (derived there with the same formula, independently).
  Eigen::Matrix<double, 3, 4> expected;
  expected << 0.999767117, 0.021564696, 0.000834699, 0.474435680,
             -0.021563603, 0.999766640, -0.001295127, -0.015081705,
             -0.000862430, 0.001276822, 0.999998824, 0.009165138;
  EXPECT_LT((relative.matrix().topRows<3>() - expected).cwiseAbs().maxCoeff(), 2e-6) << relative.matrix();
  EXPECT_GT(relative.translation().x(), 0.47) << "the car drives forward, +x of the Velodyne";
  EXPECT_NEAR(relative.translation().norm(), 0.4748, 1e-4);
  EXPECT_NEAR(Eigen::AngleAxisd(relative.rotation()).angle() / kDeg, 1.239, 1e-3);
}
