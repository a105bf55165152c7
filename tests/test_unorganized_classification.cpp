// GradientClassifier on unorganized copies of simulated scans (shuffled with NaNs dropped,
// voxel-filtered), against the simulator's ground truth: the method it picks, agreement,
// floor vs ceiling with the sensor known and unknown, other up axes, setIndices.
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

using namespace pcl_semantic;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
struct Copy
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  std::vector<std::uint32_t> truth;
  std::vector<int> original; ///< index in the organized scan (shuffled copies only)
};

/// The valid points of a scan in random order, unorganized; for leaf > 0 voxel-filtered with
/// the ground truth of the nearest original point.
Copy
unorganizedCopy(const SimulatedScan& scan, double leaf, std::uint32_t seed = 3)
{
  std::vector<int> valid;
  for (std::size_t i = 0; i < scan.cloud->size(); ++i)
    if (std::isfinite((*scan.cloud)[i].x))
      valid.push_back(static_cast<int>(i));
  std::shuffle(valid.begin(), valid.end(), std::mt19937(seed));
  Copy c;
  c.cloud.reset(new pcl::PointCloud<pcl::PointXYZ>);
  for (const int i : valid) {
    c.cloud->push_back((*scan.cloud)[i]);
    c.truth.push_back((*scan.labels)[i].label);
  }
  c.original = valid;
  if (leaf > 0) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setLeafSize(leaf, leaf, leaf);
    grid.setInputCloud(c.cloud);
    pcl::PointCloud<pcl::PointXYZ>::Ptr filtered(new pcl::PointCloud<pcl::PointXYZ>);
    grid.filter(*filtered);
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(c.cloud);
    pcl::Indices nn(1);
    std::vector<float> d(1);
    std::vector<std::uint32_t> truth;
    for (const auto& p : *filtered) {
      tree.nearestKSearch(p, 1, nn, d);
      truth.push_back(c.truth[nn[0]]);
    }
    c.cloud = filtered;
    c.truth = truth;
    c.original.clear();
  }
  c.cloud->width = static_cast<std::uint32_t>(c.cloud->size());
  c.cloud->height = 1;
  return c;
}

/// Agreement with the ground truth over points whose truth is floor, object or ceiling.
double
agreement(const pcl::PointCloud<PointXYZSemantic>& out, const std::vector<std::uint32_t>& truth)
{
  std::size_t good = 0, total = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (truth[i] == 0 || truth[i] == 4)
      continue;
    ++total;
    good += out[i].label == truth[i];
  }
  return double(good) / total;
}

/// Share of the floor points labelled floor.
double
floorRecall(const pcl::PointCloud<PointXYZSemantic>& out, const std::vector<std::uint32_t>& truth)
{
  std::size_t good = 0, total = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (truth[i] == 1) {
      ++total;
      good += out[i].label == 1;
    }
  return double(good) / total;
}

const SimulatedScan&
scanOf(const std::string& scene, double sigma)
{
  static std::map<std::pair<std::string, double>, SimulatedScan> cache;
  auto it = cache.find({scene, sigma});
  if (it == cache.end()) {
    ScannerModel scanner;
    scanner.setRangeNoiseSigma(sigma);
    ScanSimulator sim(Scene::byName(scene), scanner);
    it = cache.emplace(std::make_pair(scene, sigma), sim.simulateSequence(2, 7)[1]).first;
  }
  return it->second;
}
} // namespace

