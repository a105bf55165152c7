#pragma once
/// \file self_hit_region.h
/// Where a scanner sees its own robot (label artefact, 4): learned from the scans of a
/// sequence, or given as a box by a user who knows the robot.

#include <pcl_semantic/common/point_types.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

namespace pcl_semantic
{
/// The self-hit region of one robot, in its SENSOR frame (origin = the scanner centre, the
/// cloud's axes; heights along +z). A point p of a scan taken from sensor position o is a
/// self-hit if d = p − o lies in any part of the region:
///  - the box (setBox): min ≤ d ≤ max per axis, for users who know their robot;
///  - the cylinder (setCylinder): the former fixed Kurt3D region, kept for callers of
///    GradientClassifier::setArtefactRegion(radius, z_min, z_max): ‖d − (d·u)u‖ ≤ radius and
///    z_min ≤ d·u ≤ z_max, u = the classifier's up axis;
///  - the learned part (learn): what stays fixed in the sensor frame while the robot moves.
/// A default-constructed region is empty: nothing is a self-hit. No fixed region is right for
/// a robot it was not measured on (the Kurt3D cylinder removes real floor under a lower
/// scanner), so without a box or a sequence to learn from, nothing is removed.
///
/// Learning, from N ≥ 2 scans of one robot (each in its sensor frame, sensor at the cloud's
/// sensor_origin_, organized or not, NaNs skipped):
///  1. every scan's points within 4R of the sensor (max range R, default 2.5 m: the half
///     diagonal of any ground robot we serve, with margin) go into cubic voxels of size v
///     (default 0.05 m);
///  2. a voxel is persistent if at least ⌈f·N⌉ scans occupy it (default f = 1: every scan).
///     A robot part is nearer than anything that could hide it and densely sampled, so its
///     voxels are occupied in every scan; scenery must then sit in the same 5 cm in every
///     scan. Measured on 8 simulated corridor scans per robot (σ = 30 mm) before step 4
///     existed: v = 0.10 m, f = 0.8 learned 24–38 k wall points (a wall beside a robot
///     driving along the corridor stays put in most scans), v = 0.10, f = 1: 4–7 k,
///     v = 0.05, f = 0.8: 1–3 k, v = 0.05, f = 1: none. With step 4, all four learn none; the
///     strictest pair is kept;
///  3. floor and ceiling are also fixed in the sensor frame when the robot drives on a level
///     floor, so they are taken out first, per scan: the floor is the plane (normal within
///     15° of +z, RANSAC, 5 cm inliers, refined by least squares) holding the most of the
///     points below the sensor by more than the margin m and at least 1 m from its axis
///     (beyond most robots' footprint, so a robot's top cannot outnumber it), the ceiling the
///     same above; points within m (default 0.10 m) of either plane are not counted. F and C
///     (getFloorLevel, getCeilingLevel) are the median heights of those planes at the axis;
///  4. a robot is compact and carries its scanner on top: a connected piece (26-neighbourhood)
///     of persistent voxels is followed on through the voxels occupied in at least half of
///     the scans (a wall goes on where it is sampled too sparsely to be in every scan; around
///     a robot part is free space or changing scenery). If it reaches beyond R, more than
///     0.5 m above the sensor (room for a camera or antenna mast) or to within 2m of the
///     ceiling, it is scenery that stayed put (a wall beside a robot driving straight along
///     it) and is left out; occupancy is counted out to 4R for this. A robot with parts
///     higher up: give its box;
///  5. the persistent voxels grown by one voxel in every direction are the learned region
///     (the noise tails of the robot's surfaces reach into the next voxel); a point within m
///     of F or C is never in it;
///  6. motion check: if more than half of the occupied voxels at R … 4R (floor and ceiling
///     bands left out) are persistent too, the scans did not move relative to each other and
///     nothing is learned (learn() returns false; getLearnMessage() says why).
/// At least M scans (setMinScans, default 6) are needed: with fewer, scenery that happens to sit
/// in the same voxels is learned too. Measured on simulated scans of three robots in both
/// scenes (σ = 30 mm): N = 2 learned 111–3251 scenery points (0.2–4.5 %), N = 3, 4, 6, 8, 16
/// none, with 98.7–100 % of the robot's points marked. M = 6 is twice the smallest clean
/// count, as margin for real routes that turn less than the simulated ones. A single scan has
/// nothing to learn from: learn() returns false and the learned part stays empty.
///
/// Errors: InputError naming the parameter for a box with min > max or non-finite corners,
/// a non-positive or non-finite size, fraction, range or margin.
class SelfHitRegion
{
public:
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;

