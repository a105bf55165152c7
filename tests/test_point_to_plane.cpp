// The point-to-plane metric: the target's normals from labels and local geometry, the robust
// Gauss–Newton estimator, and SemanticIterativeClosestPoint with it against ground truth and
// against PCL's own point-to-plane ICP on the same simulated pairs.
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/registration/label_aware_normals.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/registration/detail/back_face.h>
#include <pcl_semantic/registration/point_to_plane_estimation.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <pcl/common/transforms.h>
#include <pcl/features/normal_3d_omp.h>
#include <Eigen/Eigenvalues>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_svd.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <unordered_map>

using namespace pcl_semantic;
using Cloud = pcl::PointCloud<PointXYZSemantic>;
using Normals = LabelAwareNormals<PointXYZSemantic>;
using Estimation = PointToPlaneEstimation<PointXYZSemantic, float>;
using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;

namespace
{
constexpr std::uint32_t kFloor = static_cast<std::uint32_t>(SemanticLabel::Floor);
constexpr std::uint32_t kObject = static_cast<std::uint32_t>(SemanticLabel::Object);

/// `n` points on the patch origin + u·a + v·b, u, v in [0, 1), offset along `normal` by
/// Gaussian noise `sigma`.
void
addPlane(Cloud& cloud, const Eigen::Vector3f& origin, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
         int n, float sigma, std::uint32_t label, std::mt19937& rng)
{
  std::uniform_real_distribution<float> uniform(0.f, 1.f);
  std::normal_distribution<float> noise(0.f, sigma);
  const Eigen::Vector3f normal = a.cross(b).normalized();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f p = origin + uniform(rng) * a + uniform(rng) * b + (sigma > 0 ? noise(rng) : 0.f) * normal;
    cloud.push_back(PointXYZSemantic(p.x(), p.y(), p.z(), label));
  }
}

/// A 6 × 4 × 2.5 m room: floor, ceiling, four walls; enough planes of every direction to fix
/// all six degrees of freedom.
Cloud::Ptr
room(int per_plane, float sigma, std::uint32_t seed = 1)
{
  std::mt19937 rng(seed);
  Cloud::Ptr c(new Cloud);
  const auto ceiling = static_cast<std::uint32_t>(SemanticLabel::Ceiling);
  addPlane(*c, {-3, -2, 0}, {6, 0, 0}, {0, 4, 0}, per_plane, sigma, kFloor, rng);
  addPlane(*c, {-3, -2, 2.5f}, {0, 4, 0}, {6, 0, 0}, per_plane, sigma, ceiling, rng);
  addPlane(*c, {-3, -2, 0}, {0, 4, 0}, {0, 0, 2.5f}, per_plane, sigma, kObject, rng);
  addPlane(*c, {3, -2, 0}, {0, 0, 2.5f}, {0, 4, 0}, per_plane, sigma, kObject, rng);
  addPlane(*c, {-3, -2, 0}, {0, 0, 2.5f}, {6, 0, 0}, per_plane, sigma, kObject, rng);
  addPlane(*c, {-3, 2, 0}, {6, 0, 0}, {0, 0, 2.5f}, per_plane, sigma, kObject, rng);
  // A pillar, so that rotation about z is not only fixed by the room's corners.
  addPlane(*c, {0.5f, 0.3f, 0}, {0.6f, 0.4f, 0}, {0, 0, 2.5f}, per_plane / 4, sigma, kObject, rng);
  return c;
}

Eigen::Matrix4f
motion(float x, float y, float z, float yaw_deg, float roll_deg = 0.f)
{
  Eigen::Affine3f t = Eigen::Affine3f::Identity();
  t.translation() = Eigen::Vector3f(x, y, z);
  t.linear() = (Eigen::AngleAxisf(yaw_deg * float(M_PI) / 180.f, Eigen::Vector3f::UnitZ()) *
                Eigen::AngleAxisf(roll_deg * float(M_PI) / 180.f, Eigen::Vector3f::UnitX())).toRotationMatrix();
  return t.matrix();
}

/// Length of a transform's translation.
double
shift(const Eigen::Matrix4f& m)
{
  return m.topRightCorner<3, 1>().norm();
}

double
translationError(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b)
{
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}
} // namespace

