#pragma once
/// \file back_face.h
/// Which side of a surface a sensor sees: the test the point-to-plane metric and the mapper's
/// visibility cull share.

#include <Eigen/Core>

#include <algorithm>

namespace pcl_semantic
{
/// How far `viewpoint` lies in front of the surface through `point` (normal `normal`, either
/// sign) as the sensor at `seen_from` that measured it saw it: its distance from the plane,
/// positive on `seen_from`'s side, negative behind the face (the side only the other face of a
/// thin wall is seen from).
template <typename Scalar>
inline Scalar
viewpointInFront(const Eigen::Matrix<Scalar, 3, 1>& point, const Eigen::Matrix<Scalar, 3, 1>& normal,
                 const Eigen::Matrix<Scalar, 3, 1>& seen_from, const Eigen::Matrix<Scalar, 3, 1>& viewpoint)
{
  const Scalar other = normal.dot(viewpoint - point);
  return normal.dot(seen_from - point) >= 0 ? other : -other;
}

/// Whether a sensor at `viewpoint` sees the face `seen_from` saw: it lies no more than
/// `tolerance` behind it (a grazing view still sees the face). A wall 10 cm thick has two
/// faces 10 cm apart with opposite normals; a scan taken on one side must not be paired with
/// the face only the other side sees.
template <typename Scalar>
inline bool
seesSameFace(const Eigen::Matrix<Scalar, 3, 1>& point, const Eigen::Matrix<Scalar, 3, 1>& normal,
             const Eigen::Matrix<Scalar, 3, 1>& seen_from, const Eigen::Matrix<Scalar, 3, 1>& viewpoint,
             Scalar tolerance)
{
  return viewpointInFront(point, normal, seen_from, viewpoint) >= -tolerance;
}

/// The same test as a weight that falls linearly from 1 (viewpoint on the face's side or in
/// its plane) to 0 (`tolerance` behind it): an ICP whose estimate moves the viewpoint across
/// a plane sees its pairs fade, not toggle, so it does not oscillate between two pair sets.
template <typename Scalar>
inline Scalar
sameFaceWeight(const Eigen::Matrix<Scalar, 3, 1>& point, const Eigen::Matrix<Scalar, 3, 1>& normal,
               const Eigen::Matrix<Scalar, 3, 1>& seen_from, const Eigen::Matrix<Scalar, 3, 1>& viewpoint,
               Scalar tolerance)
{
  const Scalar in_front = viewpointInFront(point, normal, seen_from, viewpoint);
  if (in_front >= 0)
    return Scalar(1);
  return tolerance > 0 ? std::max(Scalar(0), Scalar(1) + in_front / tolerance) : Scalar(0);
}
} // namespace pcl_semantic