  /// Box in the sensor frame; each min < max and all finite.
  void setBox(const Eigen::Vector3f& min, const Eigen::Vector3f& max);
  void clearBox() { has_box_ = false; }
  bool hasBox() const { return has_box_; }
  const Eigen::Vector3f& getBoxMin() const { return box_min_; }
  const Eigen::Vector3f& getBoxMax() const { return box_max_; }

  /// Cylinder about the up axis through the sensor: radius > 0, z_min < z_max, finite.
  void setCylinder(double radius, double z_min, double z_max);
  void clearCylinder() { has_cylinder_ = false; }
  bool hasCylinder() const { return has_cylinder_; }
  double getCylinderRadius() const { return has_cylinder_ ? cylinder_radius_ : 0.0; }
  double getCylinderZMin() const { return has_cylinder_ ? cylinder_z_min_ : std::nan(""); }
  double getCylinderZMax() const { return has_cylinder_ ? cylinder_z_max_ : std::nan(""); }

  /// Learning parameters (see the class comment); set them before learn().
  void setVoxelSize(double size);   ///< (0, 1] m, default 0.05
  double getVoxelSize() const { return voxel_size_; }
  void setPersistence(double fraction); ///< (0, 1], default 1
  double getPersistence() const { return persistence_; }
  void setMaxRange(double range);   ///< (0, 100] m, default 2.5
  double getMaxRange() const { return max_range_; }
  void setFloorMargin(double margin); ///< [0, 10] m, default 0.10
  double getFloorMargin() const { return floor_margin_; }
  void setMinScans(int scans); ///< ≥ 2, default 6
  int getMinScans() const { return min_scans_; }

  /// Learns the region from scans of one robot (replaces an earlier learned part). Returns
  /// false, learning nothing, for fewer than getMinScans() scans with points or scans that
  /// did not move.
  /// InputError for a null cloud (naming its position in the list).
  bool learn(const std::vector<Cloud::ConstPtr>& scans);
  void clearLearned();
  /// Why the last learn() learned what it did (one line).
  const std::string& getLearnMessage() const { return learn_message_; }
  /// Persistent voxels of the last learn() (before growing).
  std::size_t getPersistentVoxelCount() const { return persistent_count_; }
  /// Floor and ceiling levels of the last learn() along +z of the sensor frame (NaN: none).
  double getFloorLevel() const { return floor_level_; }
  double getCeilingLevel() const { return ceiling_level_; }
  /// Fraction of far voxels that were persistent in the last learn() (the motion check).
  double getStaticFraction() const { return static_fraction_; }
  bool hasLearned() const { return !learned_.empty(); }

  /// True if no part is set: contains() is false everywhere.
  bool empty() const { return !has_box_ && !has_cylinder_ && learned_.empty(); }
  /// d = point − sensor in the sensor frame; up = unit up axis (used by the cylinder only).
  bool contains(const Eigen::Vector3d& d, const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ()) const;

  /// Sets label artefact on the finite points of a labelled scan inside the region (sensor at
  /// the cloud's sensor_origin_, up +z); returns how many points it marked.
  std::size_t markArtefacts(pcl::PointCloud<PointXYZSemantic>& labelled) const;

private:
  std::int64_t voxelKey(const Eigen::Vector3d& d) const;
  bool inFloorOrCeilingBand(double height) const;

  bool has_box_ = false;
  Eigen::Vector3f box_min_ = Eigen::Vector3f::Zero(), box_max_ = Eigen::Vector3f::Zero();
  bool has_cylinder_ = false;
  double cylinder_radius_ = 0.0, cylinder_z_min_ = 0.0, cylinder_z_max_ = 0.0;

  double voxel_size_ = 0.05;
  double persistence_ = 1.0;
  double max_range_ = 2.5;
  double floor_margin_ = 0.10;
  int min_scans_ = 6;

  std::unordered_set<std::int64_t> learned_; ///< grown persistent voxels
  std::size_t persistent_count_ = 0;
  double floor_level_ = std::nan("");
  double ceiling_level_ = std::nan("");
  double static_fraction_ = 0.0;
  std::string learn_message_ = "nothing learned";
};
} // namespace pcl_semantic
