// LocalSurfaceClassifier on analytic clouds: the τ rule on the local slope, floor vs ceiling
// from the sensor side and from the height rule, setIndices, other up axes, NaN points.
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/local_surface_classifier.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

using namespace pcl_semantic;
using Local = LocalSurfaceClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
constexpr double kDeg = M_PI / 180.0;

/// A box room 6 × 4 m, floor z = 0, ceiling z = 2.5, a table top (1 × 1 m) at z = 0.4, sampled
/// on a 6 cm grid with small noise, in random order. The truth of each point is its surface.
pcl::PointCloud<pcl::PointXYZ>
makeRoom(std::vector<SemanticLabel>& truth, std::uint32_t seed = 1)
{
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  truth.clear();
  auto add = [&](float x, float y, float z, SemanticLabel label) {
    cloud.push_back(pcl::PointXYZ(x + noise(rng), y + noise(rng), z + noise(rng)));
    truth.push_back(label);
  };
  const float s = 0.06f;
  for (float x = -3.0f; x <= 3.0f; x += s)
    for (float y = -2.0f; y <= 2.0f; y += s) {
      add(x, y, 0.0f, SemanticLabel::Floor);
      add(x, y, 2.5f, SemanticLabel::Ceiling);
    }
  for (float z = s; z < 2.5f; z += s) {
    for (float x = -3.0f; x <= 3.0f; x += s) {
      add(x, -2.0f, z, SemanticLabel::Object);
      add(x, 2.0f, z, SemanticLabel::Object);
    }
    for (float y = -2.0f + s; y < 2.0f; y += s) {
      add(-3.0f, y, z, SemanticLabel::Object);
      add(3.0f, y, z, SemanticLabel::Object);
    }
  }
  for (float x = 1.0f; x <= 2.0f; x += s)
    for (float y = -0.5f; y <= 0.5f; y += s)
      add(x, y, 0.4f, SemanticLabel::Floor); // seen from a sensor above it: facing up
  std::vector<std::size_t> order(cloud.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  pcl::PointCloud<pcl::PointXYZ> shuffled;
  std::vector<SemanticLabel> shuffled_truth;
  for (const auto i : order) {
    shuffled.push_back(cloud[i]);
    shuffled_truth.push_back(truth[i]);
  }
  truth = shuffled_truth;
  return shuffled;
}

/// Share of points whose label equals the truth, over points whose truth is not unknown.
double
agreement(const pcl::PointCloud<PointXYZSemantic>& out, const std::vector<SemanticLabel>& truth)
{
  std::size_t good = 0, total = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (truth[i] == SemanticLabel::Unknown)
      continue;
    ++total;
    good += out[i].label == static_cast<std::uint32_t>(truth[i]);
  }
  return total ? double(good) / total : 0.0;
}

/// A horizontal 2 × 2 m plane at height z (a 3 cm grid).
pcl::PointCloud<pcl::PointXYZ>
makePlane(float z)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (float x = -1.0f; x <= 1.0f; x += 0.03f)
    for (float y = -1.0f; y <= 1.0f; y += 0.03f)
      cloud.push_back(pcl::PointXYZ(x, y, z));
  return cloud;
}

std::uint32_t
majorityLabel(const pcl::PointCloud<PointXYZSemantic>& out)
{
  std::array<std::size_t, kNumLabels> counts{};
  for (const auto& p : out)
    ++counts[p.label];
  return static_cast<std::uint32_t>(std::max_element(counts.begin(), counts.end()) - counts.begin());
}
} // namespace