TEST(LabelAwareNormals, FitsPlanesAndWeighsThemByFlatness)
{
  const Cloud::Ptr cloud = room(4000, 0.005f);
  const std::vector<SurfaceNormal> normals = Normals().compute(*cloud);
  ASSERT_EQ(normals.size(), cloud->size());
  // Floor (first 4000) and the wall at x = -3 (points 8000..11999).
  int floor_good = 0, wall_good = 0;
  for (int i = 0; i < 4000; ++i)
    floor_good += std::abs(normals[i].normal.z()) > 0.99f && normals[i].weight > 0.8f;
  for (int i = 8000; i < 12000; ++i)
    wall_good += std::abs(normals[i].normal.x()) > 0.99f && normals[i].weight > 0.8f;
  // Patches in the room's corners hold two walls (both objects): no plane there, by design.
  EXPECT_GT(floor_good, 3900);
  EXPECT_GT(wall_good, 3600);
}

TEST(LabelAwareNormals, BinsPerLabelSoAWallFootStaysAWall)
{
  // Floor and wall meet along x = 0; a label-blind patch there would mix both.
  std::mt19937 rng(3);
  Cloud cloud;
  addPlane(cloud, {-1, -1, 0}, {1, 0, 0}, {0, 2, 0}, 3000, 0.f, kFloor, rng);
  addPlane(cloud, {0, -1, 0}, {0, 2, 0}, {0, 0, 1}, 3000, 0.f, kObject, rng);
  const auto normals = Normals().compute(cloud);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float along = i < 3000 ? std::abs(normals[i].normal.z()) : std::abs(normals[i].normal.x());
    ASSERT_GT(along, 0.999f) << "point " << i;
    ASSERT_GT(normals[i].weight, 0.9f) << "point " << i;
  }
}

TEST(LabelAwareNormals, FallsBackToTheLabelOrToNoPlane)
{
  Cloud cloud;
  // Sparse floor: 2 points per 1 m patch at most, no fit at any level -> the up axis.
  for (int i = 0; i < 5; ++i)
    cloud.push_back(PointXYZSemantic(3.f * i, 0.f, -1.f, kFloor));
  // An object line (one ring of a lidar): no plane -> weight 0.
  for (int i = 0; i < 50; ++i)
    cloud.push_back(PointXYZSemantic(10.f + 0.004f * i, 5.f, 0.5f, kObject));
  // A floor patch that leans like a wall (a kerb labelled floor): not taken, up axis instead.
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      cloud.push_back(PointXYZSemantic(20.f, 20.f + 0.02f * i, 0.02f * j, kFloor));
  PointXYZSemantic nan_point(0, 0, 0, kObject);
  nan_point.x = std::numeric_limits<float>::quiet_NaN();
  cloud.push_back(nan_point);
  cloud.push_back(PointXYZSemantic(30.f, 0.f, 0.f, static_cast<std::uint32_t>(SemanticLabel::Artefact)));
  const auto normals = Normals().compute(cloud);
  const float fallback = Normals::Options().horizontal_fallback_weight;
  for (int i = 0; i < 5; ++i) {
    EXPECT_FLOAT_EQ(normals[i].normal.z(), 1.f);
    EXPECT_FLOAT_EQ(normals[i].weight, fallback);
  }
  for (int i = 5; i < 55; ++i)
    EXPECT_EQ(normals[i].weight, 0.f) << i;
  for (int i = 55; i < 155; ++i) {
    EXPECT_FLOAT_EQ(normals[i].normal.z(), 1.f) << i;
    EXPECT_FLOAT_EQ(normals[i].weight, fallback) << i;
  }
  EXPECT_EQ(normals[155].weight, 0.f);
  EXPECT_EQ(normals[156].weight, 0.f);
}

TEST(LabelAwareNormals, RejectsBadOptions)
{
  Normals normals;
  Normals::Options o;
  o.voxel_size = 0;
  EXPECT_THROW(normals.setOptions(o), InputError);
  o = Normals::Options();
  o.min_points = 2;
  EXPECT_THROW(normals.setOptions(o), InputError);
  o = Normals::Options();
  o.min_planarity = 1.5;
  EXPECT_THROW(normals.setOptions(o), InputError);
  EXPECT_NO_THROW(normals.setOptions(Normals::Options()));
}

TEST(PointToPlaneEstimation, GaussNewtonReachesTheTruthFromKnownPairs)
{
  const Cloud::Ptr target = room(1500, 0.f);
  const Eigen::Matrix4f truth = motion(0.3f, -0.2f, 0.05f, 8.f, 2.f);
  Cloud::Ptr source(new Cloud);
  pcl::transformPointCloud(*target, *source, Eigen::Matrix4f(truth.inverse())); // truth · source = target
  const auto normals = Normals().compute(*target);
  pcl::Correspondences pairs;
  for (std::size_t i = 0; i < target->size(); ++i)
    pairs.emplace_back(int(i), int(i), 0.f);
  Estimation estimation;
  Eigen::Matrix4f estimate = Eigen::Matrix4f::Identity();
  for (int step = 0; step < 6; ++step) {
    Eigen::Matrix4f next;
    estimation.estimate(*source, *target, normals, pairs, estimate, 10.0, next);
    estimate = next;
  }
  EXPECT_LT(translationError(estimate, truth), 1e-4);
  // ‖ΔR‖ ≈ √2 · angle: 1e-5 is 0.0004°, near float's resolution of the matrix entries.
  EXPECT_LT((estimate.topLeftCorner<3, 3>() - truth.topLeftCorner<3, 3>()).norm(), 1e-5);
}

