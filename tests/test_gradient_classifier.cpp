#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>

using namespace pcl_semantic;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
constexpr double kDeg = M_PI / 180.0;

// An analytic room seen by a yawing scanner at the origin: floor z = -0.5, ceiling z = 2.0,
// a cylindrical wall at r = 3. Profiles are columns, row 0 = elevation -89°, 1° steps.
// Returns the cloud and the true surface of each point.
pcl::PointCloud<pcl::PointXYZ>
makeRoom(int profiles, std::vector<SemanticLabel>& truth)
{
  const int rows = 179;
  pcl::PointCloud<pcl::PointXYZ> cloud(profiles, rows);
  truth.assign(cloud.size(), SemanticLabel::Unknown);
  for (int i = 0; i < profiles; ++i) {
    const double az = 2.0 * M_PI * i / profiles;
    for (int j = 0; j < rows; ++j) {
      const double el = (-89.0 + j) * kDeg;
      const double dr = std::cos(el), dz = std::sin(el);
      double t = 3.0 / dr;
      SemanticLabel label = SemanticLabel::Object;
      if (dz < 0 && -0.5 / dz < t) { t = -0.5 / dz; label = SemanticLabel::Floor; }
      if (dz > 0 && 2.0 / dz < t) { t = 2.0 / dz; label = SemanticLabel::Ceiling; }
      cloud.at(i, j) = pcl::PointXYZ(t * dr * std::cos(az), t * dr * std::sin(az), t * dz);
      truth[j * profiles + i] = label;
    }
  }
  return cloud;
}

double
agreement(const pcl::PointCloud<PointXYZSemantic>& out, const std::vector<SemanticLabel>& truth)
{
  std::size_t good = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    good += out[i].label == static_cast<std::uint32_t>(truth[i]);
  return double(good) / out.size();
}
} // namespace

TEST(GradientClassifier, GradientAngleCoversPaperInterval)
{
  EXPECT_NEAR(Classifier::gradientAngle(0.0, 1.0), 0.0, 1e-12);          // floor walking outwards
  EXPECT_NEAR(Classifier::gradientAngle(1.0, 0.0), M_PI / 2, 1e-12);     // wall walking up
  EXPECT_NEAR(Classifier::gradientAngle(0.0, -1.0), M_PI, 1e-12);        // ceiling walking inwards
  EXPECT_NEAR(Classifier::gradientAngle(-1.0, 0.0), -M_PI / 2, 1e-12);   // overhang, down
  EXPECT_NEAR(Classifier::gradientAngle(-1.0, -1.0), 1.25 * M_PI, 1e-12); // mapped past π
  for (double a = -3.1; a < 3.1; a += 0.05) {
    const double alpha = Classifier::gradientAngle(std::sin(a), std::cos(a));
    EXPECT_GE(alpha, -M_PI / 2);
    EXPECT_LT(alpha, 1.5 * M_PI);
  }
}

TEST(GradientClassifier, LabelThresholdsFollowThePaper)
{
  const double tau = 20 * kDeg;
  EXPECT_EQ(Classifier::labelFromGradient(19.9 * kDeg, tau), SemanticLabel::Floor);
  EXPECT_EQ(Classifier::labelFromGradient(-80 * kDeg, tau), SemanticLabel::Floor);
  EXPECT_EQ(Classifier::labelFromGradient(20 * kDeg, tau), SemanticLabel::Object);
  EXPECT_EQ(Classifier::labelFromGradient(160 * kDeg, tau), SemanticLabel::Object);
  EXPECT_EQ(Classifier::labelFromGradient(160.1 * kDeg, tau), SemanticLabel::Ceiling);
  EXPECT_EQ(Classifier::labelFromGradient(260 * kDeg, tau), SemanticLabel::Ceiling);
}

TEST(GradientClassifier, LabelsAnAnalyticRoomInBothModes)
{
  std::vector<SemanticLabel> truth;
  auto room = makeRoom(16, truth);
  for (auto mode : {Classifier::Mode::Paper, Classifier::Mode::Central}) {
    Classifier c;
    c.setInputCloud(room.makeShared());
    c.setArtefactRegionEnabled(false);
    c.setMode(mode);
    pcl::PointCloud<PointXYZSemantic> out;
    c.filter(out);
    ASSERT_EQ(out.width, room.width);
    ASSERT_EQ(out.height, room.height);
    // Only points next to the two corners may differ (the gradient straddles the corner).
    EXPECT_GT(agreement(out, truth), 0.95) << "mode " << int(mode);
    const auto& counts = c.getLabelCounts();
    EXPECT_GT(counts[1], 0u);
    EXPECT_GT(counts[2], 0u);
    EXPECT_GT(counts[3], 0u);
    // Colours follow the labels.
    const LabelColor floor_colour = labelColor(1);
    EXPECT_EQ(out.at(0, 5).label, 1u);
    EXPECT_EQ(out.at(0, 5).b, floor_colour.b);
  }
}

