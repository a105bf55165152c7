#pragma once

#include <pcl_semantic/registration/detail/besl_mckay_acceleration.h>

namespace pcl_semantic
{
template <typename Scalar>
void
BeslMcKayAcceleration<Scalar>::start(const Matrix4& guess)
{
  previous_q_ = parameters(guess);
  previous_dq_.setZero();
}

template <typename Scalar>
typename BeslMcKayAcceleration<Scalar>::Matrix4
BeslMcKayAcceleration<Scalar>::update(const Matrix4& estimated)
{
  const Vector6d q = parameters(estimated);
  const Vector6d dq = q - previous_q_;
  previous_q_ = q;
  if (enabled_ && previous_dq_.norm() > 0 && dq.norm() > 0) {
    const double cos_between = dq.dot(previous_dq_) / (dq.norm() * previous_dq_.norm());
    const double ratio = dq.norm() / previous_dq_.norm();
    if (cos_between > std::cos(10.0 * M_PI / 180.0) && ratio < 1.0) {
      const double lambda = std::min(ratio / (1.0 - ratio), 10.0); // Σ r^k, capped
      const Matrix4 jumped = fromParameters(q + lambda * dq);
      previous_q_ = parameters(jumped);
      previous_dq_.setZero(); // the jump itself is no ICP step
      return jumped;
    }
  }
  previous_dq_ = dq;
  return estimated;
}

template <typename Scalar>
typename BeslMcKayAcceleration<Scalar>::Vector6d
BeslMcKayAcceleration<Scalar>::parameters(const Matrix4& m) const
{
  Vector6d q;
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(m.template topLeftCorner<3, 3>().template cast<double>()));
  q.template head<3>() = lever_ * aa.angle() * aa.axis();
  q.template tail<3>() = m.template topRightCorner<3, 1>().template cast<double>();
  return q;
}

template <typename Scalar>
typename BeslMcKayAcceleration<Scalar>::Matrix4
BeslMcKayAcceleration<Scalar>::fromParameters(const Vector6d& q) const
{
  Matrix4 m = Matrix4::Identity();
  const Eigen::Vector3d rv = q.template head<3>() / lever_;
  const double angle = rv.norm();
  const Eigen::Matrix3d r =
      angle > 0 ? Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  m.template topLeftCorner<3, 3>() = r.template cast<Scalar>();
  m.template topRightCorner<3, 1>() = q.template tail<3>().template cast<Scalar>();
  return m;
}
} // namespace pcl_semantic
