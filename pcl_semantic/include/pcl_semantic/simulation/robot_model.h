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
///
/// Two more robots that differ from Kurt3D in size and scanner height, so that self-hit
/// handling is measured on robots it was not tuned to (sensor frame as above):
///   - wheeled: a large wheeled base with the scanner on a mast, 1.20 m above the floor; base
///     90 x 60 x 35 cm with 12 cm ground clearance: x in [-0.45, 0.45], y in [-0.30, 0.30],
///     z in [-1.08, -0.73]; mast x, y in [-0.04, 0.04], z in [-0.73, -0.10];
///   - compact: a small tracked robot with the scanner 0.30 m above the floor; body
///     30 x 24 x 12 cm with 4 cm ground clearance: x in [-0.15, 0.15], y in [-0.12, 0.12],
///     z in [-0.26, -0.14]; mount x, y in [-0.05, 0.05], z in [-0.14, -0.07]. The former fixed
///     Kurt3D cylinder (0.40 m, -1.0..0.2 m) contains the floor around it.

#include <pcl_semantic/simulation/scene_primitives.h>

#include <string>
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
  /// Large wheeled base, scanner on a mast at 1.20 m (numbers above).
  static RobotModel
  wheeled();
  /// Small tracked robot, scanner at 0.30 m (numbers above).
  static RobotModel
  compact();
  /// No parts (a free-flying sensor), sensor_height as given.
  static RobotModel
  none(double sensor_height = 0.5);

  /// kurt3d, wheeled, compact or none (none: sensor at 0.5 m); InputError naming the known
  /// robots otherwise.
  static RobotModel
  byName(const std::string& name);
  static std::vector<std::string>
  knownNames();

  /// Smallest axis-aligned box (sensor frame) enclosing all parts; zero-size at the origin if
  /// there are none.
  void
  boundingBox(Eigen::Vector3d& min, Eigen::Vector3d& max) const;
};
} // namespace pcl_semantic
