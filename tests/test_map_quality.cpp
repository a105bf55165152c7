// Map quality without ground truth (issue 15 item 3): the overlap yardstick per scan pair and
// the floor thickness, against simulated scans at known poses and synthetic floors of known
// thickness; and the map tool's report.json and floor_band.png.
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/mapping/map_quality.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/visualization/floor_band_image.h>

#include <gtest/gtest.h>
#include <pcl/common/transforms.h>

#include "test_support.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <random>

using namespace pcl_semantic;
namespace fs = std::filesystem;

namespace
{
using Cloud = pcl::PointCloud<PointXYZSemantic>;

/// The simulated Kurt3D scanner with 5 mm range noise (the default's 3 cm would dominate a
/// 5 cm yardstick). Even so a point's nearest neighbour in the other scan is about 2 cm away
/// at the truth: the scans sample the surfaces 1° apart, so the RMS measures the sampling as
/// much as the registration; the share within 5 cm is what drops when a scan is off.
ScannerModel
quietScanner()
{
  ScannerModel scanner;
  scanner.setRangeNoiseSigma(0.005);
  return scanner;
}

/// Two consecutive simulated corridor scans (ground-truth labels), and the true pose of the
/// second in the first's frame.
struct SimulatedPair
{
  Cloud::Ptr first, second;
  Eigen::Matrix4f truth;
};

const SimulatedPair&
simulatedPair()
{
  static const SimulatedPair pair = [] {
    ScanSimulator sim(Scene::byName("corridor"), quietScanner());
    const auto scans = sim.simulateSequence(2, 5);
    SimulatedPair p;
    p.first = scans[0].labels;
    p.second = scans[1].labels;
    p.truth = (scans[0].groundtruth_pose.inverse() * scans[1].groundtruth_pose).matrix().cast<float>();
    return p;
  }();
  return pair;
}

Eigen::Matrix4f
shifted(const Eigen::Matrix4f& pose, const Eigen::Vector3f& by)
{
  Eigen::Matrix4f m = pose;
  m.topRightCorner<3, 1>() += by;
  return m;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
xyz(const Cloud& cloud)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : cloud)
    if (std::isfinite(p.x) && p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact))
      out->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  return out;
}

/// A floor of `nx` × `ny` metres at `density` points per m², height z = height(x, y) plus
/// noise(rng) along the vertical.
template <typename Height, typename Noise>
Cloud
syntheticFloor(double nx, double ny, double density, Height height, Noise noise, std::uint32_t seed = 1)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, nx), uy(0.0, ny);
  Cloud cloud;
  const auto n = static_cast<std::size_t>(nx * ny * density);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = ux(rng), y = uy(rng);
    PointXYZSemantic p;
    p.x = static_cast<float>(x);
    p.y = static_cast<float>(y);
    p.z = static_cast<float>(height(x, y) + noise(rng));
    p.label = static_cast<std::uint32_t>(SemanticLabel::Floor);
    cloud.push_back(p);
  }
  return cloud;
}

auto flat = [](double, double) { return 0.0; };
} // namespace

TEST(PairOverlap, SimulatedScansAtTheirTruePosesOverlapClosely)
{
  const auto& p = simulatedPair();
  const PairOverlap o = measureOverlap(Cloud::ConstPtr(p.first), *p.second, p.truth);
  ASSERT_TRUE(o.available());
  EXPECT_GT(o.points, 10000u);
  EXPECT_GT(o.share, 0.80) << o.within << " of " << o.points;
  EXPECT_LT(o.rms, 0.025);
  EXPECT_GT(o.rms, 0.0);
  // The label-blind yardstick (bench_real_pairs') pairs at least as many points.
  ApproximateKdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(xyz(*p.first));
  const PairOverlap blind = measureOverlap(tree, *xyz(*p.second), p.truth);
  EXPECT_GE(blind.share, o.share - 0.01);
  EXPECT_LT(blind.rms, 0.025);
}

