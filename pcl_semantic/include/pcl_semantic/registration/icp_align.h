#pragma once
/// \file icp_align.h
/// The semantic ICP as one function, free of pcl::Registration (paper, section 3): a source
/// cloud against a PreparedTarget under IcpSettings.

#include <pcl_semantic/registration/detail/icp_hooks.h>
#include <pcl_semantic/registration/icp_settings.h>
#include <pcl_semantic/registration/prepared_target.h>
#include <pcl_semantic/registration/registration_result.h>

#include <pcl/point_cloud.h>

#include <Eigen/Core>

namespace pcl_semantic
{
/// Registers `source` against `target` from `guess` (source frame into target frame) and
/// writes the final transform into `transform`.
///
/// The source points taking part are the finite, non-artefact ones (unless
/// settings.match_artefacts) whose label has a target tree (PreparedTarget::pairable), fixed for
/// the whole run. The loop is IcpCore: each iteration pairs them, moved by the current
/// estimate, with their same-label nearest neighbours within the schedule's d_max, and
/// estimates the transform from the original points to their partners: point to point
/// E(R, t) = 1/N Σ ‖m_i − (R d_i + t)‖² (eq. 2, Arun's SVD or hooks.point_to_point), or the
/// robust point-to-plane step (PointToPlaneEstimation, the coarse steps point to point with
/// coarse_steps_point_to_point). The result has every field but build_ms (the target's:
/// PreparedTarget::buildMs).
///
/// Throws InputError for an empty source, a source without points that take part, a target
/// prepared under other target settings (PreparedTarget::fits), or invalid settings.
template <typename PointT, typename Scalar = float>
RegistrationResult
alignToTarget(const pcl::PointCloud<PointT>& source, const PreparedTarget<PointT>& target,
              const Eigen::Matrix<Scalar, 4, 4>& guess, const IcpSettings& settings,
              Eigen::Matrix<Scalar, 4, 4>& transform, const IcpHooks<PointT, Scalar>& hooks = IcpHooks<PointT, Scalar>());
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/icp_align.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternAlignToTarget(T)                                                                        \
  extern template pcl_semantic::RegistrationResult pcl_semantic::alignToTarget<T, float>(                              \
      const pcl::PointCloud<T>&, const pcl_semantic::PreparedTarget<T>&, const Eigen::Matrix<float, 4, 4>&,             \
      const pcl_semantic::IcpSettings&, Eigen::Matrix<float, 4, 4>&, const pcl_semantic::IcpHooks<T, float>&);
PCL_INSTANTIATE(ExternAlignToTarget, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
