#pragma once
/// \file point_to_plane_estimation.h
/// One Gauss–Newton step of the robust point-to-plane metric (ErrorMetric::PointToPlane).

#include <pcl_semantic/registration/label_aware_normals.h>

#include <pcl/correspondence.h>
#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_semantic
{
/// PointToPlaneEstimation's settings (not a template: IcpSettings holds them for every point
/// type).
struct PointToPlaneOptions
{
  double point_weight = 0.01; ///< ε
  /// κ / d_max; 0 = no kernel (least squares). d_max/4 = 6 cm at the last d_max 0.25 m
  /// (README, "How the defaults were chosen").
  double kernel_ratio = 0.25;
  bool reject_back_faces = true;
  double back_face_tolerance = 0.1; ///< m: a sensor this close to a plane still sees it
  double max_back_face_share = 0.25; ///< above it the viewpoints are taken to be wrong
};


/// The transform that lowers E = Σ ρ(e_iᵀ Ω_i e_i), e_i = R d_i + t − m_i, over the pairs
/// (d_i source, m_i its partner), one Gauss–Newton step from the current estimate.
///
/// Ω_i = w n nᵀ + (1 − w + ε) I from the partner's SurfaceNormal (n, w): a clean plane (w = 1)
/// measures the distance along its normal, a point without a plane (w = 0) the full distance,
/// and ε (point_weight) keeps a small pull along the surface, so that a corridor whose walls
/// all face one way still fixes the motion along it. ρ is Geman–McClure's kernel with scale
/// κ = kernel_ratio · d_max (KISS-ICP ties it to its threshold the same way): each pair is
/// weighted g_i = 1 / (1 + r_i²/κ²)², so partners at occlusion edges and on clutter, whose
/// residual is as large as d_max, count little.
///
/// Back faces (reject_back_faces): a pair is left out when its partner's plane faces away
/// from the source sensor, i.e. the source sensor (source.sensor_origin_, moved by the current
/// estimate) lies back_face_tolerance or more behind the plane as the target sensor
/// (target.sensor_origin_) saw it; between the plane and that, its weight fades linearly
/// (sameFaceWeight), so that the estimate does not oscillate between two pair sets. Both faces of a thin wall lie within d_max
/// of each other; a scan that has passed through a door sees the other face, and without this
/// its points pulled it 2.5–3 cm back towards the face the target saw (corridor benchmark, lab
/// door). The viewpoints are PCL's sensor_origin_ (a PCD file's VIEWPOINT): a scan in its own
/// frame has it at the origin. If more than max_back_face_share of the plane pairs' weight would
/// be left out, the viewpoints cannot be the sensors (clouds in a map frame without a
/// VIEWPOINT), and no pair is left out.
///
/// Linearised about the current estimate T_c (p_i = T_c d_i): e_i(δ) ≈ e_i − [p_i]× ω + v, δ =
/// (ω, v), solved from (Σ g Jᵀ Ω J) δ = −Σ g Jᵀ Ω e, J_i = [−[p_i]×, I]; the new estimate is
/// exp(δ)·T_c. Sums in double, in fixed blocks, so the result does not depend on the thread count.
template <typename PointT, typename Scalar = float>
class PointToPlaneEstimation
{
public:
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;
  using Cloud = pcl::PointCloud<PointT>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  using Options = PointToPlaneOptions;

  PointToPlaneEstimation() = default;
  explicit PointToPlaneEstimation(const Options& options) { setOptions(options); }

  /// Throws InputError for a negative or NaN weight, ratio or tolerance, or a share outside [0, 1].
  void setOptions(const Options& options);
  const Options& getOptions() const { return options_; }
  /// Threads for the sums (0 = OpenMP default).
  void setNumberOfThreads(int threads) { threads_ = threads; }

  /// `normals[j]` is the surface of target point j. `updated` = `current` when fewer than 3
  /// pairs are given or the system is singular.
  void
  estimate(const Cloud& source, const Cloud& target, const std::vector<SurfaceNormal>& normals,
           const pcl::Correspondences& pairs, const Matrix4& current, double max_distance,
           Matrix4& updated) const;

  /// The Gauss–Newton system of one step, H δ = −b (H = Σ g Jᵀ Ω J, b = Σ g Jᵀ Ω e), as
  /// estimate() solves it: the isotropic part Σ c JᵀJ from the weighted moments Σ c, Σ c p,
  /// Σ c p pᵀ, only lower triangles accumulated (h is returned symmetric). False (h, b
  /// untouched) for fewer than 3 pairs.
  bool
  normalEquations(const Cloud& source, const Cloud& target, const std::vector<SurfaceNormal>& normals,
                  const pcl::Correspondences& pairs, const Matrix4& current, double max_distance, Matrix6d& h,
                  Vector6d& b) const;

private:
  Options options_;
  int threads_ = 0;
};
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/point_to_plane_estimation.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternPointToPlaneEstimation(T) extern template class pcl_semantic::PointToPlaneEstimation<T, float>;
PCL_INSTANTIATE(ExternPointToPlaneEstimation, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