TEST(PairOverlap, ATenCentimetreOffsetOverlapsMuchLess)
{
  const auto& p = simulatedPair();
  const PairOverlap good = measureOverlap(Cloud::ConstPtr(p.first), *p.second, p.truth);
  // 10 cm off across the corridor and up: floor, ceiling and walls all move away.
  const Eigen::Vector3f off = Eigen::Vector3f(0.0f, 0.08f, 0.06f);
  ASSERT_NEAR(off.norm(), 0.10f, 1e-6f);
  const PairOverlap bad = measureOverlap(Cloud::ConstPtr(p.first), *p.second, shifted(p.truth, off));
  EXPECT_EQ(bad.points, good.points);
  EXPECT_LT(bad.share, 0.5 * good.share) << bad.share << " vs " << good.share;
  EXPECT_GT(bad.rms, good.rms); // what still pairs is farther away
  ApproximateKdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(xyz(*p.first));
  EXPECT_LT(measureOverlap(tree, *xyz(*p.second), shifted(p.truth, off)).share,
            0.5 * measureOverlap(tree, *xyz(*p.second), p.truth).share);
}

TEST(PairOverlap, PairsLikeTheIcpSameLabelsOnlyArtefactsLeftOut)
{
  // Target: a floor patch; source: the same points labelled object (no partner of their
  // label) plus artefacts (not measured at all).
  Cloud::Ptr target(new Cloud(syntheticFloor(2, 2, 500, flat, [](std::mt19937&) { return 0.0; })));
  Cloud source = *target;
  for (auto& q : source)
    q.label = static_cast<std::uint32_t>(SemanticLabel::Object);
  PairOverlap o = measureOverlap(Cloud::ConstPtr(target), source, Eigen::Matrix4f::Identity());
  EXPECT_EQ(o.points, source.size());
  EXPECT_EQ(o.within, 0u);
  EXPECT_EQ(o.share, 0.0);
  EXPECT_EQ(o.rms, 0.0);
  EXPECT_TRUE(o.available());
  o = measureOverlap(Cloud::ConstPtr(target), *target, Eigen::Matrix4f::Identity());
  EXPECT_EQ(o.share, 1.0);
  EXPECT_EQ(o.rms, 0.0);
  for (auto& q : source)
    q.label = static_cast<std::uint32_t>(SemanticLabel::Artefact);
  o = measureOverlap(Cloud::ConstPtr(target), source, Eigen::Matrix4f::Identity());
  EXPECT_FALSE(o.available());
  EXPECT_EQ(o.share, 0.0);
}

TEST(PairOverlap, EmptyAndBadInputSayNotAvailableOrThrow)
{
  Cloud::Ptr target(new Cloud(syntheticFloor(1, 1, 500, flat, [](std::mt19937&) { return 0.0; })));
  const PairOverlap o = measureOverlap(Cloud::ConstPtr(target), Cloud(), Eigen::Matrix4f::Identity());
  EXPECT_FALSE(o.available());
  EXPECT_EQ(o.share, 0.0);
  EXPECT_EQ(o.rms, 0.0);
  EXPECT_FALSE(measureOverlap(Cloud::ConstPtr(new Cloud), *target, Eigen::Matrix4f::Identity()).within);
  EXPECT_THROW(measureOverlap(Cloud::ConstPtr(), *target, Eigen::Matrix4f::Identity()), InputError);
  EXPECT_THROW(measureOverlap(Cloud::ConstPtr(target), *target, Eigen::Matrix4f::Identity(), 0.0), InputError);
  EXPECT_THROW(measureOverlap(Cloud::ConstPtr(target), *target, Eigen::Matrix4f::Identity(), NAN), InputError);
  EXPECT_THROW(measureConsecutiveOverlaps({target.get()}, {}), InputError);
  EXPECT_THROW(measureConsecutiveOverlaps({target.get(), nullptr}, {Eigen::Isometry3d::Identity(),
                                                                    Eigen::Isometry3d::Identity()}),
               InputError);
  EXPECT_TRUE(measureConsecutiveOverlaps({}, {}).empty());
}

