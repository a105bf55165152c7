#include <pcl_semantic/simulation/scene_primitives.h>
#include <pcl_semantic/common/errors.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace pcl_semantic
{
namespace
{
// Hits closer than this are treated as the ray starting on the surface (no hit).
constexpr double kMinHitDistance = 1e-9;

bool
allFinite(const Eigen::Vector3d& v) { return v.allFinite(); }
} // namespace

// ---------------------------------------------------------------------------- OrientedBox

OrientedBox::OrientedBox(const Eigen::Vector3d& center, const Eigen::Vector3d& half_extents,
                         const Eigen::Matrix3d& rotation)
: center_(center), half_extents_(half_extents), rotation_(rotation)
{
  if (!allFinite(center) || !allFinite(half_extents) || !rotation.allFinite())
    throw InputError("OrientedBox: non-finite centre, size or rotation");
  if ((half_extents.array() <= 0.0).any())
    throw InputError("OrientedBox: half extents must be > 0");
  const double orthogonality_error =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality_error > 1e-9 || rotation.determinant() < 0.0)
    throw InputError("OrientedBox: rotation is not a proper rotation matrix");
}

OrientedBox
OrientedBox::fromMinMax(const Eigen::Vector3d& corner_a, const Eigen::Vector3d& corner_b)
{
  const Eigen::Vector3d lo = corner_a.cwiseMin(corner_b);
  const Eigen::Vector3d hi = corner_a.cwiseMax(corner_b);
  return OrientedBox(0.5 * (lo + hi), 0.5 * (hi - lo));
}

OrientedBox
OrientedBox::standing(double x, double y, double base_z, double length, double width,
                      double height, double yaw)
{
  return OrientedBox({x, y, base_z + 0.5 * height}, {0.5 * length, 0.5 * width, 0.5 * height},
                     Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix());
}

bool
OrientedBox::intersectLocal(const Eigen::Vector3d& h, const Eigen::Vector3d& o,
                            const Eigen::Vector3d& d, double& distance,
                            Eigen::Vector3d& local_normal)
{
  // Slab method (Kay & Kajiya): the ray is inside the box for t in [t_near, t_far].
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int near_axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < -h[a] || o[a] > h[a])
        return false;  // parallel to the slab and outside it
      continue;
    }
    const double inv = 1.0 / d[a];
    double t0 = (-h[a] - o[a]) * inv;
    double t1 = (h[a] - o[a]) * inv;
    if (t0 > t1)
      std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      near_axis = a;
    }
    t_far = std::min(t_far, t1);
    if (t_near > t_far)
      return false;
  }
  // Origin inside (t_near <= 0) or box behind the ray: a solid seen from inside is no hit.
  if (near_axis < 0 || t_near <= kMinHitDistance)
    return false;
  distance = t_near;
  local_normal = Eigen::Vector3d::Zero();
  local_normal[near_axis] = d[near_axis] > 0.0 ? -1.0 : 1.0;  // entry face faces the ray
  return true;
}

bool
OrientedBox::intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                       RayHit& hit) const
{
  const Eigen::Vector3d o = rotation_.transpose() * (origin - center_);
  const Eigen::Vector3d d = rotation_.transpose() * direction;
  double t;
  Eigen::Vector3d n;
  if (!intersectLocal(half_extents_, o, d, t, n))
    return false;
  hit.distance = t;
  hit.normal = rotation_ * n;
  return true;
}

bool
OrientedBox::contains(const Eigen::Vector3d& p) const
{
  const Eigen::Vector3d q = rotation_.transpose() * (p - center_);
  return (q.cwiseAbs().array() <= half_extents_.array()).all();
}

double
OrientedBox::distanceToSolid(const Eigen::Vector3d& p) const
{
  const Eigen::Vector3d q = rotation_.transpose() * (p - center_);
  return (q.cwiseAbs() - half_extents_).cwiseMax(0.0).norm();
}

double
OrientedBox::distanceToSurface(const Eigen::Vector3d& p) const
{
  if (!contains(p))
    return distanceToSolid(p);
  const Eigen::Vector3d q = rotation_.transpose() * (p - center_);
  return (half_extents_ - q.cwiseAbs()).minCoeff();
}

Eigen::Vector3d
OrientedBox::normalNearest(const Eigen::Vector3d& p) const
{
  const Eigen::Vector3d q = rotation_.transpose() * (p - center_);
  // The face whose plane is nearest in units of the box frame (works inside and outside).
  int best_axis = 0;
  double best_gap = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double gap = std::abs(std::abs(q[a]) - half_extents_[a]);
    const bool within_face = [&] {
      for (int b = 0; b < 3; ++b)
        if (b != a && std::abs(q[b]) > half_extents_[b] + 1e-6)
          return false;
      return true;
    }();
    if (within_face && gap < best_gap) {
      best_gap = gap;
      best_axis = a;
    }
  }
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[best_axis] = q[best_axis] >= 0.0 ? 1.0 : -1.0;
  return rotation_ * n;
}