TEST(PointToPlaneEstimation, PartnersElsewhereOnTheSamePlaneDoNotMoveTheTruth)
{
  // Differently sampled scans: each partner is another point of the same surface, 3 cm away
  // along it (a sampling grid out of phase). Point to point pulls towards the partners; point
  // to plane stays at the truth, up to the small pull ε and the corners' patches allow.
  const Cloud::Ptr target = room(1500, 0.f);
  Cloud::Ptr source(new Cloud(*target));
  for (std::size_t i = 0; i < source->size(); ++i) {
    const bool horizontal = (*source)[i].label != kObject;
    (horizontal ? (*source)[i].x : (*source)[i].z) += 0.03f; // along the floor / up the wall
  }
  const auto normals = Normals().compute(*target);
  pcl::Correspondences pairs;
  for (std::size_t i = 0; i < target->size(); ++i)
    pairs.emplace_back(int(i), int(i), 0.f);
  Eigen::Matrix4f updated;
  Estimation().estimate(*source, *target, normals, pairs, Eigen::Matrix4f::Identity(), 0.25, updated);
  Eigen::Matrix4f point_to_point;
  pcl::registration::TransformationEstimationSVD<PointXYZSemantic, PointXYZSemantic> svd;
  svd.estimateRigidTransformation(*source, *target, pairs, point_to_point);
  EXPECT_GT(shift(point_to_point), 0.02);
  EXPECT_LT(shift(updated), 0.2 * shift(point_to_point));
}

TEST(PointToPlaneEstimation, TheKernelKeepsOutliersFromPulling)
{
  const Cloud::Ptr target = room(1500, 0.f);
  Cloud::Ptr source(new Cloud(*target));
  // 5 % of the partners 0.2 m off their plane (occlusion edges, clutter).
  for (std::size_t i = 0; i < source->size(); i += 20)
    (*source)[i].z += 0.2f;
  const auto normals = Normals().compute(*target);
  pcl::Correspondences pairs;
  for (std::size_t i = 0; i < target->size(); ++i)
    pairs.emplace_back(int(i), int(i), 0.f);
  Estimation::Options least_squares;
  least_squares.kernel_ratio = 0.0;
  Eigen::Matrix4f robust, plain;
  Estimation().estimate(*source, *target, normals, pairs, Eigen::Matrix4f::Identity(), 0.25, robust);
  Estimation(least_squares).estimate(*source, *target, normals, pairs, Eigen::Matrix4f::Identity(), 0.25, plain);
  EXPECT_GT(shift(plain), 0.004);
  EXPECT_LT(shift(robust), 0.25 * shift(plain));
}

namespace
{
/// The room with a partition 0.1 m thick at x = 1.5 .. 1.6: the target holds the face its
/// sensor (at the origin) sees, the source the other face, seen from (2.5, -1, 1); every
/// source point is paired with the target point at the same place (the partition's with the
/// other face's, 0.1 m away along its normal), and the truth is the identity.
struct ThinWallPair
{
  Cloud::Ptr source, target;
  pcl::Correspondences pairs;
};

ThinWallPair
thinWallPair()
{
  ThinWallPair p;
  p.target = room(1500, 0.f);
  p.source.reset(new Cloud(*p.target));
  std::mt19937 target_rng(7), source_rng(7); // the same (u, v) on both faces
  addPlane(*p.target, {1.5f, -2, 0}, {0, 2, 0}, {0, 0, 2.5f}, 1500, 0.f, kObject, target_rng);
  addPlane(*p.source, {1.6f, -2, 0}, {0, 2, 0}, {0, 0, 2.5f}, 1500, 0.f, kObject, source_rng);
  p.source->sensor_origin_ = Eigen::Vector4f(2.5f, -1.f, 1.f, 0.f);
  for (std::size_t i = 0; i < p.target->size(); ++i)
    p.pairs.emplace_back(int(i), int(i), 0.f);
  return p;
}
/// One estimate() from the identity at d_max 0.5 m (the kernel, d_max / 4, still gives the
/// other face a weight of 0.37), with or without the back-face fade.
Eigen::Matrix4f
estimateFromIdentity(const ThinWallPair& p, const std::vector<SurfaceNormal>& normals, bool reject_back_faces)
{
  Estimation::Options options;
  options.reject_back_faces = reject_back_faces;
  Eigen::Matrix4f updated;
  Estimation(options).estimate(*p.source, *p.target, normals, p.pairs, Eigen::Matrix4f::Identity(), 0.5, updated);
  return updated;
}
} // namespace

