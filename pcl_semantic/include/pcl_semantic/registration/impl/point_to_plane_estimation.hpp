#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/point_to_plane_estimation.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
namespace point_to_plane_detail
{
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Σ over a block of pairs of the pieces of H = Σ g Jᵀ Ω J and b = Σ g Jᵀ Ω e. The isotropic
/// part c·JᵀJ (c = g (1 − w + ε)) depends on p only through 1, p and p pᵀ.
struct Sums
{
  Matrix6d plane_h = Matrix6d::Zero(); ///< Σ g w a aᵀ, a = Jᵀ n = (p × n, n)
  Vector6d plane_b = Vector6d::Zero(); ///< Σ g w (n·e) a
  double c = 0.0;
  Eigen::Vector3d c_p = Eigen::Vector3d::Zero();
  Eigen::Matrix3d c_pp = Eigen::Matrix3d::Zero();
  Eigen::Vector3d c_p_cross_e = Eigen::Vector3d::Zero();
  Eigen::Vector3d c_e = Eigen::Vector3d::Zero();

  void
  add(const Sums& o)
  {
    plane_h += o.plane_h;
    plane_b += o.plane_b;
    c += o.c;
    c_p += o.c_p;
    c_pp += o.c_pp;
    c_p_cross_e += o.c_p_cross_e;
    c_e += o.c_e;
  }
};

inline Eigen::Matrix3d
skew(const Eigen::Vector3d& v)
{
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
} // namespace point_to_plane_detail

template <typename PointT, typename Scalar>
void
PointToPlaneEstimation<PointT, Scalar>::setOptions(const Options& options)
{
  if (!(options.point_weight >= 0) || !(options.kernel_ratio >= 0))
    throw InputError("PointToPlaneEstimation: point_weight and kernel_ratio must be >= 0");
  options_ = options;
}

template <typename PointT, typename Scalar>
void
PointToPlaneEstimation<PointT, Scalar>::estimate(const Cloud& source, const Cloud& target,
                                                 const std::vector<SurfaceNormal>& normals,
                                                 const pcl::Correspondences& pairs, const Matrix4& current,
                                                 double max_distance, Matrix4& updated) const
{
  using namespace point_to_plane_detail;
  updated = current;
  const std::size_t n = pairs.size();
  if (n < 3)
    return;
  const Eigen::Matrix3d rotation = current.template topLeftCorner<3, 3>().template cast<double>();
  const Eigen::Vector3d translation = current.template topRightCorner<3, 1>().template cast<double>();
  const double kappa = options_.kernel_ratio * max_distance;
  const double inv_kappa_sq = kappa > 0 && std::isfinite(kappa) ? 1.0 / (kappa * kappa) : 0.0;
  const double epsilon = options_.point_weight;

  constexpr std::size_t kBlock = 4096;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<Sums> partial(blocks);
#ifdef _OPENMP
  const int threads = threads_ > 0 ? threads_ : omp_get_max_threads();
#endif
#pragma omp parallel for schedule(static) if (blocks > 1) num_threads(threads)
  for (std::ptrdiff_t b = 0; b < static_cast<std::ptrdiff_t>(blocks); ++b) {
    Sums& sums = partial[b];
    const std::size_t end = std::min(n, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i) {
      const auto& pair = pairs[i];
      const Eigen::Vector3d p =
          rotation * source[pair.index_query].getVector3fMap().template cast<double>() + translation;
      const Eigen::Vector3d e = p - target[pair.index_match].getVector3fMap().template cast<double>();
      const SurfaceNormal& surface = normals[pair.index_match];
      const Eigen::Vector3d normal = surface.normal.template cast<double>();
      const double w = surface.weight;
      const double along_normal = normal.dot(e);
      const double isotropic = 1.0 - w + epsilon;
      const double r_sq = w * along_normal * along_normal + isotropic * e.squaredNorm(); // eᵀ Ω e
      const double q = 1.0 + r_sq * inv_kappa_sq;
      const double g = 1.0 / (q * q); // Geman–McClure: ρ(r²) = r² / (1 + r²/κ²)
      if (w > 0) {
        Vector6d a;
        a << p.cross(normal), normal;
        sums.plane_h.noalias() += (g * w) * a * a.transpose();
        sums.plane_b += (g * w * along_normal) * a;
      }
      const double c = g * isotropic;
      sums.c += c;
      sums.c_p += c * p;
      sums.c_pp.noalias() += c * p * p.transpose();
      sums.c_p_cross_e += c * p.cross(e);
      sums.c_e += c * e;
    }
  }
  Sums total;
  for (const Sums& s : partial)
    total.add(s);

  // H = Σ g w a aᵀ + Σ c JᵀJ, JᵀJ = [[|p|² I − p pᵀ, [p]×], [−[p]×, I]]; b likewise.
  Matrix6d h = total.plane_h;
  h.template topLeftCorner<3, 3>() += total.c_pp.trace() * Eigen::Matrix3d::Identity() - total.c_pp;
  h.template topRightCorner<3, 3>() += skew(total.c_p);
  h.template bottomLeftCorner<3, 3>() -= skew(total.c_p);
  h.template bottomRightCorner<3, 3>() += total.c * Eigen::Matrix3d::Identity();
  Vector6d b = total.plane_b;
  b.template head<3>() += total.c_p_cross_e;
  b.template tail<3>() += total.c_e;

  const Eigen::LDLT<Matrix6d> ldlt(h);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
    return;
  const Vector6d delta = -ldlt.solve(b);
  if (!delta.allFinite())
    return;
  const Eigen::Vector3d omega = delta.template head<3>();
  const double angle = omega.norm();
  const Eigen::Matrix3d step_rotation =
      angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  Eigen::Matrix4d next = Eigen::Matrix4d::Identity();
  next.topLeftCorner<3, 3>() = step_rotation * rotation; // exp(δ)·T_c
  next.topRightCorner<3, 1>() = step_rotation * translation + delta.template tail<3>();
  updated = next.cast<Scalar>();
}
} // namespace pcl_semantic