TEST(PairOverlap, ConsecutivePairsUseTheMapPoses)
{
  ScanSimulator sim(Scene::byName("corridor"), quietScanner());
  const auto scans = sim.simulateSequence(3, 5);
  std::vector<const Cloud*> clouds;
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& s : scans) {
    clouds.push_back(s.labels.get());
    poses.push_back(s.groundtruth_pose);
  }
  auto overlaps = measureConsecutiveOverlaps(clouds, poses);
  ASSERT_EQ(overlaps.size(), 2u);
  for (const auto& o : overlaps) {
    EXPECT_GT(o.share, 0.8);
    EXPECT_LT(o.rms, 0.025);
  }
  // Scan 2 placed 10 cm off: only the second pair suffers.
  poses[2].translation() += Eigen::Vector3d(0.0, 0.08, 0.06);
  overlaps = measureConsecutiveOverlaps(clouds, poses);
  EXPECT_GT(overlaps[0].share, 0.8);
  EXPECT_LT(overlaps[1].share, 0.5 * overlaps[0].share);
}

TEST(FloorThickness, GaussianNoiseReadsAsItsSigma)
{
  for (double sigma : {0.003, 0.01, 0.02}) {
    std::normal_distribution<double> noise(0.0, sigma);
    const Cloud floor = syntheticFloor(8, 4, 2000, flat, noise);
    const FloorThickness t = measureFloorThickness(floor);
    ASSERT_TRUE(t.available()) << t.why_not;
    EXPECT_EQ(t.cells, 32u);
    EXPECT_EQ(t.floor_points, floor.size());
    EXPECT_GT(t.points, floor.size() * 99 / 100); // 3 sigma of 2 cm still inside the 10 cm gate
    EXPECT_NEAR(t.median_cell_rms, sigma, 0.05 * sigma) << sigma;
    EXPECT_NEAR(t.thickness(), 3.29 * sigma, 0.08 * 3.29 * sigma) << sigma;
    EXPECT_NEAR(t.pooled_rms, sigma, 0.05 * sigma);
    EXPECT_NEAR(t.pooled_p95 - t.pooled_p05, 3.29 * sigma, 0.05 * 3.29 * sigma);
  }
}

TEST(FloorThickness, UniformBandReadsAsNineTenthsOfItsWidth)
{
  std::uniform_real_distribution<double> noise(-0.01, 0.01); // a 2 cm thick floor
  const FloorThickness t = measureFloorThickness(syntheticFloor(6, 3, 2000, flat, noise));
  ASSERT_TRUE(t.available());
  EXPECT_NEAR(t.thickness(), 0.018, 0.0015);
  EXPECT_NEAR(t.median_cell_rms, 0.02 / std::sqrt(12.0), 0.0005);
}

TEST(FloorThickness, TwoLayersTwoCentimetresApartReadAsTwoCentimetres)
{
  // A misregistered map: half the scans' floor 2 cm above the others'.
  std::bernoulli_distribution upper(0.5);
  const double jitter_sigma = 0.0005;
  std::normal_distribution<double> jitter(0.0, jitter_sigma);
  auto noise = [&](std::mt19937& rng) { return (upper(rng) ? 0.01 : -0.01) + jitter(rng); };
  const FloorThickness t = measureFloorThickness(syntheticFloor(6, 3, 2000, flat, noise));
  ASSERT_TRUE(t.available());
  // The 5th percentile is the lower layer's 10th: 1.28 sigma of jitter beyond it, each side.
  EXPECT_NEAR(t.thickness(), 0.02 + 2 * 1.2816 * jitter_sigma, 0.001);
  EXPECT_NEAR(t.median_cell_rms, 0.01, 0.001);
}