TEST(PointToPlaneEstimation, LeavesOutThePartnersOnTheFaceTheSourceSensorCannotSee)
{
  const ThinWallPair p = thinWallPair();
  const auto normals = Normals().compute(*p.target);
  Eigen::Matrix4f culled = estimateFromIdentity(p, normals, true);
  const Eigen::Matrix4f pulled = estimateFromIdentity(p, normals, false);
  EXPECT_GT(shift(pulled), 0.003); // pulled towards the face the target saw
  // What is left: the few partition points whose patch reaches round the wall corner.
  EXPECT_LT(shift(culled), 0.1 * shift(pulled));
  // The same source sensor on the target's side sees the target's face: nothing left out.
  ThinWallPair same_side = thinWallPair();
  same_side.source->sensor_origin_ = Eigen::Vector4f(-1.f, 0.f, 1.f, 0.f);
  culled = estimateFromIdentity(same_side, normals, true);
  EXPECT_LT(translationError(culled, pulled), 0.02 * shift(pulled));
}

TEST(PointToPlaneEstimation, ViewpointsThatCannotBeTheSensorsLeaveNoPairOut)
{
  // A source viewpoint outside the room, behind three of its walls (clouds in a map frame
  // without a VIEWPOINT): more than a quarter of the plane pairs would be back faces.
  ThinWallPair p = thinWallPair();
  p.source->sensor_origin_ = Eigen::Vector4f(10.f, 10.f, 10.f, 0.f);
  const auto normals = Normals().compute(*p.target);
  EXPECT_EQ(estimateFromIdentity(p, normals, true), estimateFromIdentity(p, normals, false));
  Estimation::Options bad;
  bad.max_back_face_share = 1.5;
  EXPECT_THROW(Estimation().setOptions(bad), InputError);
  bad = Estimation::Options();
  bad.back_face_tolerance = -0.1;
  EXPECT_THROW(Estimation().setOptions(bad), InputError);
}