TEST(GradientClassifier, ReversedProfileDirectionAndRowAxisGiveTheSameLabels)
{
  std::vector<SemanticLabel> truth;
  auto room = makeRoom(8, truth);
  Classifier reference;
  reference.setInputCloud(room.makeShared());
  pcl::PointCloud<PointXYZSemantic> expected;
  reference.filter(expected);

  // Flip rows: the same scan stored top-down.
  pcl::PointCloud<pcl::PointXYZ> flipped(room.width, room.height);
  for (unsigned j = 0; j < room.height; ++j)
    for (unsigned i = 0; i < room.width; ++i)
      flipped.at(i, room.height - 1 - j) = room.at(i, j);
  Classifier down;
  down.setInputCloud(flipped.makeShared());
  down.setProfileIndexGrowsUp(false);
  pcl::PointCloud<PointXYZSemantic> out_down;
  down.filter(out_down);

  // Transpose: profiles along rows.
  pcl::PointCloud<pcl::PointXYZ> transposed(room.height, room.width);
  for (unsigned j = 0; j < room.height; ++j)
    for (unsigned i = 0; i < room.width; ++i)
      transposed.at(j, i) = room.at(i, j);
  Classifier rows;
  rows.setInputCloud(transposed.makeShared());
  rows.setProfileAxis(Classifier::ProfileAxis::Rows);
  pcl::PointCloud<PointXYZSemantic> out_rows;
  rows.filter(out_rows);

  for (unsigned j = 0; j < room.height; ++j)
    for (unsigned i = 0; i < room.width; ++i) {
      ASSERT_EQ(out_down.at(i, room.height - 1 - j).label, expected.at(i, j).label);
      ASSERT_EQ(out_rows.at(j, i).label, expected.at(i, j).label);
    }

  // Without telling the classifier, the flipped scan swaps floor and ceiling: the flag matters.
  Classifier wrong;
  wrong.setInputCloud(flipped.makeShared());
  pcl::PointCloud<PointXYZSemantic> out_wrong;
  wrong.filter(out_wrong);
  EXPECT_EQ(expected.at(0, 45).label, 1u);
  EXPECT_EQ(out_wrong.at(0, room.height - 1 - 45).label, 3u);
}

TEST(GradientClassifier, NaNPointsStayInPlaceWithLabelUnknown)
{
  std::vector<SemanticLabel> truth;
  auto room = makeRoom(4, truth);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  room.at(1, 40) = pcl::PointXYZ(nan, nan, nan);
  room.at(1, 41) = pcl::PointXYZ(nan, nan, nan);
  room.is_dense = false;
  Classifier c;
  c.setInputCloud(room.makeShared());
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  EXPECT_FALSE(out.is_dense);
  EXPECT_TRUE(std::isnan(out.at(1, 40).x));
  EXPECT_EQ(out.at(1, 40).label, 0u);
  // Neighbours of the gap still get their labels (gap widens the jump allowance).
  EXPECT_EQ(out.at(1, 42).label, static_cast<std::uint32_t>(truth[42 * 4 + 1]));
}

TEST(GradientClassifier, JumpEdgeKeepsTheGradientInsideOneSegment)
{
  // One profile: a floor at z = -0.5 out to r = 2, then a wall far away at r = 6 (a jump).
  // Without the segmentation the first wall point would pair with the last floor point and get
  // a floor-like slope; with it the wall point pairs with the wall point above it.
  const int rows = 60;
  pcl::PointCloud<pcl::PointXYZ> cloud(2, rows);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < rows; ++j) {
      const double el = (-60.0 + 2.0 * j) * kDeg;
      const double dr = std::cos(el), dz = std::sin(el);
      const double t_floor = dz < 0 ? -0.5 / dz : 1e9;
      const double t = (t_floor * dr < 2.0) ? t_floor : 6.0 / dr;
      cloud.at(i, j) = pcl::PointXYZ(t * dr, i * 0.01f, t * dz);
    }
  int first_wall = -1;
  for (int j = 0; j < rows && first_wall < 0; ++j)
    if (std::hypot(cloud.at(0, j).x, cloud.at(0, j).y) > 5.9)
      first_wall = j;
  ASSERT_GT(first_wall, 0);
  for (bool segmentation : {true, false}) {
    Classifier c;
    c.setInputCloud(cloud.makeShared());
    c.setMode(Classifier::Mode::Paper);
    if (!segmentation)
      c.setJumpEdgeThreshold(1e6, 0.0);
    pcl::PointCloud<PointXYZSemantic> out;
    c.filter(out);
    if (segmentation)
      EXPECT_EQ(out.at(0, first_wall).label, 2u);
    else
      EXPECT_NE(out.at(0, first_wall).label, 2u);
  }
}