TEST(LocalSurfaceClassifier, LabelFromNormalFollowsThePapersTau)
{
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  const double tau = 20 * kDeg;
  auto tilted = [](double slope_deg) {
    return Eigen::Vector3f(std::sin(slope_deg * kDeg), 0.0f, std::cos(slope_deg * kDeg));
  };
  EXPECT_EQ(Local::labelFromNormal(tilted(19.9), up, tau, 1.0f), SemanticLabel::Floor);
  EXPECT_EQ(Local::labelFromNormal(tilted(19.9), up, tau, -1.0f), SemanticLabel::Ceiling);
  EXPECT_EQ(Local::labelFromNormal(-tilted(19.9), up, tau, -1.0f), SemanticLabel::Floor);
  EXPECT_EQ(Local::labelFromNormal(tilted(20.1), up, tau, 1.0f), SemanticLabel::Object);
  EXPECT_EQ(Local::labelFromNormal(tilted(90.0), up, tau, 1.0f), SemanticLabel::Object);
  EXPECT_EQ(Local::labelFromNormal(tilted(160.1), up, tau, 1.0f), SemanticLabel::Ceiling);
}

TEST(LocalSurfaceClassifier, LabelsAShuffledRoomWithTheSensorGivenOrUnknown)
{
  std::vector<SemanticLabel> truth;
  const auto room = makeRoom(truth);
  for (bool unknown : {false, true}) {
    SCOPED_TRACE(unknown ? "sensor unknown" : "sensor given");
    Local c;
    c.setInputCloud(room.makeShared());
    c.setArtefactRegionEnabled(false);
    if (unknown)
      c.setSensorOriginUnknown(true);
    else
      c.setSensorOrigin(Eigen::Vector3f(0.0f, 0.0f, 1.0f));
    pcl::PointCloud<PointXYZSemantic> out;
    c.filter(out);
    ASSERT_EQ(out.size(), room.size());
    EXPECT_EQ(out.height, 1u);
    // Only points within the neighbourhood radius of an edge may differ.
    EXPECT_GT(agreement(out, truth), 0.95);
    EXPECT_EQ(c.getSensorSource(), unknown ? Local::SensorSource::Unknown : Local::SensorSource::Given);
    EXPECT_NEAR(c.getFloorLevel(), 0.0, 0.05);
    EXPECT_NEAR(c.getCeilingLevel(), 2.5, 0.05);
    EXPECT_GT(c.getLabelCounts()[3], 0u);
  }
}

TEST(LocalSurfaceClassifier, FloorOrCeilingFollowsTheSideTheSensorIsOn)
{
  const auto plane = makePlane(1.0f).makeShared();
  pcl::PointCloud<PointXYZSemantic> out;
  Local c;
  c.setInputCloud(plane);
  c.setArtefactRegionEnabled(false);
  c.setSensorOrigin(Eigen::Vector3f(0.3f, 0.0f, 0.0f)); // below the plane: its underside
  c.filter(out);
  EXPECT_EQ(majorityLabel(out), 3u);
  EXPECT_EQ(c.getLabelCounts()[3], plane->size());
  c.setSensorOrigin(Eigen::Vector3f(0.3f, 0.0f, 2.0f)); // above: its top
  c.filter(out);
  EXPECT_EQ(c.getLabelCounts()[1], plane->size());

  // The cloud's own sensor_origin_ (a PCD VIEWPOINT) is used when nothing is given.
  auto viewed = makePlane(1.0f);
  viewed.sensor_origin_ = Eigen::Vector4f(0.0f, 0.0f, 2.5f, 0.0f);
  Local from_cloud;
  from_cloud.setInputCloud(viewed.makeShared());
  from_cloud.filter(out);
  EXPECT_EQ(from_cloud.getSensorSource(), Local::SensorSource::Cloud);
  EXPECT_EQ(from_cloud.getLabelCounts()[1], viewed.size());

  // A single horizontal level and no sensor: floor (a sensor stands on its floor).
  Local unknown;
  unknown.setInputCloud(plane);
  unknown.setSensorOriginUnknown(true);
  unknown.filter(out);
  EXPECT_EQ(unknown.getLabelCounts()[1], plane->size());
  EXPECT_TRUE(std::isnan(unknown.getCeilingLevel()));
}