TEST(BackFace, SeesSameFaceOnlyFromTheMeasuringSide)
{
  const Eigen::Vector3d point(1, 0, 0), normal(-1, 0, 0), target_sensor(0, 0, 0);
  EXPECT_TRUE(seesSameFace<double>(point, normal, target_sensor, {0.5, 3, 0}, 0.1));
  EXPECT_TRUE(seesSameFace<double>(point, -normal, target_sensor, {0.5, 3, 0}, 0.1)); // either sign
  EXPECT_TRUE(seesSameFace<double>(point, normal, target_sensor, {1.05, 3, 0}, 0.1)); // grazing
  EXPECT_FALSE(seesSameFace<double>(point, normal, target_sensor, {1.2, 0, 0}, 0.1));
  EXPECT_FALSE(seesSameFace<double>(point, -normal, target_sensor, {1.2, 0, 0}, 0.1));
  // The weight fades from 1 in the plane to 0 one tolerance behind it.
  EXPECT_DOUBLE_EQ(sameFaceWeight<double>(point, normal, target_sensor, {0.5, 3, 0}, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(sameFaceWeight<double>(point, normal, target_sensor, {1.0, 3, 0}, 0.1), 1.0);
  EXPECT_NEAR(sameFaceWeight<double>(point, -normal, target_sensor, {1.05, 3, 0}, 0.1), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(sameFaceWeight<double>(point, normal, target_sensor, {1.2, 0, 0}, 0.1), 0.0);
}

TEST(PointToPlaneEstimation, FewerThanThreePairsKeepTheEstimate)
{
  const Cloud::Ptr target = room(100, 0.f);
  const auto normals = Normals().compute(*target);
  pcl::Correspondences pairs{{0, 0, 0.f}, {1, 1, 0.f}};
  const Eigen::Matrix4f current = motion(1, 2, 3, 10);
  Eigen::Matrix4f updated;
  Estimation().estimate(*target, *target, normals, pairs, current, 0.25, updated);
  EXPECT_TRUE(updated.isApprox(current));
  Estimation::Options bad;
  bad.point_weight = -1;
  EXPECT_THROW(Estimation().setOptions(bad), InputError);
}

namespace
{
/// The old LabelAwareNormals::compute (three hash passes over the points per level, one
/// std::unordered_map per level), kept to pin the patch-index version to it bit for bit.
std::vector<SurfaceNormal>
referenceNormals(const Cloud& cloud, const Normals::Options& options)
{
  struct Sums
  {
    int count = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
  };
  struct Plane
  {
    bool is_plane = false;
    Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
    float planarity = 0.f;
  };
  const auto key = [](const Eigen::Vector3f& p, double size, std::uint32_t label) {
    const auto cell = [size](float v) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / size)) & 0xFFFFF);
    };
    return (std::uint64_t(label & 0x7) << 60) | (cell(p.x()) << 40) | (cell(p.y()) << 20) | cell(p.z());
  };
  const std::size_t n = cloud.size();
  std::vector<SurfaceNormal> normals(n);
  std::vector<char> done(n, 0), usable(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = cloud[i];
    usable[i] = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
                p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact) && p.label < kNumLabels;
    done[i] = !usable[i];
  }
  const auto horizontal = [](std::uint32_t label) {
    return label == kFloor || label == static_cast<std::uint32_t>(SemanticLabel::Ceiling);
  };
  const float min_up_cos = static_cast<float>(std::cos(options.max_horizontal_tilt));
  double size = options.voxel_size;
  for (int level = 0; level < options.levels; ++level, size *= 2.0) {
    std::unordered_map<std::uint64_t, Sums> sums;
    for (std::size_t i = 0; i < n; ++i) {
      if (!usable[i])
        continue;
      const Eigen::Vector3f p = cloud[i].getVector3fMap();
      Sums& s = sums[key(p, size, cloud[i].label)];
      const Eigen::Vector3d d = p.cast<double>();
      ++s.count;
      s.sum += d;
      s.sum_sq += d * d.transpose();
    }
    std::unordered_map<std::uint64_t, Plane> planes;
    for (const auto& [k, s] : sums) {
      Plane plane;
      if (s.count >= options.min_points) {
        const Eigen::Vector3d mean = s.sum / s.count;
        const Eigen::Matrix3d covariance = s.sum_sq / s.count - mean * mean.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
        eigen.computeDirect(covariance);
        const Eigen::Vector3d lambda = eigen.eigenvalues().cwiseMax(0.0);
        const double planarity = lambda(1) > 0 ? (lambda(1) - lambda(0)) / lambda(1) : 0.0;
        plane.is_plane = lambda(1) >= options.line_ratio * lambda(2) && planarity >= options.min_planarity;
        plane.normal = eigen.eigenvectors().col(0).cast<float>().normalized();
        plane.planarity = static_cast<float>(planarity);
      }
      planes.emplace(k, plane);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (done[i])
        continue;
      const Plane& plane = planes.at(key(cloud[i].getVector3fMap(), size, cloud[i].label));
      if (!plane.is_plane || (horizontal(cloud[i].label) && std::abs(plane.normal.z()) < min_up_cos))
        continue;
      normals[i].normal = plane.normal;
      normals[i].weight = plane.planarity;
      done[i] = 1;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!done[i] && horizontal(cloud[i].label)) {
      normals[i].normal = Eigen::Vector3f::UnitZ();
      normals[i].weight = options.horizontal_fallback_weight;
    }
  return normals;
}

void
expectSameNormals(const std::vector<SurfaceNormal>& a, const std::vector<SurfaceNormal>& b)
{
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::memcmp(a[i].normal.data(), b[i].normal.data(), 3 * sizeof(float)), 0) << "point " << i;
    ASSERT_EQ(std::memcmp(&a[i].weight, &b[i].weight, sizeof(float)), 0) << "point " << i;
  }
}
} // namespace

TEST(LabelAwareNormals, EqualTheThreeHashPassesBitForBit)
{
  // Rooms with noise and clutter of every label, NaN points and artefacts, at three scales,
  // and with more levels than the default: the coarser patches built from the finer ones give
  // the same sums as summing the points again.
  for (const std::uint32_t seed : {1u, 2u}) {
    Cloud::Ptr cloud = room(3000, 0.01f, seed);
    std::mt19937 rng(seed + 10);
    std::uniform_real_distribution<float> u(-4.f, 4.f);
    std::uniform_int_distribution<int> label(0, 6);
    for (int i = 0; i < 3000; ++i)
      cloud->push_back(PointXYZSemantic(u(rng), u(rng), 0.5f * u(rng) + 1.f, static_cast<std::uint32_t>(label(rng))));
    (*cloud)[5].x = NAN;
    for (const double voxel : {0.1, 0.25, 0.3}) {
      for (const int levels : {1, 3, 5}) {
        Normals::Options options;
        options.voxel_size = voxel;
        options.levels = levels;
        expectSameNormals(Normals(options).compute(*cloud), referenceNormals(*cloud, options));
      }
    }
  }
  // Points 2^20 patches apart share a key at the finest level (and their coarser cells do not):
  // the same answer as the hash passes over the points.
  Cloud::Ptr far = room(400, 0.005f, 3);
  const std::size_t near_points = far->size();
  for (std::size_t i = 0; i < near_points; ++i) {
    PointXYZSemantic p = (*far)[i];
    p.x += 0.25f * float(1 << 20) + (i % 2 ? 0.25f : 0.f);
    far->push_back(p);
  }
  expectSameNormals(Normals().compute(*far), referenceNormals(*far, Normals::Options()));
}

