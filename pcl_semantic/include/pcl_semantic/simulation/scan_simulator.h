#pragma once
/// \file scan_simulator.h
/// Simulated 360° scans with ground truth: exact ray casting of a Scene and the robot's own
/// parts, Gaussian range noise, per-point ground-truth labels, a 6D robot path with
/// ground-truth poses and drifting odometry.
///
/// Frames: the Scene is the world/map frame. Ground-truth poses are the sensor frame in that
/// frame (scan 0 is NOT at identity: it stands at the start of the scene's route, ~0.5 m above
/// the floor). The odometry pose of scan 0 equals its ground-truth pose; later odometry poses
/// integrate noisy increments.
///
/// Ground-truth labels (world-frame normal n of the surface hit, tau = 20°):
///   n_z >= cos(tau) -> floor (1), n_z <= -cos(tau) -> ceiling (3), else object (2);
///   hits on the robot's parts -> artefact (4); no return within max range -> unknown (0) at a
///   NaN point. The label cloud has the same (noisy) coordinates and the same organized layout
///   as the scan.
///
/// With the Kurt3D robot and the default yawing scanner, every beam steeper than about 40°
/// below the horizon hits the robot or its scanner mount: ~12300 of the 43440 points of a scan
/// are artefacts, always the same rays since the robot moves with the sensor.
///
/// Speed: per scan every primitive gets a bounding cone seen from the sensor and a lower bound
/// of its distance; rays test only primitives whose cone they fall in, nearest first, and
/// stop once the best hit is nearer than the next primitive. A 43440-ray scan of the built-in
/// scenes takes about 8 ms on one core (rays are spread over OpenMP threads; results do not
/// depend on the thread count).
///
/// Repeatability: everything random comes from std::mt19937 seeded from the user's seed
/// (std::seed_seq of the seed and a per-purpose constant / scan index), so the same seed gives
/// bit-identical output on one machine. One Gaussian range-noise draw is taken per ray, in
/// cloud index order, whether or not the ray hits.

#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/simulation/robot_model.h>
#include <pcl_semantic/simulation/scanner_model.h>
#include <pcl_semantic/simulation/scene.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <vector>

namespace pcl_semantic
{
/// One simulated scan. Clouds are in the sensor frame, organized (width = profiles,
/// height = points per profile, row 0 lowest beam), is_dense = false when a ray missed.
struct SimulatedScan
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  pcl::PointCloud<PointXYZSemantic>::Ptr labels;
  Eigen::Isometry3d groundtruth_pose = Eigen::Isometry3d::Identity();  ///< sensor in world
  Eigen::Isometry3d odometry_pose = Eigen::Isometry3d::Identity();     ///< initial guess
};

/// Where the stops of a sequence are put along the scene's route (all uniform jitter, bounds
/// inclusive). Stop k lies at arc length k * step_length along the route.
struct RoutePerturbation
{
  double step_length = 1.0;        ///< metres between stops along the route
  double max_lateral_offset = 0.10;  ///< sideways offset from the route line (m)
  double max_yaw_offset_deg = 12.0;  ///< heading offset from the route direction
  double max_tilt_deg = 3.0;         ///< roll and pitch from uneven ground
  double max_height_offset = 0.02;   ///< sensor height change from uneven ground (m)
};

/// Odometry error per increment between consecutive scans. The error E_k = D_k^-1 * D~_k
/// (true increment D_k, odometry increment D~_k) has a systematic part (wheel-slip scale
/// error along the motion, yaw bias per metre) and Gaussian noise, clamped to the bounds, so
/// |t(E_k)| <= max_translation_error, |yaw(E_k)| <= max_yaw_error_deg and
/// |roll|, |pitch| <= max_tilt_error_deg.
struct OdometryNoise
{
  double scale_error = 0.03;           ///< systematic: odometry overestimates distance by 3 %
  double yaw_bias_deg_per_m = 0.8;     ///< systematic: drift to the left per metre driven
  double translation_sigma = 0.05;     ///< Gaussian per horizontal axis (m)
  double vertical_sigma = 0.01;        ///< Gaussian along z (m)
  double yaw_sigma_deg = 1.5;
  double tilt_sigma_deg = 0.3;         ///< roll and pitch
  double max_translation_error = 0.20; ///< clamp of |t(E_k)| (m)
  double max_yaw_error_deg = 5.0;
  double max_tilt_error_deg = 1.0;
};

class ScanSimulator
{
public:
  /// Corridor scene, the paper's yawing scanner, Kurt3D robot.
  ScanSimulator();
  ScanSimulator(const Scene& scene, const ScannerModel& scanner);

  void setScene(const Scene& scene) { scene_ = scene; }
  const Scene& getScene() const { return scene_; }

  /// Throws InputError if the model is invalid (see ScannerModel::validate).
  void setScanner(const ScannerModel& scanner);
  const ScannerModel& getScanner() const { return scanner_; }

  void setRobot(const RobotModel& robot) { robot_ = robot; }
  const RobotModel& getRobot() const { return robot_; }

  void setRoutePerturbation(const RoutePerturbation& p) { route_perturbation_ = p; }
  const RoutePerturbation& getRoutePerturbation() const { return route_perturbation_; }

  void setOdometryNoise(const OdometryNoise& noise) { odometry_noise_ = noise; }
  const OdometryNoise& getOdometryNoise() const { return odometry_noise_; }

  /// Surface-orientation threshold tau for the ground-truth labels, radians (default 20°).
  void setLabelAngleThreshold(double tau) { tau_ = tau; }
  double getLabelAngleThreshold() const { return tau_; }

  /// One scan from `sensor_pose` (sensor frame in world). Both poses of the result are set to
  /// sensor_pose. `seed` drives the range noise only.
  SimulatedScan
  simulate(const Eigen::Isometry3d& sensor_pose, std::uint32_t seed) const;

  /// num_scans stops along the scene's route (see RoutePerturbation), each checked to be in
  /// free space (robot body and sensor outside every primitive). Throws InputError if
  /// num_scans < 1, the scene has no route, or a stop cannot be placed in free space.
  std::vector<Eigen::Isometry3d>
  groundTruthPath(int num_scans, std::uint32_t seed) const;

  /// Odometry for a ground-truth path: pose 0 equal, then O_k = O_{k-1} * D_k * E_k
  /// (see OdometryNoise).
  std::vector<Eigen::Isometry3d>
  odometryFromPath(const std::vector<Eigen::Isometry3d>& groundtruth, std::uint32_t seed) const;

  /// groundTruthPath + odometryFromPath + simulate for every stop (scan k uses a seed
  /// derived from seed and k).
  std::vector<SimulatedScan>
  simulateSequence(int num_scans, std::uint32_t seed) const;

  /// Derived per-scan noise seed used by simulateSequence.
  static std::uint32_t
  scanSeed(std::uint32_t seed, int scan_index);

  /// True if no part of the robot standing at sensor_pose (and not the sensor itself) is
  /// inside a scene primitive (checked on a grid of points through each part).
  bool
  isInFreeSpace(const Eigen::Isometry3d& sensor_pose) const;

private:
  Scene scene_;
  ScannerModel scanner_;
  RobotModel robot_;
  RoutePerturbation route_perturbation_;
  OdometryNoise odometry_noise_;
  double tau_;
};
} // namespace pcl_semantic