TEST(LocalSurfaceClassifier, AnImplausibleViewpointFallsBackToTheHeightRule)
{
  std::vector<SemanticLabel> truth;
  auto room = makeRoom(truth);
  // A VIEWPOINT below the floor cannot be where the room was scanned from; trusted, it would
  // turn floor and ceiling around (both face away from it... the floor faces down from it).
  room.sensor_origin_ = Eigen::Vector4f(0.0f, 0.0f, -3.0f, 0.0f);
  Local c;
  c.setArtefactRegion(0.40, -1.0, 0.20); // the former Kurt3D cylinder: where it is placed shows
  c.setInputCloud(room.makeShared());
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  EXPECT_EQ(c.getSensorSource(), Local::SensorSource::Unknown);
  EXPECT_GT(agreement(out, truth), 0.95);
  EXPECT_EQ(c.getLabelCounts()[4], 0u); // no artefact cylinder about a sensor we do not know

  // A plausible one (inside the room) is used, artefact cylinder about it included.
  room.sensor_origin_ = Eigen::Vector4f(0.0f, 0.0f, 0.6f, 0.0f);
  c.setInputCloud(room.makeShared());
  c.filter(out);
  EXPECT_EQ(c.getSensorSource(), Local::SensorSource::Cloud);
  EXPECT_GT(c.getLabelCounts()[4], 0u); // the floor under the sensor, within 0.4 m and 1 m down
  EXPECT_GT(agreement(out, truth), 0.93);

  // The default region is empty: no robot is assumed.
  Local plain;
  plain.setInputCloud(room.makeShared());
  plain.filter(out);
  EXPECT_TRUE(plain.getArtefactRegion().empty());
  EXPECT_EQ(plain.getLabelCounts()[4], 0u);
}