TEST(PointToPlaneEstimation, MomentNormalEquationsEqualThePerPairSums)
{
  // H = Σ g Jᵀ Ω J and b = Σ g Jᵀ Ω e straight from their definition on random pairs, against
  // the moment / lower-triangle sums of normalEquations, also over several blocks and threads.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-3.f, 3.f), unit(0.f, 1.f);
  for (const int n : {50, 10000}) {
    Cloud source, target;
    std::vector<SurfaceNormal> normals;
    pcl::Correspondences pairs;
    for (int i = 0; i < n; ++i) {
      source.push_back(PointXYZSemantic(u(rng), u(rng), u(rng), kObject));
      target.push_back(PointXYZSemantic(u(rng), u(rng), u(rng), kObject));
      SurfaceNormal s;
      s.normal = Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized();
      s.weight = i % 5 == 0 ? 0.f : unit(rng);
      normals.push_back(s);
    }
    for (int i = 0; i < n; ++i)
      pairs.emplace_back(i, (i * 7919) % n, 0.f);
    const Eigen::Matrix4f current = motion(0.1f, -0.2f, 0.05f, 3.f, 1.f);
    for (const double ratio : {0.0, 1.0 / 3.0}) {
      Estimation::Options options;
      options.kernel_ratio = ratio;
      options.reject_back_faces = false; // every pair (back faces: their own tests above)
      const double d_max = 0.25;
      const double kappa = ratio * d_max;
      Estimation::Matrix6d h_ref = Estimation::Matrix6d::Zero();
      Estimation::Vector6d b_ref = Estimation::Vector6d::Zero();
      const Eigen::Matrix3d r = current.topLeftCorner<3, 3>().cast<double>();
      const Eigen::Vector3d t = current.topRightCorner<3, 1>().cast<double>();
      for (const auto& c : pairs) {
        const Eigen::Vector3d p = r * source[c.index_query].getVector3fMap().cast<double>() + t;
        const Eigen::Vector3d e = p - target[c.index_match].getVector3fMap().cast<double>();
        const Eigen::Vector3d nn = normals[c.index_match].normal.cast<double>();
        const double w = normals[c.index_match].weight;
        const Eigen::Matrix3d omega = w * nn * nn.transpose() + (1.0 - w + options.point_weight) * Eigen::Matrix3d::Identity();
        Eigen::Matrix<double, 3, 6> j;
        j.leftCols<3>() << 0, p.z(), -p.y(), -p.z(), 0, p.x(), p.y(), -p.x(), 0; // −[p]×
        j.rightCols<3>().setIdentity();
        const double r_sq = e.dot(omega * e);
        const double g = kappa > 0 ? 1.0 / std::pow(1.0 + r_sq / (kappa * kappa), 2) : 1.0;
        h_ref += g * j.transpose() * omega * j;
        b_ref += g * j.transpose() * omega * e;
      }
      for (const int threads : {1, 2, 3}) {
        Estimation estimation(options);
        estimation.setNumberOfThreads(threads);
        Estimation::Matrix6d h;
        Estimation::Vector6d b;
        ASSERT_TRUE(estimation.normalEquations(source, target, normals, pairs, current, d_max, h, b));
        EXPECT_TRUE(h.isApprox(h.transpose(), 0.0)) << "h is symmetric";
        EXPECT_LE((h - h_ref).norm(), 1e-9 * h_ref.norm()) << n << " pairs, ratio " << ratio;
        EXPECT_LE((b - b_ref).norm(), 1e-9 * b_ref.norm()) << n << " pairs, ratio " << ratio;
        static Estimation::Matrix6d first_h;
        if (threads == 1)
          first_h = h;
        else
          EXPECT_EQ(std::memcmp(first_h.data(), h.data(), sizeof(double) * 36), 0) << threads << " threads";
      }
    }
  }
}