TEST(GradientClassifier, ArtefactRegionLabelsTheRobotAndCanBeSwitchedOff)
{
  std::vector<SemanticLabel> truth;
  auto room = makeRoom(4, truth);
  room.at(2, 10) = pcl::PointXYZ(0.1f, 0.1f, -0.3f); // a hit on the robot body
  Classifier c;
  c.setInputCloud(room.makeShared());
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  // Default: no robot is assumed, so nothing is an artefact.
  EXPECT_TRUE(c.getArtefactRegion().empty());
  EXPECT_EQ(c.getLabelCounts()[4], 0u);
  // A robot box around the hit.
  c.setRobotBox({-0.2f, -0.2f, -0.4f}, {0.2f, 0.2f, -0.2f});
  c.filter(out);
  EXPECT_EQ(out.at(2, 10).label, 4u);
  EXPECT_EQ(out.at(2, 10).g, 255);
  EXPECT_EQ(c.getLabelCounts()[4], 1u); // the floor 0.5 m down is outside the box
  c.setArtefactRegionEnabled(false);
  c.filter(out);
  EXPECT_NE(out.at(2, 10).label, 4u);
  // The cylinder setter of before still works, beside the box.
  Classifier cylinder;
  cylinder.setArtefactRegion(0.40, -1.0, 0.20);
  EXPECT_DOUBLE_EQ(cylinder.getArtefactRadius(), 0.40);
  cylinder.setInputCloud(room.makeShared());
  cylinder.filter(out);
  EXPECT_EQ(out.at(2, 10).label, 4u);
}

TEST(GradientClassifier, BadInputGetsClearErrors)
{
  Classifier c;
  pcl::PointCloud<PointXYZSemantic> out;
  EXPECT_THROW(c.filter(out), InputError); // no input
  c.setInputCloud(pcl::PointCloud<pcl::PointXYZ>().makeShared());
  EXPECT_THROW(c.filter(out), InputError); // empty
  std::vector<SemanticLabel> truth;
  c.setInputCloud(makeRoom(4, truth).makeShared());
  c.setIndices(pcl::IndicesPtr(new pcl::Indices{0, 1, 100000}));
  try {
    c.filter(out);
    FAIL() << "an index outside the cloud accepted";
  }
  catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("100000"), std::string::npos);
  }
  EXPECT_THROW(c.setUpAxis(Eigen::Vector3f::Zero()), InputError);
  EXPECT_THROW(c.setKSearch(1), InputError);
  EXPECT_THROW(c.setRadiusSearch(-1.0), InputError);
  EXPECT_THROW(c.setTau(0.0), InputError);
  EXPECT_THROW(c.setTau(M_PI / 2), InputError);
  EXPECT_THROW(c.setSigma(-0.01), InputError);
  EXPECT_THROW(c.setMinDistance(std::nan("")), InputError);
  EXPECT_THROW(c.setArtefactRegion(0.3, 1.0, -1.0), InputError);
  EXPECT_THROW(c.setJumpEdgeThreshold(-1.0, 0.1), InputError);
}

