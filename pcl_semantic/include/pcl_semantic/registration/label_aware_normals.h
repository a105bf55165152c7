#pragma once
/// \file label_aware_normals.h
/// The surface each target point lies on, from its label and its neighbours of the same label:
/// what the point-to-plane metric measures against.

#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <cmath>
#include <vector>

namespace pcl_semantic
{
/// A target point's surface: the unit normal and how far the metric may trust it.
struct SurfaceNormal
{
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  /// 1: a clean plane; 0: no plane (the point is matched point to point).
  float weight = 0.f;
};

/// How LabelAwareNormals finds the surfaces (not a template: IcpSettings holds it for every
/// point type).
struct LabelAwareNormalsOptions
{
  /// Edge of the finest patch (m). 0.25 m holds ~10–40 points of a 1° scan at 3–8 m and is
  /// flat on walls and floors; 0.5 m and 1 m catch the sparse far field.
  double voxel_size = 0.25;
  int levels = 3;
  int min_points = 6;
  double min_planarity = 0.5;
  double line_ratio = 0.01;
  double max_horizontal_tilt = 45.0 * M_PI / 180.0; ///< rad
  float horizontal_fallback_weight = 0.5f;
};


/// Normals for every point of a labelled cloud, in O(N).
///
/// The points of each label are binned into cubic patches (edge voxel_size, then 2× and 4× for
/// sparse regions), and a point takes the normal of the smallest patch around it that holds
/// min_points points of its label and is a plane: the smallest eigenvector of the patch's
/// covariance, with weight = planarity (λ₁ − λ₀)/λ₁ (λ₀ ≤ λ₁ ≤ λ₂), which is 1 for a flat patch
/// and falls towards 0 at corners and on clutter; a patch whose planarity is below
/// min_planarity, or that is a line (λ₁ < line_ratio·λ₂, e.g. one ring of a Velodyne), is no
/// plane. Binning per label keeps a wall's patch free of the floor at its foot, so the labels
/// give cleaner planes than geometry alone.
///
/// Floor and ceiling points are horizontal surfaces by their label (slope below τ): a fit that
/// tilts more than max_horizontal_tilt from the cloud's z axis, or no fit at all, gives them
/// the z axis with weight horizontal_fallback_weight. Object points without a plane get
/// weight 0. Non-finite points and artefacts get weight 0.
template <typename PointT>
class LabelAwareNormals
{
public:
  using Options = LabelAwareNormalsOptions;

  LabelAwareNormals() = default;
  explicit LabelAwareNormals(const Options& options) : options_(options) {}

  /// Throws InputError for voxel_size <= 0, levels < 1, min_points < 3, or ratios outside [0, 1].
  void setOptions(const Options& options);
  const Options& getOptions() const { return options_; }

  /// One SurfaceNormal per point of `cloud`, in its order.
  std::vector<SurfaceNormal>
  compute(const pcl::PointCloud<PointT>& cloud) const;

private:
  Options options_;
};
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/label_aware_normals.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternLabelAwareNormals(T) extern template class pcl_semantic::LabelAwareNormals<T>;
PCL_INSTANTIATE(ExternLabelAwareNormals, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