namespace
{
struct SimulatedPair
{
  Cloud::Ptr source, target;
  Eigen::Matrix4f truth; ///< source sensor frame in the target's
  Eigen::Matrix4f guess; ///< 14 cm / 5° off, as the other registration tests
};

SimulatedPair
simulatePair(const std::string& scene, std::uint32_t seed)
{
  ScanSimulator sim(Scene::byName(scene), ScannerModel());
  const auto path = sim.groundTruthPath(2, seed);
  auto classify = [](const pcl::PointCloud<pcl::PointXYZ>::Ptr& scan) {
    GradientClassifier<pcl::PointXYZ, PointXYZSemantic> c;
    c.setArtefactRegion(0.40, -1.0, 0.20); // the simulated Kurt3D's self-hits
    c.setInputCloud(scan);
    Cloud::Ptr out(new Cloud);
    c.filter(*out);
    return out;
  };
  SimulatedPair p;
  p.target = classify(sim.simulate(path[0], seed).cloud);
  p.source = classify(sim.simulate(path[1], seed + 100).cloud);
  p.truth = (path[0].inverse() * path[1]).matrix().cast<float>();
  p.guess = p.truth * motion(0.14f, -0.14f, 0.02f, 5.f, 1.f);
  return p;
}

double
errorCm(const Eigen::Matrix4f& estimate, const Eigen::Matrix4f& truth)
{
  return 100.0 * translationError(estimate, truth);
}

/// PCL's point-to-plane ICP on the same points (artefacts out), normals from 20 neighbours.
double
pclPointToPlaneErrorCm(const SimulatedPair& p, double max_distance)
{
  using PN = pcl::PointNormal;
  auto withNormals = [](const Cloud& in) {
    pcl::PointCloud<PN>::Ptr out(new pcl::PointCloud<PN>);
    for (const auto& q : in)
      if (std::isfinite(q.x) && q.label != static_cast<std::uint32_t>(SemanticLabel::Artefact)) {
        PN pn;
        pn.getVector3fMap() = q.getVector3fMap();
        out->push_back(pn);
      }
    pcl::NormalEstimationOMP<PN, PN> ne;
    ne.setKSearch(20);
    ne.setInputCloud(out);
    ne.compute(*out);
    pcl::PointCloud<PN>::Ptr finite(new pcl::PointCloud<PN>);
    for (const auto& q : *out)
      if (std::isfinite(q.normal_x))
        finite->push_back(q);
    return finite;
  };
  pcl::IterativeClosestPointWithNormals<PN, PN> icp;
  icp.setInputSource(withNormals(*p.source));
  icp.setInputTarget(withNormals(*p.target));
  icp.setMaxCorrespondenceDistance(max_distance);
  icp.setMaximumIterations(50);
  icp.setTransformationEpsilon(1e-8);
  icp.setEuclideanFitnessEpsilon(1e-6);
  pcl::PointCloud<PN> aligned;
  icp.align(aligned, p.guess);
  return errorCm(icp.getFinalTransformation(), p.truth);
}
} // namespace

