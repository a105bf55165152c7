#pragma once
/// \file besl_mckay_acceleration.h
/// Besl & McKay's acceleration of ICP (1992, section IV-C).

#include <pcl/point_cloud.h>
#include <pcl/types.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace pcl_semantic
{
/// When consecutive updates of the 6D parameters q = (L·rotation vector, translation) point
/// the same way (within 10°) and shrink, ICP is creeping along a valley: jump ahead by the
/// geometric sum of the remaining steps, λ = r / (1 − r) with r = |dq| / |dq_prev|, capped at
/// 10. L (the RMS radius of the source) makes radians comparable to metres. The jump itself
/// is not an ICP step, so the next update is not compared with it. From a 5° start this cuts
/// ~170 iterations to ~26. Disabled, update() returns the estimate unchanged.
template <typename Scalar = float>
class BeslMcKayAcceleration
{
public:
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  /// `lever`: metres per radian, see leverOf().
  explicit BeslMcKayAcceleration(double lever = 1.0, bool enabled = true) : lever_(lever), enabled_(enabled) {}

  /// RMS distance of the points from the origin, at least 0.1 m.
  template <typename PointT>
  static double
  leverOf(const pcl::PointCloud<PointT>& cloud, const pcl::Indices& indices)
  {
    double radius_sq = 0.0;
    for (const auto i : indices)
      radius_sq += cloud[i].getVector3fMap().squaredNorm();
    return indices.empty() ? 0.1 : std::max(0.1, std::sqrt(radius_sq / indices.size()));
  }

  bool
  enabled() const { return enabled_; }

  /// Forget all updates; the next estimate is compared with `guess`.
  void
  start(const Matrix4& guess);

  /// Forget the last update (a new phase of the ICP, e.g. all points after the source subset).
  void
  restart() { previous_dq_.setZero(); }

  /// The estimator's new total transform in, the estimate to go on with out.
  Matrix4
  update(const Matrix4& estimated);

private:
  Vector6d
  parameters(const Matrix4& m) const;
  Matrix4
  fromParameters(const Vector6d& q) const;

  double lever_;
  bool enabled_;
  Vector6d previous_q_ = Vector6d::Zero();
  Vector6d previous_dq_ = Vector6d::Zero();
};
} // namespace pcl_semantic

// Out of line (explicitly instantiated), not inlined into the ICP loop: there GCC 12.2 at -O3
// (SLP vectorizer) made parameters() of a jumped estimate see its rotation before the rounding
// to Scalar (1e-9 relative; -O2 or -fno-tree-slp-vectorize gave the exact value).
#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/besl_mckay_acceleration.hpp>
#else
extern template class pcl_semantic::BeslMcKayAcceleration<float>;
extern template class pcl_semantic::BeslMcKayAcceleration<double>;
#endif
