#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/io/sequence_io.h>

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Eigen::Isometry3d
makePose(double x, double y, double z, double yaw, double pitch = 0.0, double roll = 0.0)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

/// A closed 6 x 4 m room, floor z = 0, ceiling z = 2.6, one pillar.
Scene
simpleRoom()
{
  Scene room("room");
  room.addBox(OrientedBox::fromMinMax({-3.2, -2.2, -0.1}, {3.2, 2.2, 0.0}));
  room.addBox(OrientedBox::fromMinMax({-3.2, -2.2, 2.6}, {3.2, 2.2, 2.7}));
  room.addBox(OrientedBox::fromMinMax({-3.2, -2.2, 0.0}, {-3.0, 2.2, 2.6}));
  room.addBox(OrientedBox::fromMinMax({3.0, -2.2, 0.0}, {3.2, 2.2, 2.6}));
  room.addBox(OrientedBox::fromMinMax({-3.0, -2.2, 0.0}, {3.0, -2.0, 2.6}));
  room.addBox(OrientedBox::fromMinMax({-3.0, 2.0, 0.0}, {3.0, 2.2, 2.6}));
  room.addCylinder(VerticalCylinder(1.5, 1.0, 0.0, 0.2, 2.6));
  return room;
}

bool
isNan(const pcl::PointXYZ& p) { return std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z); }

bool
sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