TEST(FloorThickness, ATiltedFloorIsMeasuredAcrossItsPlane)
{
  const double sigma = 0.01, tilt = 8.0 * M_PI / 180.0;
  std::normal_distribution<double> noise(0.0, sigma);
  // Rising 14 cm per metre along x (and a little along y): a ramp, 1 m rise over the map.
  const auto ramp = [&](double x, double y) { return std::tan(tilt) * x + 0.02 * y; };
  const FloorThickness t = measureFloorThickness(syntheticFloor(8, 4, 2000, ramp, noise));
  ASSERT_TRUE(t.available()) << t.why_not;
  EXPECT_EQ(t.cells, 32u);
  // Vertical noise sigma is sigma·cos(tilt) across the plane.
  EXPECT_NEAR(t.median_cell_rms, sigma * std::cos(tilt), 0.05 * sigma);
  EXPECT_NEAR(t.thickness(), 3.29 * sigma * std::cos(tilt), 0.08 * 3.29 * sigma);
  // One global plane would read the 1 m rise; the local planes do not.
  EXPECT_LT(t.pooled_p95 - t.pooled_p05, 4 * sigma);
}

TEST(FloorThickness, TwoLevelsAreNotOneThickFloor)
{
  const double sigma = 0.01;
  std::normal_distribution<double> noise(0.0, sigma);
  // A 30 cm step at x = 3.37 m, inside a cell: that cell's minority level is gated out.
  const auto levels = [](double x, double) { return x < 3.37 ? 0.0 : 0.30; };
  const FloorThickness t = measureFloorThickness(syntheticFloor(8, 4, 2000, levels, noise));
  ASSERT_TRUE(t.available());
  EXPECT_EQ(t.cells, 32u);
  EXPECT_NEAR(t.median_cell_rms, sigma, 0.05 * sigma);
  EXPECT_NEAR(t.thickness(), 3.29 * sigma, 0.08 * 3.29 * sigma);
  EXPECT_LT(t.pooled_rms, 1.2 * sigma);
  EXPECT_LT(t.points, t.floor_points); // the step cell's upper part
}

TEST(FloorThickness, AFewStrayPointsDoNotThickenTheFloor)
{
  const double sigma = 0.01;
  std::normal_distribution<double> noise(0.0, sigma);
  std::bernoulli_distribution stray(0.03);
  auto with_strays = [&](std::mt19937& rng) { return stray(rng) ? 0.07 : noise(rng); };
  const FloorThickness t = measureFloorThickness(syntheticFloor(6, 3, 2000, flat, with_strays));
  ASSERT_TRUE(t.available());
  EXPECT_NEAR(t.thickness(), 3.29 * sigma, 0.2 * 3.29 * sigma);
}

TEST(FloorThickness, NothingToMeasureSaysWhyAndHoldsNoGarbage)
{
  const auto check = [](const FloorThickness& t, const std::string& why) {
    EXPECT_FALSE(t.available());
    EXPECT_NE(t.why_not.find(why), std::string::npos) << t.why_not;
    EXPECT_EQ(t.thickness(), 0.0);
    EXPECT_EQ(t.median_cell_rms, 0.0);
    EXPECT_EQ(t.pooled_rms, 0.0);
    EXPECT_EQ(t.cells, 0u);
    EXPECT_TRUE(t.samples.empty());
  };
  check(measureFloorThickness(Cloud()), "no floor");
  Cloud objects = syntheticFloor(2, 2, 1000, flat, [](std::mt19937&) { return 0.0; });
  for (auto& p : objects)
    p.label = static_cast<std::uint32_t>(SemanticLabel::Object);
  check(measureFloorThickness(objects), "no floor");
  // Too few floor points per cell.
  check(measureFloorThickness(syntheticFloor(4, 4, 2, flat, [](std::mt19937&) { return 0.0; })), "cell");
  // A wall labelled floor: vertical, not a floor.
  Cloud wall = syntheticFloor(2, 2, 2000, flat, [](std::mt19937&) { return 0.0; });
  for (auto& p : wall) {
    p.z = p.y;
    p.y = 0.5f + 0.001f * p.x;
  }
  check(measureFloorThickness(wall), "cell");
  // A line of points (one scan line) does not determine a plane.
  Cloud line = syntheticFloor(4, 0.01, 200000, flat, [](std::mt19937&) { return 0.0; });
  check(measureFloorThickness(line), "cell");
  FloorThicknessOptions bad;
  bad.cell_size = 0;
  EXPECT_THROW(measureFloorThickness(wall, bad), InputError);
  bad = FloorThicknessOptions();
  bad.gate = NAN;
  EXPECT_THROW(measureFloorThickness(wall, bad), InputError);
}