TEST(LocalSurfaceClassifier, SetIndicesLabelsOnlyTheIndexedPointsAndUsesOnlyThemAsNeighbours)
{
  // A floor crossed by a slope of 40° that is four times denser; only the floor is indexed.
  // Were the slope's points neighbours, they would outvote the floor's and make it object.
  pcl::PointCloud<pcl::PointXYZ> cloud = makePlane(0.0f);
  const std::size_t floor_points = cloud.size();
  const float slope = std::tan(40.0f * static_cast<float>(kDeg));
  for (float x = -1.0f; x <= 1.0f; x += 0.015f)
    for (float y = -1.0f; y <= 1.0f; y += 0.015f)
      cloud.push_back(pcl::PointXYZ(x, y, slope * x));
  pcl::IndicesPtr indices(new pcl::Indices(floor_points));
  std::iota(indices->begin(), indices->end(), 0);
  Local c;
  c.setInputCloud(cloud.makeShared());
  c.setIndices(indices);
  c.setSensorOrigin(Eigen::Vector3f(0.5f, 0.0f, 1.5f));
  c.setArtefactRegionEnabled(false);
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  ASSERT_EQ(out.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    ASSERT_EQ(out[i].label, i < floor_points ? 1u : 0u) << i;
  EXPECT_EQ(c.getLabelCounts()[1], floor_points);
  EXPECT_EQ(c.getLabelCounts()[0], 0u); // counts cover the indexed points only

  // Without indices the floor along the crossing takes the slope's label.
  Local all;
  all.setInputCloud(cloud.makeShared());
  all.setSensorOrigin(Eigen::Vector3f(0.5f, 0.0f, 1.5f));
  all.setArtefactRegionEnabled(false);
  all.filter(out);
  std::size_t floor_as_object = 0;
  for (std::size_t i = 0; i < floor_points; ++i)
    floor_as_object += out[i].label == 2u;
  EXPECT_GT(floor_as_object, floor_points / 20);
}

TEST(LocalSurfaceClassifier, AnotherUpAxisGivesTheSameLabelsOnTheRotatedCloud)
{
  std::vector<SemanticLabel> truth;
  const auto room = makeRoom(truth);
  Local reference;
  reference.setInputCloud(room.makeShared());
  reference.setSensorOrigin(Eigen::Vector3f(0.0f, 0.0f, 1.0f));
  pcl::PointCloud<PointXYZSemantic> expected;
  reference.filter(expected);
  // z up → −y up (a camera-style frame), and an oblique axis.
  const Eigen::Matrix3f to_minus_y = Eigen::AngleAxisf(M_PI / 2, Eigen::Vector3f::UnitX()).toRotationMatrix();
  const Eigen::Matrix3f oblique = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  for (const Eigen::Matrix3f& rotation : {to_minus_y, oblique}) {
    pcl::PointCloud<pcl::PointXYZ> rotated;
    for (const auto& p : room)
      rotated.push_back(pcl::PointXYZ(0, 0, 0)), rotated.back().getVector3fMap() = rotation * p.getVector3fMap();
    Local c;
    c.setInputCloud(rotated.makeShared());
    c.setUpAxis(rotation * Eigen::Vector3f::UnitZ());
    c.setSensorOrigin(rotation * Eigen::Vector3f(0.0f, 0.0f, 1.0f));
    pcl::PointCloud<PointXYZSemantic> out;
    c.filter(out);
    std::size_t same = 0;
    for (std::size_t i = 0; i < out.size(); ++i)
      same += out[i].label == expected[i].label;
    EXPECT_GT(double(same) / out.size(), 0.995);
    EXPECT_GT(agreement(out, truth), 0.95);
    // Told nothing, z is taken as up and the walls y = ±2 become floor and ceiling.
    Local wrong;
    wrong.setInputCloud(rotated.makeShared());
    wrong.setSensorOrigin(rotation * Eigen::Vector3f(0.0f, 0.0f, 1.0f));
    wrong.filter(out);
    EXPECT_LT(agreement(out, truth), 0.8);
  }
}

TEST(LocalSurfaceClassifier, NaNPointsStayUnknownAndTheLayoutIsKept)
{
  auto plane = makePlane(0.0f);
  plane.width = 67;
  plane.height = static_cast<std::uint32_t>(plane.size() / 67);
  plane.resize(plane.width * plane.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  plane[5] = pcl::PointXYZ(nan, nan, nan);
  plane.is_dense = false;
  Local c;
  c.setInputCloud(plane.makeShared());
  c.setSensorOrigin(Eigen::Vector3f(0, 0, 1));
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  EXPECT_EQ(out.width, plane.width);
  EXPECT_EQ(out.height, plane.height);
  EXPECT_FALSE(out.is_dense);
  EXPECT_EQ(out[5].label, 0u);
  EXPECT_TRUE(std::isnan(out[5].x));
  EXPECT_EQ(out[6].label, 1u);
}

TEST(LocalSurfaceClassifier, BadInputAndParametersGetClearErrors)
{
  Local c;
  pcl::PointCloud<PointXYZSemantic> out;
  EXPECT_THROW(c.filter(out), InputError);
  c.setInputCloud(pcl::PointCloud<pcl::PointXYZ>().makeShared());
  EXPECT_THROW(c.filter(out), InputError);
  c.setInputCloud(makePlane(0.0f).makeShared());
  c.setIndices(pcl::IndicesPtr(new pcl::Indices{0, 1, 1000000}));
  EXPECT_THROW(c.filter(out), InputError);
  EXPECT_THROW(c.setTau(0.0), InputError);
  EXPECT_THROW(c.setMinDistance(-1.0), InputError);
  EXPECT_THROW(c.setUpAxis(Eigen::Vector3f::Zero()), InputError);
  EXPECT_THROW(c.setSensorOrigin(Eigen::Vector3f(std::nanf(""), 0, 0)), InputError);
  EXPECT_THROW(c.setKSearch(2), InputError);
  EXPECT_THROW(c.setRadiusSearch(-0.1), InputError);
  EXPECT_THROW(c.setArtefactRegion(0.3, 1.0, -1.0), InputError);
  // Too few points for a plane: unknown, no error.
  pcl::PointCloud<pcl::PointXYZ> two;
  two.push_back(pcl::PointXYZ(1, 2, 3));
  two.push_back(pcl::PointXYZ(1, 2, 4));
  Local small;
  small.setInputCloud(two.makeShared());
  small.filter(out);
  EXPECT_EQ(small.getLabelCounts()[0], 2u);
}