TEST(GradientClassifier, SetIndicesLabelsOnlyTheIndexedPointsOfAnOrganizedScan)
{
  std::vector<SemanticLabel> truth;
  auto room = makeRoom(8, truth);
  // Every third column and the rows above 30 are left out; they must stay unknown and take no
  // part, so the labels equal those of a copy in which they are NaN.
  pcl::IndicesPtr indices(new pcl::Indices);
  auto masked = room;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (unsigned j = 0; j < room.height; ++j)
    for (unsigned i = 0; i < room.width; ++i) {
      if (i % 3 != 0 && j <= 30 + i)
        indices->push_back(static_cast<int>(j * room.width + i));
      else
        masked.at(i, j) = pcl::PointXYZ(nan, nan, nan);
    }
  Classifier c;
  c.setInputCloud(room.makeShared());
  c.setIndices(indices);
  pcl::PointCloud<PointXYZSemantic> out, expected;
  c.filter(out);
  Classifier reference;
  reference.setInputCloud(masked.makeShared());
  reference.filter(expected);
  ASSERT_EQ(out.size(), room.size());
  EXPECT_EQ(c.getMethod(), Classifier::Method::Profiles);
  std::size_t labelled = 0;
  for (std::size_t k = 0; k < out.size(); ++k) {
    ASSERT_EQ(out[k].label, expected[k].label) << k;
    ASSERT_FLOAT_EQ(out[k].x, room[k].x); // left-out points are copied, not dropped
    labelled += out[k].label != 0;
  }
  EXPECT_GT(labelled, indices->size() / 2);
  std::size_t counted = 0;
  for (const auto n : c.getLabelCounts())
    counted += n;
  EXPECT_EQ(counted, indices->size()); // counts cover the indices only
}

TEST(GradientClassifier, AnotherUpAxisAndSensorOriginGiveTheSameLabelsOnAMovedScan)
{
  std::vector<SemanticLabel> truth;
  const auto room = makeRoom(8, truth);
  Classifier reference;
  reference.setInputCloud(room.makeShared());
  pcl::PointCloud<PointXYZSemantic> expected;
  reference.filter(expected);
  // The same scan in a frame with y up (z → y), moved by t: pass the axis and the sensor.
  const Eigen::Matrix3f rotation = Eigen::AngleAxisf(-M_PI / 2, Eigen::Vector3f::UnitX()).toRotationMatrix();
  const Eigen::Vector3f t(2.0f, -1.0f, 0.5f);
  auto moved = room;
  for (auto& p : moved)
    if (std::isfinite(p.x))
      p.getVector3fMap() = rotation * p.getVector3fMap() + t;
  Classifier c;
  c.setInputCloud(moved.makeShared());
  c.setUpAxis(rotation * Eigen::Vector3f::UnitZ());
  c.setSensorOrigin(t);
  pcl::PointCloud<PointXYZSemantic> out;
  c.filter(out);
  std::size_t same = 0;
  for (std::size_t k = 0; k < out.size(); ++k)
    same += out[k].label == expected[k].label;
  EXPECT_GT(double(same) / out.size(), 0.995);
  // The cloud's own sensor_origin_ serves as well.
  moved.sensor_origin_ = Eigen::Vector4f(t.x(), t.y(), t.z(), 0.0f);
  Classifier from_viewpoint;
  from_viewpoint.setInputCloud(moved.makeShared());
  from_viewpoint.setUpAxis(Eigen::Vector3f::UnitY());
  from_viewpoint.filter(out);
  same = 0;
  for (std::size_t k = 0; k < out.size(); ++k)
    same += out[k].label == expected[k].label;
  EXPECT_GT(double(same) / out.size(), 0.995);
}

#include <pcl_semantic/simulation/scan_simulator.h>

namespace
{
// Agreement with the simulator's ground truth on valid, non-artefact points.
double
simulatedAgreement(const std::string& scene, double sigma, Classifier::Mode mode)
{
  ScannerModel scanner;
  scanner.setRangeNoiseSigma(sigma);
  ScanSimulator sim(Scene::byName(scene), scanner);
  std::size_t good = 0, total = 0;
  for (const auto& s : sim.simulateSequence(3, 7)) {
    Classifier c;
    c.setMode(mode);
    c.setInputCloud(s.cloud);
    pcl::PointCloud<PointXYZSemantic> out;
    c.filter(out);
    for (std::size_t i = 0; i < out.size(); ++i) {
      const std::uint32_t truth = (*s.labels)[i].label;
      if (truth == 0 || truth == 4 || !std::isfinite(out[i].x))
        continue;
      ++total;
      good += out[i].label == truth;
    }
  }
  return double(good) / total;
}
} // namespace

TEST(GradientClassifier, DefaultModeAgreesWithGroundTruthOn97PercentAtSigma30mm)
{
  for (const std::string scene : {"corridor", "arena"}) {
    const double central = simulatedAgreement(scene, 0.03, Classifier::Mode::Central);
    const double paper = simulatedAgreement(scene, 0.03, Classifier::Mode::Paper);
    EXPECT_GE(central, 0.97) << scene;
    EXPECT_GT(central, paper + 0.05) << scene; // the paper's Fig. 2a noise problem, fixed
    EXPECT_GE(simulatedAgreement(scene, 0.0, Classifier::Mode::Paper), 0.97) << scene;
  }
}
