#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/detail/back_face.h>
#include <pcl_semantic/registration/detail/block_sums.h>
#include <pcl_semantic/registration/point_to_plane_estimation.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pcl_semantic
{
namespace point_to_plane_detail
{
/// Σ over a block of pairs of the pieces of H = Σ g Jᵀ Ω J and b = Σ g Jᵀ Ω e. The isotropic
/// part c·JᵀJ (c = g (1 − w + ε)) depends on p only through 1, p and p pᵀ. Only the lower
/// triangles of the symmetric sums are kept (LDLT reads no more), column by column:
/// (0,0), (1,0), ..., (5,0), (1,1), ... The terms are the same products as the full
/// outer products', so the lower triangles have the same bits.
struct Sums
{
  double plane_h[21] = {}; ///< Σ g w a aᵀ, a = Jᵀ n = (p × n, n)
  double plane_b[6] = {};  ///< Σ g w (n·e) a
  double c = 0.0;
  double c_p[3] = {};
  double c_pp[6] = {}; ///< (0,0), (1,0), (2,0), (1,1), (2,1), (2,2)
  double c_p_cross_e[3] = {};
  double c_e[3] = {};
  double plane_pairs = 0.0; ///< the back-face guard's: pairs with a plane partner,
  double back_faces = 0.0;  ///< and the weight the fade took away

  void
  add(const Sums& o)
  {
    plane_pairs += o.plane_pairs;
    back_faces += o.back_faces;
    for (int k = 0; k < 21; ++k)
      plane_h[k] += o.plane_h[k];
    for (int k = 0; k < 6; ++k)
      plane_b[k] += o.plane_b[k];
    c += o.c;
    for (int k = 0; k < 3; ++k) {
      c_p[k] += o.c_p[k];
      c_p_cross_e[k] += o.c_p_cross_e[k];
      c_e[k] += o.c_e[k];
    }
    for (int k = 0; k < 6; ++k)
      c_pp[k] += o.c_pp[k];
  }
};

inline Eigen::Matrix3d
skew(const Eigen::Vector3d& v)
{
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
/// One pair, linearised about the current estimate (the factor: per-pair math, no sums).
struct PairTerms
{
  Eigen::Vector3d p;      ///< the source point moved by the current estimate, T_c d
  Eigen::Vector3d e;      ///< residual e = T_c d − m
  Eigen::Vector3d normal; ///< the partner's n
  double w;               ///< the partner's plane weight
  double along_normal;    ///< n·e
  double isotropic;       ///< 1 − w + ε
  double g;               ///< robust weight, times the back-face fade
};

/// The factor of pair (p = T_c d, m) on the partner's `surface`, its back-face fade `face`.
inline PairTerms
linearizePair(const Eigen::Vector3d& p, const Eigen::Vector3d& m, const SurfaceNormal& surface, double epsilon,
              double inv_kappa_sq, double face)
{
  PairTerms t;
  t.p = p;
  t.e = p - m;
  t.normal = surface.normal.cast<double>();
  t.w = surface.weight;
  t.along_normal = t.normal.dot(t.e);
  t.isotropic = 1.0 - t.w + epsilon;
  const double r_sq = t.w * t.along_normal * t.along_normal + t.isotropic * t.e.squaredNorm(); // eᵀ Ω e
  const double q = 1.0 + r_sq * inv_kappa_sq;
  t.g = face / (q * q); // Geman–McClure: ρ(r²) = r² / (1 + r²/κ²); back faces fade out
  return t;
}

/// The reduction: adds one pair's g Jᵀ Ω J and g Jᵀ Ω e pieces to `sums` (Sums' layout).
inline void
addPair(Sums& sums, const PairTerms& t)
{
  const Eigen::Vector3d& p = t.p;
  if (t.w > 0) {
    const Eigen::Vector3d p_cross_n = p.cross(t.normal);
    const double a[6] = {p_cross_n.x(), p_cross_n.y(), p_cross_n.z(), t.normal.x(), t.normal.y(), t.normal.z()};
    const double gw = t.g * t.w;
    const double gw_e = gw * t.along_normal;
    double gw_a[6];
    for (int k = 0; k < 6; ++k)
      gw_a[k] = gw * a[k];
    double* h_col = sums.plane_h;
    for (int j = 0; j < 6; ++j)
      for (int k = j; k < 6; ++k)
        *h_col++ += gw_a[k] * a[j]; // ((g w) a_k) a_j, as in (g w) a aᵀ, a = Jᵀ n = (p × n, n)
    for (int k = 0; k < 6; ++k)
      sums.plane_b[k] += gw_e * a[k];
  }
  const double c = t.g * t.isotropic; // the isotropic part c JᵀJ, c = g (1 − w + ε)
  sums.c += c;
  const double c_p[3] = {c * p.x(), c * p.y(), c * p.z()};
  for (int k = 0; k < 3; ++k)
    sums.c_p[k] += c_p[k];
  sums.c_pp[0] += c_p[0] * p.x();
  sums.c_pp[1] += c_p[1] * p.x();
  sums.c_pp[2] += c_p[2] * p.x();
  sums.c_pp[3] += c_p[1] * p.y();
  sums.c_pp[4] += c_p[2] * p.y();
  sums.c_pp[5] += c_p[2] * p.z();
  const Eigen::Vector3d p_cross_e = p.cross(t.e);
  for (int k = 0; k < 3; ++k) {
    sums.c_p_cross_e[k] += c * p_cross_e[k];
    sums.c_e[k] += c * t.e[k];
  }
}

/// H and b from the sums: H = Σ g w a aᵀ + Σ c JᵀJ, JᵀJ = [[|p|² I − p pᵀ, [p]×], [−[p]×, I]];
/// b likewise. The upper triangles are mirrored from the lower ones.
inline void
assembleSystem(const Sums& total, Eigen::Matrix<double, 6, 6>& h, Eigen::Matrix<double, 6, 1>& b)
{
  Eigen::Matrix<double, 6, 6> plane_h;
  for (int j = 0, k = 0; j < 6; ++j)
    for (int i = j; i < 6; ++i, ++k)
      plane_h(i, j) = plane_h(j, i) = total.plane_h[k];
  Eigen::Matrix3d c_pp;
  c_pp << total.c_pp[0], total.c_pp[1], total.c_pp[2], //
      total.c_pp[1], total.c_pp[3], total.c_pp[4],     //
      total.c_pp[2], total.c_pp[4], total.c_pp[5];
  const Eigen::Vector3d c_p(total.c_p[0], total.c_p[1], total.c_p[2]);
  h = plane_h;
  h.topLeftCorner<3, 3>() += c_pp.trace() * Eigen::Matrix3d::Identity() - c_pp;
  h.topRightCorner<3, 3>() += skew(c_p);
  h.bottomLeftCorner<3, 3>() -= skew(c_p);
  h.bottomRightCorner<3, 3>() += total.c * Eigen::Matrix3d::Identity();
  for (int k = 0; k < 6; ++k)
    b(k) = total.plane_b[k];
  for (int k = 0; k < 3; ++k) {
    b(k) += total.c_p_cross_e[k];
    b(3 + k) += total.c_e[k];
  }
}
} // namespace point_to_plane_detail

template <typename PointT, typename Scalar>
void
PointToPlaneEstimation<PointT, Scalar>::setOptions(const Options& options)
{
  if (!(options.point_weight >= 0) || !(options.kernel_ratio >= 0) || !(options.back_face_tolerance >= 0))
    throw InputError("PointToPlaneEstimation: point_weight, kernel_ratio and back_face_tolerance must be >= 0");
  if (!(options.max_back_face_share >= 0 && options.max_back_face_share <= 1))
    throw InputError("PointToPlaneEstimation: max_back_face_share must be in [0, 1]");
  options_ = options;
}

template <typename PointT, typename Scalar>
bool
PointToPlaneEstimation<PointT, Scalar>::normalEquations(const Cloud& source, const Cloud& target,
                                                        const std::vector<SurfaceNormal>& normals,
                                                        const pcl::Correspondences& pairs, const Matrix4& current,
                                                        double max_distance, Matrix6d& h, Vector6d& b) const
{
  using namespace point_to_plane_detail;
  const std::size_t n = pairs.size();
  if (n < 3)
    return false;
  const Eigen::Matrix3d rotation = current.template topLeftCorner<3, 3>().template cast<double>();
  const Eigen::Vector3d translation = current.template topRightCorner<3, 1>().template cast<double>();
  const double kappa = options_.kernel_ratio * max_distance;
  const double inv_kappa_sq = kappa > 0 && std::isfinite(kappa) ? 1.0 / (kappa * kappa) : 0.0;
  const double epsilon = options_.point_weight;

  // Back faces: the target's planes as its sensor saw them, against the source sensor's
  // current position (both in the target frame).
  const Eigen::Vector3d target_view = target.sensor_origin_.template head<3>().template cast<double>();
  const Eigen::Vector3d source_view =
      rotation * source.sensor_origin_.template head<3>().template cast<double>() + translation;
  const double tolerance = options_.back_face_tolerance;
  auto same_face = [&](const pcl::Correspondence& pair) { // 1: seen; 0: a back face
    const SurfaceNormal& surface = normals[pair.index_match];
    if (!(surface.weight > 0))
      return 1.0;
    const Eigen::Vector3d m = target[pair.index_match].getVector3fMap().template cast<double>();
    return sameFaceWeight<double>(m, surface.normal.template cast<double>(), target_view, source_view, tolerance);
  };
  // Sums in double, in fixed blocks (blockSums): the result does not depend on the thread count.
  // With `faces`, back faces fade out and the guard's counts are summed on the way.
  auto sum_pairs = [&](bool faces) {
    return blockSums<Sums>(n, threads_, [&](Sums& sums, std::size_t i) {
      const auto& pair = pairs[i];
      double face = 1.0;
      if (faces) {
        sums.plane_pairs += normals[pair.index_match].weight > 0;
        face = same_face(pair);
        sums.back_faces += 1.0 - face;
        if (face == 0)
          return;
      }
      const Eigen::Vector3d p =
          rotation * source[pair.index_query].getVector3fMap().template cast<double>() + translation;
      const Eigen::Vector3d m = target[pair.index_match].getVector3fMap().template cast<double>();
      addPair(sums, linearizePair(p, m, normals[pair.index_match], epsilon, inv_kappa_sq, face));
    });
  };
  Sums total = sum_pairs(options_.reject_back_faces);
  if (options_.reject_back_faces && total.back_faces > options_.max_back_face_share * total.plane_pairs)
    total = sum_pairs(false); // the viewpoints cannot be the sensors: every pair counts
  assembleSystem(total, h, b);
  return true;
}

template <typename PointT, typename Scalar>
void
PointToPlaneEstimation<PointT, Scalar>::estimate(const Cloud& source, const Cloud& target,
                                                 const std::vector<SurfaceNormal>& normals,
                                                 const pcl::Correspondences& pairs, const Matrix4& current,
                                                 double max_distance, Matrix4& updated) const
{
  updated = current;
  Matrix6d h;
  Vector6d b;
  if (!normalEquations(source, target, normals, pairs, current, max_distance, h, b))
    return;
  const Eigen::Matrix3d rotation = current.template topLeftCorner<3, 3>().template cast<double>();
  const Eigen::Vector3d translation = current.template topRightCorner<3, 1>().template cast<double>();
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