TEST(FloorThickness, AMisregisteredSimulatedMapHasAThickerFloor)
{
  ScanSimulator sim(Scene::byName("corridor"), quietScanner());
  const auto scans = sim.simulateSequence(6, 7);
  const auto mapWith = [&](double lift) { // every other scan `lift` m too high
    Cloud map;
    for (std::size_t i = 0; i < scans.size(); ++i) {
      Eigen::Isometry3d pose = scans[i].groundtruth_pose;
      if (i % 2)
        pose.translation().z() += lift;
      Cloud moved;
      pcl::transformPointCloud(*scans[i].labels, moved, pose.matrix().cast<float>());
      map += moved;
    }
    return measureFloorThickness(map);
  };
  const FloorThickness good = mapWith(0.0), bad = mapWith(0.03);
  ASSERT_TRUE(good.available()) << good.why_not;
  ASSERT_TRUE(bad.available()) << bad.why_not;
  std::cout << "simulated corridor, 6 scans at the truth: floor thickness " << good.thickness() * 100 << " cm ("
            << good.cells << " cells); every other scan 3 cm high: " << bad.thickness() * 100 << " cm\n";
  EXPECT_GE(good.cells, 10u);
  EXPECT_LT(good.thickness(), 0.02); // 5 mm range noise, seen at a slant
  EXPECT_GT(bad.thickness(), good.thickness() + 0.02) << good.thickness() << " -> " << bad.thickness();
}

TEST(FloorBandImage, DrawsTheBandExaggeratedAndRefusesAnEmptyFloor)
{
  std::normal_distribution<double> noise(0.0, 0.005);
  FloorThicknessOptions options;
  options.keep_samples = true;
  const Cloud floor = syntheticFloor(10, 2, 1000, flat, noise);
  const FloorThickness t = measureFloorThickness(floor, options);
  ASSERT_EQ(t.samples.size(), t.points);
  const FloorBandImage image(t);
  EXPECT_DOUBLE_EQ(image.exaggeration(), 20.0);
  EXPECT_NEAR(std::abs(image.axisX()), 1.0, 0.01); // the floor is long along x
  EXPECT_EQ(image.height(), 201);                  // ±10 cm at 1 mm a pixel
  EXPECT_NEAR(image.width(), (10 + 0.5) / 0.02, 2);
  // A 5 mm sigma band: about ±2.5 sigma = 25 rows of 1 mm over the 500 columns of floor.
  EXPECT_GT(image.countSamplePixels(), 500u * 10u);
  EXPECT_LT(image.countSamplePixels(), 500u * 40u);
  test_support::TempDir dir("floor_band");
  image.save(dir / "band.png");
  EXPECT_EQ(test_support::slurp(dir / "band.png").substr(1, 3), "PNG");
  FloorThickness none = measureFloorThickness(Cloud());
  EXPECT_THROW(FloorBandImage{none}, InputError);
  EXPECT_THROW(FloorBandImage{measureFloorThickness(floor)}, InputError); // no samples kept
}

