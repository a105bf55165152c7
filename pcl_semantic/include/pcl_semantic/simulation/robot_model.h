#pragma once
/// \file robot_model.h
/// The robot the simulated scanner sits on. Its parts are solid boxes given in the SENSOR
/// frame, so they move with the sensor; the scanner sees them in its lower beams and those
/// returns are labelled artefact (4), as the green points of the paper's Fig. 3.
///
/// Kurt3D preset (paper, section 1: 45 cm long x 33 cm wide x 26 cm high), sensor frame
/// (x forward, z up, origin = scanner centre on the rotation axis):
///   - scanner centre 0.50 m above the floor the wheels stand on;
///   - body box x in [-0.225, 0.225], y in [-0.165, 0.165], z in [-0.44, -0.18]
///     (6 cm ground clearance, top 18 cm below the scanner centre);
///   - scanner mount (RTS/ScanDrive) box x, y in [-0.08, 0.08], z in [-0.18, -0.08] on top of the
///     body, so the scan head turns 8 cm above the mount.
/// With the default yawing scanner the mount top is hit by beams steeper than ~45° below the
/// horizon, the body top by beams steeper than ~40-47° (depending on azimuth).

#include <pcl_semantic/simulation/scene_primitives.h>

#include <vector>

namespace pcl_semantic
{
struct RobotModel
{
  std::vector<OrientedBox> parts;  ///< solids in the sensor frame (hits labelled artefact)
  double sensor_height = 0.5;      ///< scanner centre above the ground the robot stands on (m)

  /// Kurt3D with the RTS/ScanDrive mount, numbers above.
  static RobotModel
  kurt3d();
  /// No parts (a free-flying sensor), sensor_height as given.
  static RobotModel
  none(double sensor_height = 0.5);

  /// Smallest axis-aligned box (sensor frame) enclosing all parts; zero-size at the origin if
  /// there are none.
  void
  boundingBox(Eigen::Vector3d& min, Eigen::Vector3d& max) const;
};
} // namespace pcl_semantic