OrientedBox
OrientedBox::transformed(const Eigen::Isometry3d& transform) const
{
  return OrientedBox(transform * center_, half_extents_, transform.linear() * rotation_);
}

// ------------------------------------------------------------------------ VerticalCylinder

VerticalCylinder::VerticalCylinder(double x, double y, double base_z, double radius,
                                   double height)
: x_(x), y_(y), base_z_(base_z), radius_(radius), height_(height)
{
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(base_z) ||
      !std::isfinite(radius) || !std::isfinite(height))
    throw InputError("VerticalCylinder: non-finite parameter");
  if (radius <= 0.0 || height <= 0.0)
    throw InputError("VerticalCylinder: radius and height must be > 0 (got radius " +
                     std::to_string(radius) + ", height " + std::to_string(height) + ")");
}

double
VerticalCylinder::boundingRadius() const
{
  return std::sqrt(radius_ * radius_ + 0.25 * height_ * height_);
}

bool
VerticalCylinder::intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
                            RayHit& hit) const
{
  const double ox = origin.x() - x_;
  const double oy = origin.y() - y_;
  const double top_z = base_z_ + height_;
  const double r2 = radius_ * radius_;
  const double radial2 = ox * ox + oy * oy;
  if (radial2 <= r2 && origin.z() >= base_z_ && origin.z() <= top_z)
    return false;  // inside the solid

  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_normal = Eigen::Vector3d::UnitZ();

  // Side: |o_xy + t d_xy|^2 = r^2, entry root only (the exit root is inside the solid).
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 0.0) {
    const double b = ox * d.x() + oy * d.y();  // half of the linear coefficient
    const double c = radial2 - r2;
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double t = (-b - std::sqrt(disc)) / a;
      const double z = origin.z() + t * d.z();
      if (t > kMinHitDistance && z >= base_z_ && z <= top_z) {
        best = t;
        best_normal = Eigen::Vector3d(ox + t * d.x(), oy + t * d.y(), 0.0) / radius_;
      }
    }
  }
  // Caps: only the one facing the ray origin can be an entry face.
  if (d.z() != 0.0) {
    const bool from_above = origin.z() > top_z;
    const bool from_below = origin.z() < base_z_;
    if (from_above || from_below) {
      const double cap_z = from_above ? top_z : base_z_;
      const double t = (cap_z - origin.z()) / d.z();
      if (t > kMinHitDistance && t < best) {
        const double px = ox + t * d.x();
        const double py = oy + t * d.y();
        if (px * px + py * py <= r2) {
          best = t;
          best_normal = Eigen::Vector3d(0.0, 0.0, from_above ? 1.0 : -1.0);
        }
      }
    }
  }
  if (!std::isfinite(best))
    return false;
  hit.distance = best;
  hit.normal = best_normal;
  return true;
}

bool
VerticalCylinder::contains(const Eigen::Vector3d& p) const
{
  const double dx = p.x() - x_, dy = p.y() - y_;
  return dx * dx + dy * dy <= radius_ * radius_ && p.z() >= base_z_ && p.z() <= getTopZ();
}

double
VerticalCylinder::distanceToSolid(const Eigen::Vector3d& p) const
{
  const double radial = std::hypot(p.x() - x_, p.y() - y_);
  const double dr = std::max(radial - radius_, 0.0);
  const double dz = std::max({base_z_ - p.z(), p.z() - getTopZ(), 0.0});
  return std::hypot(dr, dz);
}

double
VerticalCylinder::distanceToSurface(const Eigen::Vector3d& p) const
{
  if (!contains(p))
    return distanceToSolid(p);
  const double radial = std::hypot(p.x() - x_, p.y() - y_);
  return std::min({radius_ - radial, p.z() - base_z_, getTopZ() - p.z()});
}

Eigen::Vector3d
VerticalCylinder::normalNearest(const Eigen::Vector3d& p) const
{
  const double dx = p.x() - x_, dy = p.y() - y_;
  const double radial = std::hypot(dx, dy);
  const double side_gap = std::abs(radial - radius_);
  const double top_gap = std::abs(p.z() - getTopZ());
  const double base_gap = std::abs(p.z() - base_z_);
  const bool within_height = p.z() >= base_z_ - 1e-6 && p.z() <= getTopZ() + 1e-6;
  const bool within_radius = radial <= radius_ + 1e-6;
  double best_gap = std::numeric_limits<double>::infinity();
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  if (within_height && radial > 0.0 && side_gap < best_gap) {
    best_gap = side_gap;
    n = Eigen::Vector3d(dx / radial, dy / radial, 0.0);
  }
  if (within_radius && top_gap < best_gap) {
    best_gap = top_gap;
    n = Eigen::Vector3d::UnitZ();
  }
  if (within_radius && base_gap < best_gap)
    n = -Eigen::Vector3d::UnitZ();
  return n;
}
} // namespace pcl_semantic