TEST(MapApp, ReportsTheMapQualityAndDrawsTheFloorBand)
{
  test_support::TempDir dir("map_quality_app");
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto scans = sim.simulateSequence(4, 3);
  fs::create_directories(dir / "seq");
  PoseList odometry;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    saveScan(dir / ("seq/" + scanFileName(static_cast<int>(i))), *scans[i].cloud);
    odometry.emplace_back(static_cast<int>(i), scans[i].odometry_pose);
  }
  writeTumPoses(dir / "seq/odometry.txt", odometry);
  const auto run = test_support::runTool("map", {dir / "seq", "--out", dir / "map", "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(fs::exists(dir / "map/floor_band.png"));
  const std::string report = test_support::slurp(dir / "map/report.json");
  for (const char* key : {"\"quality\"", "\"overlap_distance_m\": 0.05", "\"pairs\"", "\"share_within\"",
                          "\"median_share_within\"", "\"floor\"", "\"thickness_m\"", "\"median_cell_rms_m\"",
                          "\"picture\": \"floor_band.png\""})
    EXPECT_NE(report.find(key), std::string::npos) << key << "\n" << report;
  EXPECT_EQ(report.find("null"), std::string::npos) << report;
  // Three pairs, each with its share.
  std::size_t pairs = 0;
  for (std::size_t at = report.find("\"share_within\""); at != std::string::npos;
       at = report.find("\"share_within\"", at + 1))
    ++pairs;
  EXPECT_EQ(pairs, 3u);
  const auto number = [&](const std::string& key) {
    const std::size_t at = report.find("\"" + key + "\": ");
    return at == std::string::npos ? -1.0 : std::atof(report.c_str() + at + key.size() + 4);
  };
  // The simulator's 3 cm range noise: about 58 % of the points within 5 cm at the truth.
  EXPECT_GT(number("median_share_within"), 0.4);
  EXPECT_GT(number("thickness_m"), 0.0);
  EXPECT_LT(number("thickness_m"), 0.05);
  EXPECT_NE(run.out.find("quality: "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("floor_band.png"), std::string::npos) << run.out;
}

TEST(MapApp, AMapWithoutAFloorSaysSoAndDrawsNoPicture)
{
  // The corridor's floor hits removed (their ground-truth label): no floor to measure.
  test_support::TempDir dir("map_quality_no_floor");
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto scans = sim.simulateSequence(3, 3);
  fs::create_directories(dir / "seq");
  PoseList odometry;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    pcl::PointCloud<pcl::PointXYZ> cloud = *scans[i].cloud;
    for (std::size_t k = 0; k < cloud.size(); ++k)
      if ((*scans[i].labels)[k].label == static_cast<std::uint32_t>(SemanticLabel::Floor))
        cloud[k].x = cloud[k].y = cloud[k].z = NAN;
    cloud.is_dense = false;
    saveScan(dir / ("seq/" + scanFileName(static_cast<int>(i))), cloud);
    odometry.emplace_back(static_cast<int>(i), scans[i].odometry_pose);
  }
  writeTumPoses(dir / "seq/odometry.txt", odometry);
  const auto run = test_support::runTool("map", {dir / "seq", "--out", dir / "map", "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string report = test_support::slurp(dir / "map/report.json");
  const std::size_t floor = report.find("\"floor\": {");
  ASSERT_NE(floor, std::string::npos) << report;
  EXPECT_EQ(report.find("\"available\": false", floor), report.find("\"available\"", floor)) << report;
  EXPECT_NE(report.find("\"why_not\"", floor), std::string::npos) << report;
  EXPECT_EQ(report.find("\"thickness_m\""), std::string::npos) << report;
  EXPECT_EQ(report.find("\"picture\""), std::string::npos) << report;
  EXPECT_EQ(report.find("null"), std::string::npos) << report;
  EXPECT_FALSE(fs::exists(dir / "map/floor_band.png"));
  EXPECT_TRUE(fs::exists(dir / "map/map.pcd"));
  EXPECT_NE(run.out.find("floor thickness not available"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("floor_band.png"), std::string::npos) << run.out;
}
