#pragma once
/// \file scene_primitives.h
/// Solid primitives of a simulated scene with exact ray casting: oriented boxes (walls are
/// thin boxes, a ramp is a tilted box) and vertical cylinders (pillars, table legs, bins).
/// Both are small value types; a ray starting inside a solid reports no hit (the sensor is
/// never placed inside an obstacle).

#include <Eigen/Geometry>

namespace pcl_semantic
{
/// Nearest intersection of a ray with a primitive.
struct RayHit
{
  double distance = 0.0;            ///< ray parameter t of the hit (rays use unit directions: metres)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< outward unit normal of the surface hit
};

/// A solid box: centre, half extents along its own axes, and the rotation of its axes.
class OrientedBox
{
public:
  OrientedBox(const Eigen::Vector3d& center, const Eigen::Vector3d& half_extents,
              const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());

  /// Axis-aligned box between two corners (any order of the coordinates).
  static OrientedBox
  fromMinMax(const Eigen::Vector3d& corner_a, const Eigen::Vector3d& corner_b);

  /// Box of size (length x width x height) standing on z = base_z, centre (x, y), turned by
  /// yaw (radians) about the vertical axis.
  static OrientedBox
  standing(double x, double y, double base_z, double length, double width, double height,
           double yaw = 0.0);

  const Eigen::Vector3d& getCenter() const { return center_; }
  const Eigen::Vector3d& getHalfExtents() const { return half_extents_; }
  const Eigen::Matrix3d& getRotation() const { return rotation_; }

  /// Exact slab test in the box frame; origin and unit direction in the box's parent frame.
  bool
  intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, RayHit& hit) const;

  /// Slab test with origin and direction already expressed in the box's own (centred, axis
  /// aligned) frame; `normal` is returned in that frame too. Used by the simulator, which
  /// transforms the ray origin once per scan.
  static bool
  intersectLocal(const Eigen::Vector3d& half_extents, const Eigen::Vector3d& local_origin,
                 const Eigen::Vector3d& local_direction, double& distance,
                 Eigen::Vector3d& local_normal);

  /// True if p lies inside or on the box.
  bool
  contains(const Eigen::Vector3d& p) const;
  /// Euclidean distance from p to the box surface (from inside or outside).
  double
  distanceToSurface(const Eigen::Vector3d& p) const;
  /// Outward normal of the face nearest to p.
  Eigen::Vector3d
  normalNearest(const Eigen::Vector3d& p) const;
  /// Distance from p to the solid (0 inside).
  double
  distanceToSolid(const Eigen::Vector3d& p) const;
  /// Radius of the sphere about the centre that encloses the box.
  double
  boundingRadius() const { return half_extents_.norm(); }

  /// The box with its pose mapped by `transform` (rigid).
  OrientedBox
  transformed(const Eigen::Isometry3d& transform) const;

private:
  Eigen::Vector3d center_;
  Eigen::Vector3d half_extents_;
  Eigen::Matrix3d rotation_;   ///< columns: box axes in the parent frame
};

/// A solid upright cylinder with flat caps: axis through (x, y), from base_z to base_z + height.
class VerticalCylinder
{
public:
  VerticalCylinder(double x, double y, double base_z, double radius, double height);

  double getX() const { return x_; }
  double getY() const { return y_; }
  double getBaseZ() const { return base_z_; }
  double getTopZ() const { return base_z_ + height_; }
  double getRadius() const { return radius_; }
  double getHeight() const { return height_; }

  /// Exact: side (quadric) and both caps; origin and unit direction in the parent frame.
  bool
  intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, RayHit& hit) const;

  bool
  contains(const Eigen::Vector3d& p) const;
  double
  distanceToSurface(const Eigen::Vector3d& p) const;
  Eigen::Vector3d
  normalNearest(const Eigen::Vector3d& p) const;
  double
  distanceToSolid(const Eigen::Vector3d& p) const;
  Eigen::Vector3d
  boundingCenter() const { return {x_, y_, base_z_ + 0.5 * height_}; }
  double
  boundingRadius() const;

private:
  double x_, y_, base_z_, radius_, height_;
};
} // namespace pcl_semantic