int
runCommand(const std::string& command)
{
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string
readWholeFile(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

double
yawOf(const Eigen::Matrix3d& r) { return std::atan2(r(1, 0), r(0, 0)); }

struct TempDir
{
  fs::path path;
  explicit TempDir(const std::string& tag)
  : path(fs::temp_directory_path() /
         ("pcl_semantic_sim_" + tag + "_" + std::to_string(::getpid())))
  {
    fs::remove_all(path);
  }
  ~TempDir() { fs::remove_all(path); }
};
} // namespace

// ------------------------------------------------------------------------------- ray casting

TEST(RayCasting, AxisAlignedBoxKnownAnswers)
{
  const OrientedBox box({0.0, 0.0, 0.0}, {1.0, 2.0, 3.0});
  RayHit hit;
  ASSERT_TRUE(box.intersect({-5.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, hit));
  EXPECT_NEAR(hit.distance, 4.0, 1e-12);
  EXPECT_TRUE(hit.normal.isApprox(Eigen::Vector3d(-1.0, 0.0, 0.0)));
  ASSERT_TRUE(box.intersect({0.5, 0.5, 10.0}, {0.0, 0.0, -1.0}, hit));
  EXPECT_NEAR(hit.distance, 7.0, 1e-12);
  EXPECT_TRUE(hit.normal.isApprox(Eigen::Vector3d(0.0, 0.0, 1.0)));
  // Diagonal ray into the +y face: from (0, 6, 0) towards (0.5, 1.5, 0) -> enters y = 2 at x = 4/9.
  const Eigen::Vector3d d = Eigen::Vector3d(0.5, -4.5, 0.0).normalized();
  ASSERT_TRUE(box.intersect({0.0, 6.0, 0.0}, d, hit));
  EXPECT_NEAR(hit.distance, std::hypot(4.0 / 9.0, 4.0), 1e-12);
  EXPECT_TRUE(hit.normal.isApprox(Eigen::Vector3d(0.0, 1.0, 0.0)));
  EXPECT_FALSE(box.intersect({-5.0, 2.5, 0.0}, {1.0, 0.0, 0.0}, hit));  // passes beside
  EXPECT_FALSE(box.intersect({-5.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, hit)); // points away
  EXPECT_FALSE(box.intersect({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, hit));   // starts inside
}

TEST(RayCasting, RotatedBoxKnownAnswers)
{
  // Turned by 90° about z: its 2 m half extent now lies along world x.
  const OrientedBox box({10.0, 0.0, 0.0}, {1.0, 2.0, 3.0},
                        Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  RayHit hit;
  ASSERT_TRUE(box.intersect({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, hit));
  EXPECT_NEAR(hit.distance, 8.0, 1e-12);
  EXPECT_NEAR(hit.normal.x(), -1.0, 1e-12);
  ASSERT_TRUE(box.intersect({10.0, 0.9, -10.0}, {0.0, 0.0, 1.0}, hit));
  EXPECT_NEAR(hit.distance, 7.0, 1e-12);
  EXPECT_FALSE(box.intersect({10.0, 1.1, -10.0}, {0.0, 0.0, 1.0}, hit));  // outside y +-1
  // A 20° ramp: the normal of its top face makes 20° with z.
  const OrientedBox ramp({0.0, 0.0, 0.0}, {2.0, 1.0, 0.1},
                         Eigen::AngleAxisd(-20.0 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix());
  ASSERT_TRUE(ramp.intersect({0.0, 0.0, 5.0}, {0.0, 0.0, -1.0}, hit));
  EXPECT_NEAR(hit.distance, 5.0 - 0.1 / std::cos(20.0 * kDeg), 1e-12);
  EXPECT_NEAR(hit.normal.z(), std::cos(20.0 * kDeg), 1e-12);
  EXPECT_NEAR(hit.normal.x(), -std::sin(20.0 * kDeg), 1e-12);
}

TEST(RayCasting, VerticalCylinderKnownAnswers)
{
  const VerticalCylinder cylinder(2.0, 0.0, 0.0, 0.5, 2.0);
  RayHit hit;
  ASSERT_TRUE(cylinder.intersect({0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, hit));
  EXPECT_NEAR(hit.distance, 1.5, 1e-12);
  EXPECT_TRUE(hit.normal.isApprox(Eigen::Vector3d(-1.0, 0.0, 0.0)));
  // Off-axis: y = 0.3 meets the circle at x = 2 - 0.4.
  ASSERT_TRUE(cylinder.intersect({0.0, 0.3, 1.0}, {1.0, 0.0, 0.0}, hit));
  EXPECT_NEAR(hit.distance, 1.6, 1e-12);
  EXPECT_TRUE(hit.normal.isApprox(Eigen::Vector3d(-0.8, 0.6, 0.0)));
  ASSERT_TRUE(cylinder.intersect({2.3, 0.0, 5.0}, {0.0, 0.0, -1.0}, hit));  // top cap
  EXPECT_NEAR(hit.distance, 3.0, 1e-12);
  EXPECT_TRUE(hit.normal.isApprox(Eigen::Vector3d(0.0, 0.0, 1.0)));
  ASSERT_TRUE(cylinder.intersect({2.0, 0.2, -1.0}, {0.0, 0.0, 1.0}, hit));  // bottom cap
  EXPECT_NEAR(hit.distance, 1.0, 1e-12);
  EXPECT_TRUE(hit.normal.isApprox(Eigen::Vector3d(0.0, 0.0, -1.0)));
  // Sloped ray hitting the side below the top: z(x = 1.5) = 1 + 0.75.
  const Eigen::Vector3d sloped = Eigen::Vector3d(1.0, 0.0, 0.5).normalized();
  ASSERT_TRUE(cylinder.intersect({0.0, 0.0, 1.0}, sloped, hit));
  EXPECT_NEAR(hit.distance, 1.5 * std::sqrt(1.25), 1e-12);
  EXPECT_FALSE(cylinder.intersect({0.0, 0.0, 2.5}, {1.0, 0.0, 0.0}, hit));  // above the top
  EXPECT_FALSE(cylinder.intersect({0.0, 0.6, 1.0}, {1.0, 0.0, 0.0}, hit));  // beside
  // Leaving the axis above the cylinder, crossing the top plane outside the radius: no hit.
  EXPECT_FALSE(cylinder.intersect({2.0, 0.0, 3.0}, {0.6, 0.0, -0.8}, hit));
  EXPECT_FALSE(cylinder.intersect({2.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, hit));  // inside
}

TEST(RayCasting, SceneReturnsNearestPrimitive)
{
  Scene scene;
  scene.addBox(OrientedBox::fromMinMax({5.0, -1.0, -1.0}, {6.0, 1.0, 1.0}));
  scene.addCylinder(VerticalCylinder(3.0, 0.0, -1.0, 0.25, 2.0));
  RayHit hit;
  ASSERT_TRUE(scene.intersectRay({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 30.0, hit));
  EXPECT_NEAR(hit.distance, 2.75, 1e-12);
  ASSERT_TRUE(scene.intersectRay({0.0, 0.5, 0.0}, {1.0, 0.0, 0.0}, 30.0, hit));
  EXPECT_NEAR(hit.distance, 5.0, 1e-12);
  EXPECT_FALSE(scene.intersectRay({0.0, 0.5, 0.0}, {1.0, 0.0, 0.0}, 4.0, hit));  // max range
  EXPECT_TRUE(scene.contains({5.5, 0.0, 0.0}));
  EXPECT_FALSE(scene.contains({4.0, 0.0, 0.0}));
}

TEST(RayCasting, InvalidPrimitivesThrow)
{
  EXPECT_THROW(OrientedBox({0, 0, 0}, {1.0, 0.0, 1.0}), InputError);
  EXPECT_THROW(VerticalCylinder(0, 0, 0, -0.1, 1.0), InputError);
  EXPECT_THROW(OrientedBox({0, 0, 0}, {1, 1, 1}, 2.0 * Eigen::Matrix3d::Identity()), InputError);
}

// ----------------------------------------------------------------------------- models/scenes

TEST(ScannerModel, DefaultsMatchThePaper)
{
  const ScannerModel m;
  EXPECT_EQ(m.getNumProfiles(), 240);
  EXPECT_EQ(m.getPointsPerProfile(), 181);
  EXPECT_EQ(m.numRays(), 43440);
  EXPECT_DOUBLE_EQ(m.getRangeNoiseSigma(), 0.03);
  EXPECT_DOUBLE_EQ(m.getMaxRange(), 30.0);
  EXPECT_NEAR(m.azimuth(1), 1.5 * kDeg, 1e-12);
  EXPECT_NEAR(m.azimuth(100), 150.0 * kDeg, 1e-12);
  EXPECT_NEAR(m.elevation(0), -90.0 * kDeg, 1e-12);
  EXPECT_NEAR(m.elevation(90), 0.0, 1e-12);
  EXPECT_NEAR(m.elevation(180), 90.0 * kDeg, 1e-12);
  EXPECT_TRUE(m.rayDirection(60, 90).isApprox(Eigen::Vector3d(0.0, 1.0, 0.0), 1e-12));
  EXPECT_NEAR(m.rayDirection(0, 0).z(), -1.0, 1e-12);
}

TEST(ScannerModel, MultiBeamPresetAndValidation)
{
  const ScannerModel hdl = ScannerModel::velodyneHdl64e();
  EXPECT_EQ(hdl.getNumProfiles(), 2000);
  EXPECT_EQ(hdl.getPointsPerProfile(), 64);
  EXPECT_NEAR(hdl.elevation(0), -24.8 * kDeg, 1e-12);
  EXPECT_NEAR(hdl.elevation(63), 2.0 * kDeg, 1e-12);
  EXPECT_NO_THROW(hdl.validate());
  ScannerModel bad;
  bad.setRangeNoiseSigma(-0.01);
  EXPECT_THROW(bad.validate(), InputError);
  bad = ScannerModel();
  bad.setPointsPerProfile(1);
  EXPECT_THROW(bad.validate(), InputError);
  bad = ScannerModel();
  bad.setElevationRangeDeg(10.0, -10.0);
  EXPECT_THROW(bad.validate(), InputError);
  ScanSimulator simulator;
  EXPECT_THROW(simulator.setScanner(bad), InputError);
}

TEST(Scene, ByNameKnowsCorridorAndArena)
{
  EXPECT_EQ(Scene::byName("corridor").getName(), "corridor");
  EXPECT_EQ(Scene::byName("arena").getName(), "arena");
  try {
    Scene::byName("moon");
    FAIL() << "no exception for an unknown scene";
  }
  catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("moon"), std::string::npos);
    EXPECT_NE(what.find("corridor"), std::string::npos);
    EXPECT_NE(what.find("arena"), std::string::npos);
  }
}

// ------------------------------------------------------------------------------ simulation

TEST(ScanSimulator, SameSeedSamePointsDifferentSeedDiffers)
{
  const ScanSimulator simulator;
  const Eigen::Isometry3d pose = makePose(1.0, 0.1, 0.5, 0.2, 0.02, -0.01);
  const SimulatedScan a = simulator.simulate(pose, 42);
  const SimulatedScan b = simulator.simulate(pose, 42);
  const SimulatedScan c = simulator.simulate(pose, 43);
  ASSERT_EQ(a.cloud->size(), b.cloud->size());
  ASSERT_EQ(a.cloud->size(), c.cloud->size());
  std::size_t differing = 0;
  for (std::size_t k = 0; k < a.cloud->size(); ++k) {
    const auto& p = a.cloud->points[k];
    const auto& q = b.cloud->points[k];
    ASSERT_TRUE(sameBits(p.x, q.x) && sameBits(p.y, q.y) && sameBits(p.z, q.z)) << "point " << k;
    ASSERT_EQ(a.labels->points[k].label, b.labels->points[k].label);
    const auto& r = c.cloud->points[k];
    if (!isNan(p) && (p.x != r.x || p.y != r.y || p.z != r.z))
      ++differing;
  }
  EXPECT_GT(differing, a.cloud->size() / 2);

  // Whole sequences too.
  const auto s1 = simulator.simulateSequence(3, 7);
  const auto s2 = simulator.simulateSequence(3, 7);
  const auto s3 = simulator.simulateSequence(3, 8);
  ASSERT_EQ(s1.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(s1[k].groundtruth_pose.matrix() == s2[k].groundtruth_pose.matrix());
    EXPECT_TRUE(s1[k].odometry_pose.matrix() == s2[k].odometry_pose.matrix());
    EXPECT_EQ(std::memcmp(s1[k].cloud->points.data(), s2[k].cloud->points.data(),
                          s1[k].cloud->size() * sizeof(pcl::PointXYZ)),
              0);
  }
  EXPECT_FALSE(s1[1].groundtruth_pose.matrix() == s3[1].groundtruth_pose.matrix());
}

TEST(ScanSimulator, OrganizedLayoutWithNaNForMisses)
{
  // Only a floor plate, no walls or ceiling: every ray above the horizon misses.
  Scene plate("plate");
  plate.addBox(OrientedBox::fromMinMax({-5.0, -5.0, -0.1}, {5.0, 5.0, 0.0}));
  ScanSimulator simulator(plate, ScannerModel());
  const SimulatedScan scan = simulator.simulate(makePose(0.0, 0.0, 0.5, 0.0), 1);
  const auto& cloud = *scan.cloud;
  const auto& labels = *scan.labels;
  ASSERT_EQ(cloud.width, 240u);
  ASSERT_EQ(cloud.height, 181u);
  ASSERT_EQ(cloud.size(), 43440u);
  EXPECT_TRUE(cloud.isOrganized());
  EXPECT_FALSE(cloud.is_dense);
  EXPECT_FALSE(labels.is_dense);
  ASSERT_EQ(labels.width, cloud.width);
  ASSERT_EQ(labels.height, cloud.height);
  for (std::uint32_t i = 0; i < cloud.width; ++i) {
    for (std::uint32_t j = 0; j < cloud.height; ++j) {
      const pcl::PointXYZ& p = cloud.at(i, j);
      const PointXYZSemantic& q = labels.at(i, j);
      if (j > 90)
        EXPECT_TRUE(isNan(p)) << "profile " << i << " beam " << j << " should miss";
      EXPECT_TRUE(sameBits(p.x, q.x) && sameBits(p.y, q.y) && sameBits(p.z, q.z));
      if (isNan(p))
        EXPECT_EQ(q.label, static_cast<std::uint32_t>(SemanticLabel::Unknown));
      else
        EXPECT_NE(q.label, static_cast<std::uint32_t>(SemanticLabel::Unknown));
    }
  }
  // Row 0 looks straight down onto the scanner mount, rows count bottom-up.
  EXPECT_LT(cloud.at(0, 0).z, -0.0f);
  EXPECT_EQ(labels.at(0, 0).label, static_cast<std::uint32_t>(SemanticLabel::Artefact));
  // Below the horizon but far out: the plate ends at 5 m, beam 89 (-1°) needs ~29 m.
  EXPECT_TRUE(isNan(cloud.at(0, 89)));
  // Beam 60 (-30°) hits the floor at 0.5 / tan 30° = 0.866 m ahead (profile 0 looks along +x).
  EXPECT_EQ(labels.at(0, 60).label, static_cast<std::uint32_t>(SemanticLabel::Floor));
  EXPECT_NEAR(cloud.at(0, 60).x, 0.5 / std::tan(30.0 * kDeg), 0.2);
}

TEST(ScanSimulator, MaxRangeAndMultiBeamLayout)
{
  Scene far_wall("far");
  far_wall.addBox(OrientedBox::fromMinMax({40.0, -50.0, -5.0}, {41.0, 50.0, 5.0}));
  ScannerModel scanner;
  scanner.setRangeNoiseSigma(0.0);
  ScanSimulator simulator(far_wall, scanner);
  simulator.setRobot(RobotModel::none());
  const SimulatedScan beyond = simulator.simulate(Eigen::Isometry3d::Identity(), 1);
  EXPECT_TRUE(isNan(beyond.cloud->at(0, 90)));  // 40 m > 30 m max range
  scanner.setMaxRange(50.0);
  simulator.setScanner(scanner);
  const SimulatedScan within = simulator.simulate(Eigen::Isometry3d::Identity(), 1);
  EXPECT_NEAR(within.cloud->at(0, 90).x, 40.0, 1e-4);

  ScanSimulator multibeam(Scene::corridor(), ScannerModel::velodyneHdl64e());
  const SimulatedScan scan = multibeam.simulate(makePose(0.0, 0.0, 0.5, 0.0), 3);
  ASSERT_EQ(scan.cloud->width, 2000u);
  ASSERT_EQ(scan.cloud->height, 64u);
  // Row 0 is the lowest ring: looking along the corridor (+x) it hits the floor, the top ring
  // (+2°) reaches much further.
  const pcl::PointXYZ& low = scan.cloud->at(0, 0);
  const pcl::PointXYZ& high = scan.cloud->at(0, 63);
  ASSERT_FALSE(isNan(low));
  ASSERT_FALSE(isNan(high));
  EXPECT_EQ(scan.labels->at(0, 0).label, static_cast<std::uint32_t>(SemanticLabel::Floor));
  EXPECT_NEAR(low.z, -0.5, 0.1);
  EXPECT_GT(high.x, 5.0 * low.x);
}

TEST(ScanSimulator, LabelsInASimpleRoom)
{
  const double sigma = 0.03;
  const double bound = 6.0 * sigma;  // along-ray noise moves a point by at most |noise|
  ScanSimulator simulator(simpleRoom(), ScannerModel());
  const Eigen::Isometry3d pose = makePose(-0.5, 0.2, 0.5, 0.4, 3.0 * kDeg, -2.0 * kDeg);
  const SimulatedScan scan = simulator.simulate(pose, 11);
  Eigen::Vector3d robot_min, robot_max;
  simulator.getRobot().boundingBox(robot_min, robot_max);
  std::size_t counts[kNumLabels] = {};
  for (const PointXYZSemantic& p : scan.labels->points) {
    ASSERT_TRUE(isValidLabel(p.label));
    ++counts[p.label];
    if (!std::isfinite(p.x))
      continue;
    const Eigen::Vector3d sensor(p.x, p.y, p.z);
    const Eigen::Vector3d world = pose * sensor;
    switch (static_cast<SemanticLabel>(p.label)) {
    case SemanticLabel::Floor:
      EXPECT_NEAR(world.z(), 0.0, bound);
      break;
    case SemanticLabel::Ceiling:
      EXPECT_NEAR(world.z(), 2.6, bound);
      break;
    case SemanticLabel::Object:
      EXPECT_GT(world.z(), -bound);
      EXPECT_LT(world.z(), 2.6 + bound);
      break;
    case SemanticLabel::Artefact:
      EXPECT_TRUE((sensor.array() >= robot_min.array() - bound).all() &&
                  (sensor.array() <= robot_max.array() + bound).all())
          << "artefact point " << sensor.transpose() << " outside the robot";
      break;
    default:
      ADD_FAILURE() << "a closed room has no missing returns";
    }
  }
  EXPECT_EQ(counts[0], 0u);
  EXPECT_GT(counts[1], 5000u);
  EXPECT_GT(counts[2], 5000u);
  EXPECT_GT(counts[3], 3000u);
  EXPECT_GT(counts[4], 1000u);
}

/// With sigma = 0 every return lies exactly on a primitive surface and its label agrees with
/// that surface's orientation (checked independently of the ray caster, via nearestSurface).
void
expectExactSurfaceHits(const Scene& scene, const Eigen::Isometry3d& pose)
{
  ScannerModel scanner;
  scanner.setRangeNoiseSigma(0.0);
  ScanSimulator simulator(scene, scanner);
  const SimulatedScan scan = simulator.simulate(pose, 5);
  Scene robot("robot");
  for (const OrientedBox& part : simulator.getRobot().parts)
    robot.addBox(part);
  const double cos_tau = std::cos(20.0 * kDeg);
  std::size_t hits = 0, label_mismatches = 0, per_label[kNumLabels] = {};
  for (const PointXYZSemantic& p : scan.labels->points) {
    if (!std::isfinite(p.x))
      continue;
    ++hits;
    ++per_label[p.label];
    const Eigen::Vector3d sensor(p.x, p.y, p.z);
    Eigen::Vector3d normal;
    if (p.label == static_cast<std::uint32_t>(SemanticLabel::Artefact)) {
      ASSERT_LT(robot.nearestSurface(sensor), 1e-4) << sensor.transpose();
      continue;
    }
    const Eigen::Vector3d world = pose * sensor;
    ASSERT_LT(scene.nearestSurface(world, &normal), 1e-4) << world.transpose();
    const SemanticLabel expected = normal.z() >= cos_tau    ? SemanticLabel::Floor
                                   : normal.z() <= -cos_tau ? SemanticLabel::Ceiling
                                                            : SemanticLabel::Object;
    if (p.label != static_cast<std::uint32_t>(expected))
      ++label_mismatches;  // only possible on edges where two faces meet
  }
  EXPECT_GT(hits, 40000u);
  EXPECT_LT(label_mismatches, hits / 500) << scene.getName();
  for (std::size_t l = 1; l < kNumLabels; ++l)
    EXPECT_GT(per_label[l], 100u) << scene.getName() << ": few " << labelName(l) << " points";
}

TEST(ScanSimulator, NoiseFreeHitsLieOnPrimitiveSurfaces)
{
  expectExactSurfaceHits(Scene::corridor(), makePose(9.3, 0.4, 0.51, 0.7, 2.0 * kDeg, 1.0 * kDeg));
  expectExactSurfaceHits(Scene::corridor(), makePose(10.0, 3.5, 0.5, -0.3));  // in the lab
  expectExactSurfaceHits(Scene::arena(), makePose(7.0, 4.0, 0.49, 2.0, -1.0 * kDeg, 3.0 * kDeg));
}

TEST(ScanSimulator, CorridorFloorAndCeilingHeights)
{
  // In the corridor nearly all floor points lie at z = 0 (the rest: box and bench tops) and
  // the ceiling points at z = 2.6 or on the lamps' undersides at z = 2.2 (the rest: bench seat
  // and radiator undersides).
  ScanSimulator simulator;
  const Eigen::Isometry3d pose = makePose(3.0, 0.0, 0.5, 0.0);
  const SimulatedScan scan = simulator.simulate(pose, 2);
  const double bound = 0.18;  // 6 sigma
  std::size_t floor_total = 0, floor_at_zero = 0, ceiling_total = 0, ceiling_at_top = 0,
              ceiling_at_lamps = 0;
  for (const PointXYZSemantic& p : scan.labels->points) {
    if (!std::isfinite(p.x))
      continue;
    const double z = (pose * Eigen::Vector3d(p.x, p.y, p.z)).z();
    if (p.label == 1) {
      ++floor_total;
      floor_at_zero += std::abs(z) < bound ? 1 : 0;
    }
    if (p.label == 3) {
      ++ceiling_total;
      ceiling_at_top += std::abs(z - 2.6) < bound ? 1 : 0;
      ceiling_at_lamps += std::abs(z - 2.2) < bound ? 1 : 0;
    }
  }
  ASSERT_GT(floor_total, 1000u);
  ASSERT_GT(ceiling_total, 1000u);
  EXPECT_GT(floor_at_zero, 0.95 * floor_total);
  EXPECT_GT(ceiling_at_top, 0.6 * ceiling_total);
  EXPECT_GT(ceiling_at_lamps, 0.05 * ceiling_total);
  EXPECT_GT(ceiling_at_top + ceiling_at_lamps, 0.95 * ceiling_total);
}

// ------------------------------------------------------------------------------------ poses

void
expectSanePath(const std::string& scene_name, int num_scans)
{
  ScanSimulator simulator(Scene::byName(scene_name), ScannerModel());
  const auto path = simulator.groundTruthPath(num_scans, 3);
  const auto odometry = simulator.odometryFromPath(path, 3);
  ASSERT_EQ(path.size(), static_cast<std::size_t>(num_scans));
  ASSERT_EQ(odometry.size(), path.size());
  EXPECT_TRUE(odometry[0].matrix() == path[0].matrix());
  const RoutePerturbation& jitter = simulator.getRoutePerturbation();
  const OdometryNoise& noise = simulator.getOdometryNoise();
  double max_drift = 0.0, max_turn = 0.0, max_yaw_error = 0.0, max_translation_error = 0.0;
  for (int k = 0; k < num_scans; ++k) {
    const Eigen::Isometry3d& pose = path[k];
    EXPECT_TRUE(simulator.isInFreeSpace(pose)) << scene_name << " stop " << k;
    EXPECT_GT(simulator.getScene().nearestSurface(pose.translation()), 0.2)
        << scene_name << " stop " << k << " too close to an obstacle";
    EXPECT_NEAR(pose.translation().z(), 0.5, jitter.max_height_offset + 1e-12);
    const Eigen::Vector3d up = pose.linear().col(2);
    EXPECT_LE(std::acos(std::min(1.0, up.z())), std::sqrt(2.0) * jitter.max_tilt_deg * kDeg + 1e-9);
    max_drift = std::max(max_drift, (odometry[k].translation() - pose.translation()).norm());
    if (k == 0)
      continue;
    const Eigen::Isometry3d truth = path[k - 1].inverse() * path[k];
    const Eigen::Isometry3d odo = odometry[k - 1].inverse() * odometry[k];
    const double step = truth.translation().norm();
    EXPECT_GT(step, 0.4) << scene_name << " stop " << k;
    EXPECT_LT(step, 1.5) << scene_name << " stop " << k;
    max_turn = std::max(max_turn, std::abs(yawOf(truth.linear())));
    const Eigen::Isometry3d error = truth.inverse() * odo;
    const double translation_error = (odo.translation() - truth.translation()).norm();
    EXPECT_LE(translation_error, noise.max_translation_error + 1e-9);
    EXPECT_LE(std::abs(yawOf(error.linear())), noise.max_yaw_error_deg * kDeg + 1e-9);
    const double pitch = std::asin(-error.linear()(2, 0));
    const double roll = std::atan2(error.linear()(2, 1), error.linear()(2, 2));
    EXPECT_LE(std::abs(pitch), noise.max_tilt_error_deg * kDeg + 1e-9);
    EXPECT_LE(std::abs(roll), noise.max_tilt_error_deg * kDeg + 1e-9);
    max_yaw_error = std::max(max_yaw_error, std::abs(yawOf(error.linear())));
    max_translation_error = std::max(max_translation_error, translation_error);
  }
  EXPECT_GT(max_drift, 0.1) << scene_name << ": odometry should drift";
  EXPECT_GT(max_turn, 45.0 * kDeg) << scene_name << ": the route should turn";
  EXPECT_GT(max_yaw_error, 1.0 * kDeg);
  EXPECT_GT(max_translation_error, 0.05);
}

TEST(ScanSimulator, PathsAreInFreeSpaceAndOdometryDriftsWithinBounds)
{
  expectSanePath("corridor", 80);  // beyond the 39 m route: drives back
  expectSanePath("arena", 70);     // more than two laps of the 32 m loop
}

TEST(ScanSimulator, PathArgumentsAndFreeSpace)
{
  const ScanSimulator simulator;
  EXPECT_THROW(simulator.groundTruthPath(0, 1), InputError);
  EXPECT_THROW(simulator.simulateSequence(-3, 1), InputError);
  EXPECT_FALSE(simulator.isInFreeSpace(makePose(8.4, -0.8, 0.5, 0.0)));  // inside the cabinet
  EXPECT_TRUE(simulator.isInFreeSpace(makePose(0.0, 0.0, 0.5, 0.0)));
  EXPECT_FALSE(simulator.isInFreeSpace(makePose(0.0, 0.0, 0.3, 0.0)));   // body in the floor
  Scene no_route("empty");
  ScanSimulator lost(no_route, ScannerModel());
  EXPECT_THROW(lost.groundTruthPath(2, 1), InputError);
}

// ------------------------------------------------------------------------------ end to end

TEST(SimulateApp, WritesAReadableSequence)
{
  const std::string app = PCL_SEMANTIC_BIN_DIR "/pcl_semantic_simulate";
  if (!fs::exists(app))
    GTEST_SKIP() << app << " not built";
  TempDir dir("e2e");
  const fs::path out = dir.path / "nested" / "seq";  // created with its parent
  ASSERT_EQ(runCommand(app + " " + out.string() + " --scene arena --scans 3 --seed 5 > /dev/null"), 0);
  const ScanSequence seq = readSequenceDirectory(out.string());
  ASSERT_EQ(seq.indices, (std::vector<int>{0, 1, 2}));
  ASSERT_EQ(seq.odometry.size(), 3u);
  ASSERT_EQ(seq.groundtruth.size(), 3u);
  EXPECT_TRUE(seq.odometry[0].isApprox(seq.groundtruth[0], 1e-9));
  EXPECT_FALSE(seq.odometry[2].isApprox(seq.groundtruth[2], 1e-6));

  // The written files match the library's simulation of the same stops.
  ScanSimulator simulator(Scene::arena(), ScannerModel());
  const auto scans = simulator.simulateSequence(3, 5);
  for (int k = 0; k < 3; ++k) {
    const auto cloud = loadScan(seq.scan_files[k]);
    const auto labels = loadLabelledScan((out / labelFileName(k)).string());
    ASSERT_EQ(cloud->width, 240u);
    ASSERT_EQ(cloud->height, 181u);
    ASSERT_EQ(labels->width, 240u);
    ASSERT_EQ(labels->height, 181u);
    EXPECT_TRUE(seq.groundtruth[k].isApprox(scans[k].groundtruth_pose, 1e-6));
    for (std::size_t n = 0; n < cloud->size(); n += 97) {
      const auto& p = cloud->points[n];
      const auto& expected = scans[k].cloud->points[n];
      if (isNan(expected)) {
        EXPECT_TRUE(isNan(p));
        continue;
      }
      EXPECT_EQ(p.x, expected.x);
      EXPECT_EQ(labels->points[n].x, p.x);
      EXPECT_EQ(labels->points[n].label, scans[k].labels->points[n].label);
    }
  }

  // Same seed, same bytes; another seed, other bytes.
  const fs::path again = dir.path / "again";
  const fs::path other = dir.path / "other";
  ASSERT_EQ(runCommand(app + " " + again.string() + " --scene arena --scans 3 --seed 5 > /dev/null"), 0);
  ASSERT_EQ(runCommand(app + " " + other.string() + " --scene arena --scans 3 --seed 6 > /dev/null"), 0);
  EXPECT_EQ(readWholeFile((out / "scan002.pcd").string()), readWholeFile((again / "scan002.pcd").string()));
  EXPECT_EQ(readWholeFile((out / "groundtruth.txt").string()),
            readWholeFile((again / "groundtruth.txt").string()));
  EXPECT_NE(readWholeFile((out / "scan002.pcd").string()), readWholeFile((other / "scan002.pcd").string()));

  // Multi-beam with a custom column count and noise.
  const fs::path multibeam = dir.path / "multibeam";
  ASSERT_EQ(runCommand(app + " " + multibeam.string() +
                       " --multibeam --profiles 500 --sigma 0 --scans 1 > /dev/null"),
            0);
  const auto mb = loadScan((multibeam / "scan000.pcd").string());
  EXPECT_EQ(mb->width, 500u);
  EXPECT_EQ(mb->height, 64u);
}

TEST(SimulateApp, BadFlagsFail)
{
  const std::string app = PCL_SEMANTIC_BIN_DIR "/pcl_semantic_simulate";
  if (!fs::exists(app))
    GTEST_SKIP() << app << " not built";
  TempDir dir("flags");
  const std::string out = (dir.path / "seq").string();
  const std::string quiet = " > /dev/null 2>&1";
  EXPECT_EQ(runCommand(app + " --help" + quiet), 0);
  EXPECT_EQ(runCommand(app + quiet), 2);                              // no OUTDIR
  EXPECT_EQ(runCommand(app + " " + out + " --scans -4" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --scans 0" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --scans many" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --sigma -0.1" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --scene moon" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --robot r2d2" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --seed -1" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --points 1" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --bogus" + quiet), 2);
  EXPECT_EQ(runCommand(app + " " + out + " --scans" + quiet), 2);     // missing value
  EXPECT_FALSE(fs::exists(out)) << "a rejected command line must not create OUTDIR";
  // OUTDIR exists as a file: a run-time error.
  fs::create_directories(dir.path);
  std::ofstream(dir.path / "file") << "x";
  EXPECT_EQ(runCommand(app + " " + (dir.path / "file").string() + " --scans 1" + quiet), 1);
}

// The two robots beside Kurt3D: their scanner heights, parts inside their bounding boxes, and
// self-hits that lie on their parts only (sigma 0), in a sequence placed in free space.
TEST(RobotModel, WheeledAndCompactRobotsDifferInSizeAndScannerHeight)
{
  EXPECT_DOUBLE_EQ(RobotModel::wheeled().sensor_height, 1.20);
  EXPECT_DOUBLE_EQ(RobotModel::compact().sensor_height, 0.30);
  EXPECT_DOUBLE_EQ(RobotModel::byName("kurt3d").sensor_height, 0.50);
  EXPECT_TRUE(RobotModel::byName("none").parts.empty());
  EXPECT_THROW(RobotModel::byName("r2d2"), InputError);
  for (const std::string name : {"wheeled", "compact"}) {
    SCOPED_TRACE(name);
    const RobotModel robot = RobotModel::byName(name);
    Eigen::Vector3d lo, hi;
    robot.boundingBox(lo, hi);
    // The wheels stand on the ground: the lowest part is above it, by the ground clearance.
    EXPECT_GT(lo.z(), -robot.sensor_height);
    EXPECT_LT(lo.z(), -robot.sensor_height + 0.15);
    EXPECT_LT(hi.z(), 0.0); // all below the scanner
    ScannerModel scanner;
    scanner.setRangeNoiseSigma(0.0);
    ScanSimulator sim(Scene::byName("corridor"), scanner);
    sim.setRobot(robot);
    const auto path = sim.groundTruthPath(3, 4);
    Scene parts("robot");
    for (const OrientedBox& part : robot.parts)
      parts.addBox(part);
    std::size_t artefacts = 0;
    for (const auto& pose : path) {
      EXPECT_TRUE(sim.isInFreeSpace(pose));
      EXPECT_NEAR(pose.translation().z(), robot.sensor_height, 0.03); // corridor floor at z = 0
      const SimulatedScan scan = sim.simulate(pose, 2);
      for (const auto& p : scan.labels->points)
        if (std::isfinite(p.x) && p.label == static_cast<std::uint32_t>(SemanticLabel::Artefact)) {
          ++artefacts;
          ASSERT_LT(parts.nearestSurface(Eigen::Vector3d(p.x, p.y, p.z)), 1e-4);
        }
    }
    EXPECT_GT(artefacts, 3000u);
  }
}

// pcl_semantic_simulate --robot: the wheeled robot's scans carry its self-hits, 1.20 m up.
TEST(SimulateApp, RobotOptionPicksTheRobot)
{
  const std::string app = PCL_SEMANTIC_BIN_DIR "/pcl_semantic_simulate";
  if (!fs::exists(app))
    GTEST_SKIP() << app << " not built";
  TempDir dir("robot");
  const std::string out = (dir.path / "seq").string();
  ASSERT_EQ(runCommand(app + " " + out + " --robot wheeled --scans 1 --sigma 0 > /dev/null 2>&1"), 0);
  const auto labels = loadLabelledScan(out + "/scan000_labels.pcd");
  Eigen::Vector3d lo, hi;
  RobotModel::wheeled().boundingBox(lo, hi);
  std::size_t artefacts = 0;
  std::vector<double> floor_heights; // near the robot, where the ground's tilt matters little
  for (const auto& p : labels->points) {
    if (!std::isfinite(p.x))
      continue;
    if (p.label == static_cast<std::uint32_t>(SemanticLabel::Artefact)) {
      ++artefacts;
      EXPECT_TRUE((p.getVector3fMap().cast<double>().array() >= lo.array() - 1e-3).all() &&
                  (p.getVector3fMap().cast<double>().array() <= hi.array() + 1e-3).all());
    }
    if (p.label == static_cast<std::uint32_t>(SemanticLabel::Floor) && std::hypot(p.x, p.y) < 3.0)
      floor_heights.push_back(p.z);
  }
  EXPECT_GT(artefacts, 3000u);
  ASSERT_GT(floor_heights.size(), 500u);
  std::nth_element(floor_heights.begin(), floor_heights.begin() + floor_heights.size() / 2, floor_heights.end());
  EXPECT_NEAR(floor_heights[floor_heights.size() / 2], -1.20, 0.05); // the scanner 1.20 m up
}