TEST(SemanticIcpPointToPlane, BeatsPointToPointAndPclsPointToPlaneOnSimulatedPairs)
{
  // Range noise 3 cm along the ray: point-to-point partners are biased, surfaces are not.
  double plane_sum = 0, point_sum = 0, pcl_sum = 0, plane_max = 0;
  int plane_iterations = 0, point_iterations = 0;
  for (const auto& [scene, seed] : {std::pair<std::string, std::uint32_t>{"corridor", 3}, {"corridor", 4}, {"arena", 5}}) {
    const SimulatedPair p = simulatePair(scene, seed);
    Icp plane;
    plane.setErrorMetric(ErrorMetric::PointToPlane);
    plane.setMaxDistanceSchedule(DistanceSchedule::withGuess(ErrorMetric::PointToPlane).steps());
    plane.setInputSource(p.source);
    plane.setInputTarget(p.target);
    Cloud aligned;
    plane.align(aligned, p.guess);
    EXPECT_TRUE(plane.hasConverged()) << scene << " " << seed;
    EXPECT_EQ(plane.getTargetNormals().size(), p.target->size());
    const double plane_cm = errorCm(plane.getFinalTransformation(), p.truth);

    Icp point; // the paper's metric and schedule
    point.setErrorMetric(ErrorMetric::PointToPoint);
    point.setMaxDistanceSchedule(paperDistanceSchedule());
    point.setMaximumIterations(100);
    point.setInputSource(p.source);
    point.setInputTarget(p.target);
    point.align(aligned, p.guess);
    const double point_cm = errorCm(point.getFinalTransformation(), p.truth);
    EXPECT_TRUE(point.getTargetNormals().empty());

    // The residual within 5 cm means the same under both schedules.
    const RegistrationResult& pr = plane.getResult();
    EXPECT_LT(pr.close_pairs, pr.pairs) << "a 0.25 m d_max takes in pairs a 5 cm one does not";
    EXPECT_GT(pr.close_pairs, pr.pairs / 2);
    EXPECT_LE(pr.close_rms, 0.05);
    EXPECT_LT(pr.close_rms, pr.rms);
    EXPECT_EQ(point.getResult().close_pairs, point.getResult().pairs) << "d_max 0.05 m: every pair is close";
    EXPECT_DOUBLE_EQ(point.getResult().close_rms, point.getResult().rms);

    const double pcl_cm = pclPointToPlaneErrorCm(p, 0.25);
    plane_sum += plane_cm;
    point_sum += point_cm;
    pcl_sum += pcl_cm;
    plane_max = std::max(plane_max, plane_cm);
    plane_iterations += plane.getResult().iterations;
    point_iterations += point.getResult().iterations;
    RecordProperty(scene + std::to_string(seed) + "_cm_plane_point_pcl",
                   std::to_string(plane_cm) + " " + std::to_string(point_cm) + " " + std::to_string(pcl_cm));
  }
  EXPECT_LT(plane_max, 0.8);
  EXPECT_LT(plane_sum, 0.6 * point_sum);
  EXPECT_LT(plane_sum, pcl_sum + 0.3) << "ours vs PCL's point-to-plane ICP, summed over 3 pairs (cm)";
  EXPECT_LT(plane_iterations, point_iterations);
}

TEST(SemanticIcpPointToPlane, KeepsPclsContractForTheEstimator)
{
  const SimulatedPair p = simulatePair("arena", 3);
  Icp icp;
  EXPECT_EQ(icp.getErrorMetric(), ErrorMetric::PointToPlane);
  // Until a schedule is set, the schedule follows the metric.
  EXPECT_DOUBLE_EQ(icp.getMaxDistanceSchedule().back().max_distance, DistanceSchedule::kPlaneFinal);
  icp.setErrorMetric(ErrorMetric::PointToPoint);
  EXPECT_DOUBLE_EQ(icp.getMaxDistanceSchedule().back().max_distance, 0.05);
  icp.setMaxDistanceSchedule({{0, 0.3}});
  icp.setErrorMetric(ErrorMetric::PointToPlane);
  EXPECT_DOUBLE_EQ(icp.getMaxDistanceSchedule().back().max_distance, 0.3) << "a schedule set stays";
  icp.setInputSource(p.source);
  icp.setInputTarget(p.target);
  icp.setTransformationEstimation(
      std::make_shared<pcl::registration::TransformationEstimationSVD<PointXYZSemantic, PointXYZSemantic>>());
  Cloud aligned;
  try {
    icp.align(aligned, p.guess);
    FAIL() << "a foreign estimator with the point-to-plane metric must be refused";
  }
  catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("point-to-plane"), std::string::npos) << e.what();
  }
  // The paper preset is the point-to-point metric whatever was set before.
  setPaperPreset(icp, true);
  EXPECT_EQ(icp.getErrorMetric(), ErrorMetric::PointToPoint);
  EXPECT_NO_THROW(icp.align(aligned, p.guess));
  Icp::Base& as_pcl = icp; // a pcl::Registration: switching back and forth rebuilds the normals
  icp.setErrorMetric(ErrorMetric::PointToPlane);
  icp.setMaxDistanceSchedule(DistanceSchedule::withGuess(ErrorMetric::PointToPlane).steps());
  icp.setTransformationEstimation(std::make_shared<ArunTransformationEstimation<PointXYZSemantic, PointXYZSemantic>>());
  as_pcl.align(aligned, p.guess);
  EXPECT_EQ(icp.getTargetNormals().size(), p.target->size());
  EXPECT_TRUE(icp.hasConverged());
}

TEST(ErrorMetric, NamesRoundTrip)
{
  ErrorMetric m = ErrorMetric::PointToPoint;
  EXPECT_TRUE(parseErrorMetric("point-to-plane", m));
  EXPECT_EQ(m, ErrorMetric::PointToPlane);
  EXPECT_STREQ(errorMetricName(m), "point-to-plane");
  EXPECT_TRUE(parseErrorMetric(errorMetricName(ErrorMetric::PointToPoint), m));
  EXPECT_EQ(m, ErrorMetric::PointToPoint);
  EXPECT_FALSE(parseErrorMetric("plane", m));
}
