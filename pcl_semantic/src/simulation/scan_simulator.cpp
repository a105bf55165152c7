#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/common/errors.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

namespace pcl_semantic
{
namespace
{
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Per-purpose constants mixed into the seeds, so path, odometry and range noise are
// independent streams of the one user seed.
constexpr std::uint32_t kPathStream = 0x9A7Bu;
constexpr std::uint32_t kOdometryStream = 0x0D0Eu;
constexpr std::uint32_t kScanStream = 0x5CA7u;
// Attempts to place one stop in free space before giving up.
constexpr int kMaxPlacementAttempts = 200;

std::mt19937
makeRng(std::initializer_list<std::uint32_t> parts)
{
  std::seed_seq sequence(parts);
  return std::mt19937(sequence);
}

Eigen::Matrix3d
rotationZYX(double yaw, double pitch, double roll)
{
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

double
clampAbs(double value, double bound) { return std::max(-bound, std::min(bound, value)); }

/// One primitive prepared for the rays of one scan (origin fixed): a bounding cone seen from
/// the sensor for cheap rejection, a lower bound of the hit distance for early termination,
/// and the ray origin already in the primitive's frame.
struct Candidate
{
  double min_distance;            ///< distance from the sensor to the solid: no hit is nearer
  Eigen::Vector3d cone_axis;      ///< sensor frame, unit, towards the bounding sphere
  double cone_cos_half_angle;     ///< -2 when the sphere contains the sensor (never rejected)
  bool is_box;
  bool is_robot_part;
  // Boxes: sensor-frame ray direction -> box frame, origin in box frame, box frame -> world
  // (for the normal).
  Eigen::Matrix3d to_local = Eigen::Matrix3d::Identity();
  Eigen::Vector3d local_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  Eigen::Matrix3d local_to_world = Eigen::Matrix3d::Identity();
  const VerticalCylinder* cylinder = nullptr;
};

void
setCone(Candidate& c, const Eigen::Vector3d& center_in_sensor, double radius)
{
  const double distance = center_in_sensor.norm();
  if (distance <= radius * 1.000001 + 1e-9) {
    c.cone_axis = Eigen::Vector3d::UnitZ();
    c.cone_cos_half_angle = -2.0;
    return;
  }
  c.cone_axis = center_in_sensor / distance;
  const double sin_half = radius / distance;
  // Slightly widened so rounding never rejects a ray grazing the sphere.
  c.cone_cos_half_angle = std::sqrt(std::max(0.0, 1.0 - sin_half * sin_half)) - 1e-9;
}

/// Every primitive prepared for the rays of one scan from `sensor_pose`, nearest first: once
/// the best hit is nearer than a candidate's solid, no later one can win.
std::vector<Candidate>
prepareCandidates(const RobotModel& robot, const Scene& scene, const Eigen::Isometry3d& sensor_pose)
{
  const Eigen::Matrix3d world_from_sensor = sensor_pose.linear();
  const Eigen::Vector3d origin = sensor_pose.translation();
  std::vector<Candidate> candidates;
  candidates.reserve(scene.getBoxes().size() + scene.getCylinders().size() + robot.parts.size());
  for (const OrientedBox& part : robot.parts) {  // sensor frame: moves with the sensor
    Candidate c;
    c.is_box = true;
    c.is_robot_part = true;
    c.min_distance = part.distanceToSolid(Eigen::Vector3d::Zero());
    setCone(c, part.getCenter(), part.boundingRadius());
    c.to_local = part.getRotation().transpose();
    c.local_origin = part.getRotation().transpose() * (-part.getCenter());
    c.half_extents = part.getHalfExtents();
    c.local_to_world = world_from_sensor * part.getRotation();
    c.cylinder = nullptr;
    candidates.push_back(c);
  }
  for (const OrientedBox& box : scene.getBoxes()) {
    Candidate c;
    c.is_box = true;
    c.is_robot_part = false;
    c.min_distance = box.distanceToSolid(origin);
    setCone(c, world_from_sensor.transpose() * (box.getCenter() - origin), box.boundingRadius());
    c.to_local = box.getRotation().transpose() * world_from_sensor;
    c.local_origin = box.getRotation().transpose() * (origin - box.getCenter());
    c.half_extents = box.getHalfExtents();
    c.local_to_world = box.getRotation();
    c.cylinder = nullptr;
    candidates.push_back(c);
  }
  for (const VerticalCylinder& cylinder : scene.getCylinders()) {
    Candidate c;
    c.is_box = false;
    c.is_robot_part = false;
    c.min_distance = cylinder.distanceToSolid(origin);
    setCone(c, world_from_sensor.transpose() * (cylinder.boundingCenter() - origin), cylinder.boundingRadius());
    c.cylinder = &cylinder;
    candidates.push_back(c);
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.min_distance < b.min_distance; });
  return candidates;
}

/// The beams' angles as sines and cosines, once per scan: profile i's azimuth, row j's elevation.
class BeamDirections
{
public:
  explicit BeamDirections(const ScannerModel& scanner)
  : cos_az_(scanner.getNumProfiles()), sin_az_(cos_az_.size()), cos_el_(scanner.getPointsPerProfile()),
    sin_el_(cos_el_.size())
  {
    for (int i = 0; i < width(); ++i) {
      cos_az_[i] = std::cos(scanner.azimuth(i));
      sin_az_[i] = std::sin(scanner.azimuth(i));
    }
    for (int j = 0; j < height(); ++j) {
      cos_el_[j] = std::cos(scanner.elevation(j));
      sin_el_[j] = std::sin(scanner.elevation(j));
    }
  }
  int width() const { return static_cast<int>(cos_az_.size()); }
  int height() const { return static_cast<int>(cos_el_.size()); }
  /// Unit direction of beam (i, j) in the sensor frame: (cos el cos az, cos el sin az, sin el).
  Eigen::Vector3d
  direction(int i, int j) const
  {
    return Eigen::Vector3d(cos_el_[j] * cos_az_[i], cos_el_[j] * sin_az_[i], sin_el_[j]);
  }
  /// The point at range r along beam (i, j), in float as the cloud stores it.
  Eigen::Vector3f
  point(int i, int j, double r) const
  {
    return Eigen::Vector3f(static_cast<float>(r * cos_el_[j] * cos_az_[i]),
                           static_cast<float>(r * cos_el_[j] * sin_az_[i]), static_cast<float>(r * sin_el_[j]));
  }

private:
  std::vector<double> cos_az_, sin_az_, cos_el_, sin_el_;
};

/// The nearest surface one ray meets: its range, primitive (null: none within the max range)
/// and world-frame normal.
struct NearestHit
{
  double range = 0.0;
  const Candidate* candidate = nullptr;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

/// Casts the sensor-frame unit ray `d` from the sensor (rotation `world_from_sensor`, position
/// `origin`) against `candidates` (nearest first).
NearestHit
castRay(const Eigen::Vector3d& d, const std::vector<Candidate>& candidates, const Eigen::Matrix3d& world_from_sensor,
        const Eigen::Vector3d& origin, double max_range)
{
  NearestHit best;
  best.range = max_range; // returns beyond the max range are missing
  Eigen::Vector3d world_direction;
  bool have_world_direction = false;
  for (const Candidate& c : candidates) {
    if (c.min_distance >= best.range)
      break;
    if (d.dot(c.cone_axis) < c.cone_cos_half_angle)
      continue;
    if (c.is_box) {
      double t;
      Eigen::Vector3d local_normal;
      if (OrientedBox::intersectLocal(c.half_extents, c.local_origin, c.to_local * d, t, local_normal) &&
          t < best.range) {
        best.range = t;
        best.candidate = &c;
        best.normal = c.local_to_world * local_normal;
      }
    }
    else {
      if (!have_world_direction) {
        world_direction = world_from_sensor * d;
        have_world_direction = true;
      }
      RayHit hit;
      if (c.cylinder->intersect(origin, world_direction, hit) && hit.distance < best.range) {
        best.range = hit.distance;
        best.candidate = &c;
        best.normal = hit.normal;
      }
    }
  }
  return best;
}

/// The true label of a hit: the robot's parts are artefacts, else the slope of the surface
/// against τ (paper, Sec. 3: |n_z| ≥ cos τ is horizontal, floor facing up, ceiling down).
SemanticLabel
labelOfHit(const NearestHit& hit, double cos_tau)
{
  if (hit.candidate->is_robot_part)
    return SemanticLabel::Artefact;
  if (hit.normal.z() >= cos_tau)
    return SemanticLabel::Floor;
  if (hit.normal.z() <= -cos_tau)
    return SemanticLabel::Ceiling;
  return SemanticLabel::Object;
}

/// The scan as measured: range noise along each ray, one draw per ray in index order
/// (sequential: repeatable), missing returns as NaN.
SimulatedScan
measuredScan(const Eigen::Isometry3d& sensor_pose, const BeamDirections& beams, const std::vector<double>& true_range,
             const std::vector<SemanticLabel>& label, double sigma, std::uint32_t seed)
{
  const int width = beams.width(), height = beams.height();
  const std::size_t num_rays = static_cast<std::size_t>(width) * height;
  SimulatedScan scan;
  scan.groundtruth_pose = sensor_pose;
  scan.odometry_pose = sensor_pose;
  scan.cloud.reset(new pcl::PointCloud<pcl::PointXYZ>);
  scan.labels.reset(new pcl::PointCloud<PointXYZSemantic>);
  scan.cloud->width = scan.labels->width = static_cast<std::uint32_t>(width);
  scan.cloud->height = scan.labels->height = static_cast<std::uint32_t>(height);
  scan.cloud->points.resize(num_rays);
  scan.labels->points.resize(num_rays);

  std::mt19937 rng(seed);
  std::normal_distribution<double> range_noise(0.0, sigma > 0.0 ? sigma : 1.0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  bool all_hit = true;
  for (int j = 0; j < height; ++j) {
    for (int i = 0; i < width; ++i) {
      const std::size_t index = static_cast<std::size_t>(j) * width + i;
      const double noise = sigma > 0.0 ? range_noise(rng) : 0.0;
      pcl::PointXYZ& p = scan.cloud->points[index];
      PointXYZSemantic& q = scan.labels->points[index];
      if (std::isnan(true_range[index])) {
        p.x = p.y = p.z = nan;
        q = PointXYZSemantic(nan, nan, nan);
        all_hit = false;
        continue;
      }
      // A measured range cannot be negative (only matters for the nearest robot parts).
      const double r = std::max(0.0, true_range[index] + noise);
      p.getVector3fMap() = beams.point(i, j, r);
      q.x = p.x;
      q.y = p.y;
      q.z = p.z;
      setSemanticLabel(q, label[index]);
    }
  }
  scan.cloud->is_dense = scan.labels->is_dense = all_hit;
  return scan;
}

/// Position on a polyline route at arc length u (0 <= u <= total), its ground height and the
/// direction of travel (forward or backward along the route).
struct RoutePoint
{
  Eigen::Vector2d xy;
  double ground_z;
  double heading;
};

RoutePoint
pointOnRoute(const std::vector<Eigen::Vector3d>& waypoints, bool loop, double u, bool backward)
{
  const std::size_t num_segments = loop ? waypoints.size() : waypoints.size() - 1;
  double start = 0.0;
  for (std::size_t s = 0; s < num_segments; ++s) {
    const Eigen::Vector3d& a = waypoints[s];
    const Eigen::Vector3d& b = waypoints[(s + 1) % waypoints.size()];
    const double length = (b - a).head<2>().norm();
    const bool last = s + 1 == num_segments;
    // Moving forward, a vertex belongs to the segment after it; moving backward, to the one
    // before it, so the heading is the direction the robot is about to drive.
    const bool inside = backward ? (u <= start + length || last) : (u < start + length || last);
    if (inside) {
      const double f = std::max(0.0, std::min(1.0, (u - start) / length));
      RoutePoint p;
      p.xy = a.head<2>() + f * (b - a).head<2>();
      p.ground_z = a.z() + f * (b.z() - a.z());
      const Eigen::Vector2d dir = (b - a).head<2>() * (backward ? -1.0 : 1.0);
      p.heading = std::atan2(dir.y(), dir.x());
      return p;
    }
    start += length;
  }
  throw InputError("route: arc length out of range");  // not reached for valid u
}

double
routeLength(const std::vector<Eigen::Vector3d>& waypoints, bool loop)
{
  double total = 0.0;
  const std::size_t num_segments = loop ? waypoints.size() : waypoints.size() - 1;
  for (std::size_t s = 0; s < num_segments; ++s)
    total += (waypoints[(s + 1) % waypoints.size()] - waypoints[s]).head<2>().norm();
  return total;
}
} // namespace

ScanSimulator::ScanSimulator()
: ScanSimulator(Scene::corridor(), ScannerModel())
{
}

ScanSimulator::ScanSimulator(const Scene& scene, const ScannerModel& scanner)
: scene_(scene), robot_(RobotModel::kurt3d()), tau_(20.0 * kDegToRad)
{
  setScanner(scanner);
}

void
ScanSimulator::setScanner(const ScannerModel& scanner)
{
  scanner.validate();
  scanner_ = scanner;
}

std::uint32_t
ScanSimulator::scanSeed(std::uint32_t seed, int scan_index)
{
  std::seed_seq sequence{seed, static_cast<std::uint32_t>(scan_index), kScanStream};
  std::uint32_t derived = 0;
  sequence.generate(&derived, &derived + 1);
  return derived;
}

SimulatedScan
ScanSimulator::simulate(const Eigen::Isometry3d& sensor_pose, std::uint32_t seed) const
{
  scanner_.validate();
  const std::vector<Candidate> candidates = prepareCandidates(robot_, scene_, sensor_pose);
  const BeamDirections beams(scanner_);
  const int width = beams.width(), height = beams.height();
  const std::size_t num_rays = static_cast<std::size_t>(width) * height;
  std::vector<double> true_range(num_rays, std::numeric_limits<double>::quiet_NaN());
  std::vector<SemanticLabel> label(num_rays, SemanticLabel::Unknown);
  const double cos_tau = std::cos(tau_);
  const double max_range = scanner_.getMaxRange();
  const Eigen::Matrix3d world_from_sensor = sensor_pose.linear();
  const Eigen::Vector3d origin = sensor_pose.translation();

  // Rays are independent: the result does not depend on the thread count.
#pragma omp parallel for schedule(static)
  for (int i = 0; i < width; ++i) {
    for (int j = 0; j < height; ++j) {
      const NearestHit hit = castRay(beams.direction(i, j), candidates, world_from_sensor, origin, max_range);
      if (!hit.candidate)
        continue;
      const std::size_t index = static_cast<std::size_t>(j) * width + i;
      true_range[index] = hit.range;
      label[index] = labelOfHit(hit, cos_tau);
    }
  }
  return measuredScan(sensor_pose, beams, true_range, label, scanner_.getRangeNoiseSigma(), seed);
}

bool
ScanSimulator::isInFreeSpace(const Eigen::Isometry3d& sensor_pose) const
{
  if (scene_.contains(sensor_pose.translation()))
    return false;
  constexpr int kSamplesPerAxis = 5;
  for (const OrientedBox& part : robot_.parts) {
    for (int a = 0; a < kSamplesPerAxis; ++a)
      for (int b = 0; b < kSamplesPerAxis; ++b)
        for (int c = 0; c < kSamplesPerAxis; ++c) {
          const Eigen::Vector3d f(a, b, c);
          const Eigen::Vector3d local =
              (2.0 * f / (kSamplesPerAxis - 1) - Eigen::Vector3d::Ones())
                  .cwiseProduct(part.getHalfExtents());
          const Eigen::Vector3d p =
              sensor_pose * (part.getCenter() + part.getRotation() * local);
          if (scene_.contains(p))
            return false;
        }
  }
  return true;
}

std::vector<Eigen::Isometry3d>
ScanSimulator::groundTruthPath(int num_scans, std::uint32_t seed) const
{
  if (num_scans < 1)
    throw InputError("number of scans must be >= 1 (got " + std::to_string(num_scans) + ")");
  const std::vector<Eigen::Vector3d>& route = scene_.getRoute();
  if (route.size() < 2)
    throw InputError("scene '" + scene_.getName() + "' has no robot route");
  const RoutePerturbation& jitter = route_perturbation_;
  if (!(jitter.step_length > 0.0))
    throw InputError("route step length must be > 0 m");
  const bool loop = scene_.isRouteLoop();
  const double total = routeLength(route, loop);

  std::mt19937 rng = makeRng({seed, kPathStream});
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(num_scans);
  for (int k = 0; k < num_scans; ++k) {
    // Arc length of stop k: a loop is driven round and round, an open route back and forth.
    const double s = k * jitter.step_length;
    const double period = loop ? total : 2.0 * total;
    const double u = std::fmod(s, period);
    const bool backward = !loop && u > total;
    const RoutePoint base = pointOnRoute(route, loop, backward ? period - u : u, backward);

    bool placed = false;
    for (int attempt = 0; attempt < kMaxPlacementAttempts && !placed; ++attempt) {
      const double lateral = jitter.max_lateral_offset * unit(rng);
      const double yaw = base.heading + jitter.max_yaw_offset_deg * kDegToRad * unit(rng);
      const double roll = jitter.max_tilt_deg * kDegToRad * unit(rng);
      const double pitch = jitter.max_tilt_deg * kDegToRad * unit(rng);
      const double dz = jitter.max_height_offset * unit(rng);
      const Eigen::Vector2d side(-std::sin(base.heading), std::cos(base.heading));
      const Eigen::Vector2d xy = base.xy + lateral * side;
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = rotationZYX(yaw, pitch, roll);
      pose.translation() = Eigen::Vector3d(xy.x(), xy.y(), base.ground_z + robot_.sensor_height + dz);
      if (isInFreeSpace(pose)) {
        poses.push_back(pose);
        placed = true;
      }
    }
    if (!placed)
      throw InputError("scene '" + scene_.getName() + "': stop " + std::to_string(k) + " at (" +
                       std::to_string(base.xy.x()) + ", " + std::to_string(base.xy.y()) +
                       ") cannot be placed in free space");
  }
  return poses;
}

std::vector<Eigen::Isometry3d>
ScanSimulator::odometryFromPath(const std::vector<Eigen::Isometry3d>& groundtruth,
                                std::uint32_t seed) const
{
  std::vector<Eigen::Isometry3d> odometry;
  if (groundtruth.empty())
    return odometry;
  const OdometryNoise& n = odometry_noise_;
  std::mt19937 rng = makeRng({seed, kOdometryStream});
  std::normal_distribution<double> gauss(0.0, 1.0);
  odometry.push_back(groundtruth.front());  // odometry starts at the true pose
  for (std::size_t k = 1; k < groundtruth.size(); ++k) {
    const Eigen::Isometry3d increment = groundtruth[k - 1].inverse() * groundtruth[k];
    const double driven = increment.translation().head<2>().norm();
    // Error E_k expressed in the frame of scan k: D~_k = D_k * E_k, so
    // t(D~_k) = t(D_k) + R(D_k) t(E_k). The scale error lengthens the true motion.
    Eigen::Vector3d translation_error =
        n.scale_error * (increment.linear().transpose() * increment.translation());
    translation_error += Eigen::Vector3d(n.translation_sigma * gauss(rng),
                                         n.translation_sigma * gauss(rng),
                                         n.vertical_sigma * gauss(rng));
    const double norm = translation_error.norm();
    if (norm > n.max_translation_error)
      translation_error *= n.max_translation_error / norm;
    const double yaw_error = clampAbs(
        (n.yaw_bias_deg_per_m * driven + n.yaw_sigma_deg * gauss(rng)) * kDegToRad,
        n.max_yaw_error_deg * kDegToRad);
    const double pitch_error =
        clampAbs(n.tilt_sigma_deg * gauss(rng), n.max_tilt_error_deg) * kDegToRad;
    const double roll_error =
        clampAbs(n.tilt_sigma_deg * gauss(rng), n.max_tilt_error_deg) * kDegToRad;
    Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
    error.linear() = rotationZYX(yaw_error, pitch_error, roll_error);
    error.translation() = translation_error;
    odometry.push_back(odometry.back() * increment * error);  // O_k = O_{k-1} D_k E_k
  }
  return odometry;
}

std::vector<SimulatedScan>
ScanSimulator::simulateSequence(int num_scans, std::uint32_t seed) const
{
  const std::vector<Eigen::Isometry3d> groundtruth = groundTruthPath(num_scans, seed);
  const std::vector<Eigen::Isometry3d> odometry = odometryFromPath(groundtruth, seed);
  std::vector<SimulatedScan> scans;
  scans.reserve(groundtruth.size());
  for (std::size_t k = 0; k < groundtruth.size(); ++k) {
    SimulatedScan scan = simulate(groundtruth[k], scanSeed(seed, static_cast<int>(k)));
    scan.odometry_pose = odometry[k];
    scans.push_back(std::move(scan));
  }
  return scans;
}
} // namespace pcl_semantic