TEST(UnorganizedClassification, AShuffledScanGetsItsGridBackAndTheOrganizedLabels)
{
  const SimulatedScan& scan = scanOf("corridor", 0.03);
  const Copy copy = unorganizedCopy(scan, 0.0);
  // The Kurt3D's self-hits sit on the scanner axis, where a grid has no cells to give: its box
  // takes them out of both, so the grid is compared where it has points to recover.
  Eigen::Vector3d robot_min, robot_max;
  RobotModel::kurt3d().boundingBox(robot_min, robot_max);
  const Eigen::Vector3f margin = Eigen::Vector3f::Constant(0.10f); // the noise's 3σ
  Classifier organized;
  organized.setRobotBox(robot_min.cast<float>() - margin, robot_max.cast<float>() + margin);
  organized.setInputCloud(scan.cloud);
  pcl::PointCloud<PointXYZSemantic> expected, out;
  organized.filter(expected);
  Classifier c;
  c.setRobotBox(robot_min.cast<float>() - margin, robot_max.cast<float>() + margin);
  c.setInputCloud(copy.cloud);
  c.filter(out);
  EXPECT_EQ(c.getMethod(), Classifier::Method::RecoveredProfiles);
  ASSERT_EQ(out.size(), copy.cloud->size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    same += out[i].label == expected[copy.original[i]].label;
  EXPECT_GT(double(same) / out.size(), 0.999);
  EXPECT_GE(agreement(out, copy.truth), 0.95);
}

TEST(UnorganizedClassification, ShuffledAndVoxelFilteredCopiesAgreeWithGroundTruthOn95Percent)
{
  for (const std::string scene : {"corridor", "arena"})
    for (double sigma : {0.0, 0.03})
      for (double leaf : {0.0, 0.05, 0.10}) {
        SCOPED_TRACE(scene + " sigma " + std::to_string(sigma) + " leaf " + std::to_string(leaf));
        const Copy copy = unorganizedCopy(scanOf(scene, sigma), leaf);
        Classifier c;
        c.setScanGridRecovery(false); // the local-surface method also on the shuffled copy
        c.setInputCloud(copy.cloud);
        pcl::PointCloud<PointXYZSemantic> out;
        c.filter(out);
        EXPECT_EQ(c.getMethod(), Classifier::Method::LocalSurface);
        EXPECT_GE(agreement(out, copy.truth), 0.95);
        if (leaf > 0) { // and so does the default, which finds no grid in a voxel grid
          Classifier by_default;
          by_default.setInputCloud(copy.cloud);
          by_default.filter(out);
          EXPECT_EQ(by_default.getMethod(), Classifier::Method::LocalSurface);
        }
      }
}

TEST(UnorganizedClassification, FloorAndCeilingAreRightWithTheSensorKnownOrUnknown)
{
  const Copy copy = unorganizedCopy(scanOf("corridor", 0.03), 0.05);
  pcl::PointCloud<PointXYZSemantic> out;
  auto run = [&](const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, Classifier& c) {
    c.setInputCloud(cloud);
    c.filter(out);
    return agreement(out, copy.truth);
  };
  // The scan's own frame: VIEWPOINT (0,0,0) is where the sensor was, and plausible.
  Classifier from_cloud;
  EXPECT_GE(run(copy.cloud, from_cloud), 0.95);
  EXPECT_EQ(from_cloud.getLocalSurfaceClassifier().getSensorSource(),
            LocalSurfaceClassifier<pcl::PointXYZ>::SensorSource::Cloud);
  // Told nothing is known: the height rule.
  Classifier unknown;
  unknown.setSensorOriginUnknown(true);
  EXPECT_GE(run(copy.cloud, unknown), 0.95);
  EXPECT_EQ(unknown.getLocalSurfaceClassifier().getSensorSource(),
            LocalSurfaceClassifier<pcl::PointXYZ>::SensorSource::Unknown);

  // Moved 5 m up with VIEWPOINT still (0,0,0): below the floor, so not trusted; trusted, it
  // would make every surface face down. The height rule keeps the labels.
  pcl::PointCloud<pcl::PointXYZ>::Ptr raised(new pcl::PointCloud<pcl::PointXYZ>(*copy.cloud));
  for (auto& p : *raised)
    p.z += 5.0f;
  Classifier implausible;
  EXPECT_GE(run(raised, implausible), 0.95);
  EXPECT_EQ(implausible.getLocalSurfaceClassifier().getSensorSource(),
            LocalSurfaceClassifier<pcl::PointXYZ>::SensorSource::Unknown);
  // Given, the sensor is used as it is: the right one, and a wrong one below the floor.
  Classifier given;
  given.setSensorOrigin(Eigen::Vector3f(0, 0, 5));
  EXPECT_GE(run(raised, given), 0.95);
  Classifier wrong;
  wrong.setSensorOrigin(Eigen::Vector3f(0, 0, 0));
  wrong.setArtefactRegionEnabled(false);
  run(raised, wrong);
  EXPECT_LT(floorRecall(out, copy.truth), 0.2); // the floor, seen from below, is ceiling

  // Moved 0.6 m sideways with VIEWPOINT (0,0,0), as the second ETH view: the height is right,
  // and floor vs ceiling hardly depends on the rest.
  pcl::PointCloud<pcl::PointXYZ>::Ptr aside(new pcl::PointCloud<pcl::PointXYZ>(*copy.cloud));
  for (auto& p : *aside)
    p.x += 0.6f;
  Classifier sideways;
  sideways.setArtefactRegionEnabled(false);
  EXPECT_GE(run(aside, sideways), 0.95);
}

TEST(UnorganizedClassification, AnotherUpAxisGivesTheSameAgreement)
{
  const SimulatedScan& scan = scanOf("arena", 0.03);
  const Eigen::Matrix3f rotation = Eigen::AngleAxisf(M_PI / 2, Eigen::Vector3f::UnitX()).toRotationMatrix(); // z → −y
  for (double leaf : {0.0, 0.05}) {
    SCOPED_TRACE(leaf);
    Copy copy = unorganizedCopy(scan, leaf);
    for (auto& p : *copy.cloud)
      p.getVector3fMap() = rotation * p.getVector3fMap();
    Classifier c;
    c.setUpAxis(rotation * Eigen::Vector3f::UnitZ());
    c.setInputCloud(copy.cloud);
    pcl::PointCloud<PointXYZSemantic> out;
    c.filter(out);
    EXPECT_EQ(c.getMethod(), leaf > 0 ? Classifier::Method::LocalSurface : Classifier::Method::RecoveredProfiles);
    EXPECT_GE(agreement(out, copy.truth), 0.95);
    Classifier z_up; // not told: the walls become floor and ceiling
    z_up.setInputCloud(copy.cloud);
    z_up.filter(out);
    EXPECT_LT(agreement(out, copy.truth), 0.7);
  }
}

TEST(UnorganizedClassification, SetIndicesLabelsOnlyTheIndexedPoints)
{
  const Copy copy = unorganizedCopy(scanOf("corridor", 0.0), 0.05);
  pcl::IndicesPtr indices(new pcl::Indices);
  for (std::size_t i = 0; i < copy.cloud->size(); i += 2)
    indices->push_back(static_cast<int>(i));
  Classifier c;
  c.setInputCloud(copy.cloud);
  c.setIndices(indices);
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  ASSERT_EQ(out.size(), copy.cloud->size());
  std::size_t good = 0, total = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (i % 2) {
      ASSERT_EQ(out[i].label, 0u) << i;
      continue;
    }
    if (copy.truth[i] == 0 || copy.truth[i] == 4)
      continue;
    ++total;
    good += out[i].label == copy.truth[i];
  }
  EXPECT_GE(double(good) / total, 0.95);
  std::size_t counted = 0;
  for (const auto n : c.getLabelCounts())
    counted += n;
  EXPECT_EQ(counted, indices->size());
}

TEST(UnorganizedClassification, AMultiBeamSweepGetsItsRingsBack)
{
  ScanSimulator sim(Scene::byName("arena"), ScannerModel::velodyneHdl64e());
  const SimulatedScan scan = sim.simulateSequence(1, 5)[0];
  const Copy copy = unorganizedCopy(scan, 0.0);
  Classifier c;
  c.setInputCloud(copy.cloud);
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  EXPECT_EQ(c.getMethod(), Classifier::Method::RecoveredProfiles);
  Classifier organized;
  organized.setInputCloud(scan.cloud);
  pcl::PointCloud<PointXYZSemantic> expected;
  organized.filter(expected);
  std::size_t same = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    same += out[i].label == expected[copy.original[i]].label;
  EXPECT_GT(double(same) / out.size(), 0.995);
}
