#pragma once
/// \file gradient_classifier.h
/// Floor / object / ceiling labels for any cloud: the gradient along each vertical profile of
/// a scan (Nüchter et al. 2005, section 2) where the scan structure is there or can be
/// recovered, the slope of the local surface where it cannot.

#include <pcl_semantic/classification/local_surface_classifier.h>
#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/common/profile_axis.h>

#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pcl_semantic
{
/// Labels every point of a cloud, in the style of pcl::Filter: setInputCloud(), setIndices(),
/// parameter setters, filter(output). The output has the input's width, height and NaN points
/// (label unknown), so an organized scan stays organized. Which method labels a cloud is
/// chosen here (getMethod() says which was used):
///  - Profiles: an organized cloud, the paper's profile gradient below;
///  - RecoveredProfiles: an unorganized cloud whose scan grid can be recovered from its point
///    directions as seen from the sensor (recoverScanGrid: a single scan, shuffled or with
///    its NaNs dropped); the profile gradient on that grid;
///  - LocalSurface: any other cloud (filtered, merged, sub-sampled): the same τ rule on the
///    slope of the local surface (LocalSurfaceClassifier, which documents its defaults).
///
/// For point p_j of a vertical profile, in cylindrical coordinates about the scanner axis
/// through the sensor (r = distance from the axis, z = height along the up axis), the
/// gradient α is
///   tan α = (z_j − z_{j−k}) / (r_j − r_{j−k}),   α ∈ [−π/2, 3π/2),
/// with k ≥ 1 the smallest step back along the profile such that
///   sqrt((r_j − r_{j−k})² + (z_j − z_{j−k})²) > d_min,   d_min = 2σ,
/// and the label follows from α: floor α < τ, object τ ≤ α ≤ π − τ, ceiling α > π − τ.
///
/// Jump-edge segmentation comes first: a profile is split between consecutive valid points
/// p, q when ‖p − q‖ > jump_abs + jump_rel · min(‖p‖, ‖q‖) · steps (steps = index distance,
/// so NaN gaps widen the allowance; ranges from the sensor). Gradients are only taken inside
/// one segment.
///
/// Modes:
///  - Paper: the rule above exactly (backward difference over the first step beyond d_min).
///    The first points of a segment, which have no partner below them, use the first point
///    above beyond d_min instead (the same slope seen from the other end).
///  - Central (default), three changes measured with bench_classifier (see README):
///    1. ranges are averaged over ±1 profile neighbour of the segment before the gradient
///       (the noise lies along each ray; the beam angles are exact, so directions are kept);
///    2. the slope is taken between the nearest points beyond 2·d_min below AND above the
///       point (baseline ≥ 4·d_min), cutting the noise of α near the nadir, the zenith and
///       at grazing angles (the paper's Fig. 2a problem);
///    3. where the slope below and the slope above give different labels (an edge such as
///       wall/ceiling lies within the baseline) the point takes the label of the side that
///       looks the same at the paper's scale d_min.
///    One-sided at segment ends; segments too short for 2·d_min fall back to d_min.
/// Points of a segment in which no partner beyond d_min exists get label unknown.
///
/// Artefact region (label artefact: the robot's own body and scanner mount): a SelfHitRegion
/// in the sensor frame, empty by default, so that no robot loses real floor to a region
/// measured on another one (the former fixed Kurt3D cylinder, radius 0.40 m, −1.0…0.2 m,
/// labelled the floor around a lower scanner artefact). Learn it from the scans of a
/// sequence (SelfHitRegion::learn) or give the robot's box (setRobotBox), then
/// setArtefactRegion(region); setArtefactRegion(radius, z_min, z_max) still sets a cylinder
/// about the up axis. setArtefactRegionEnabled(false) switches the region off. Points in it are
/// labelled artefact and take no part in any gradient. The local-surface method applies it
/// only where the sensor position is known (see LocalSurfaceClassifier).
///
/// Sensor and up axis: the sensor is setSensorOrigin(), else the cloud's sensor_origin_ (the
/// PCD VIEWPOINT; (0,0,0), the sensor frame, when the file does not say); the up axis is +z
/// unless setUpAxis() says otherwise. On an organized scan they define the profiles' (r, z);
/// setSensorOriginUnknown(true) leaves an organized scan about the cloud's own origin and
/// makes an unorganized one skip the grid recovery and use the height rule.
///
/// Profile layout (documented default of the project): profiles are the columns of the
/// organized cloud (width = number of profiles) and the row index grows upwards (row 0 is the
/// lowest beam), as produced by the simulator, the yawing-scan organizer and the Velodyne
/// organizer. A 3DTK pitching scan has its profiles along the rows: setProfileAxis(Rows).
///
/// setIndices(): only the indexed points are labelled, and only they take part (as profile
/// points, grid points or neighbours), as pcl::Filter uses only its indices; the others are
/// copied with label unknown, as with pcl::Filter::setKeepOrganized(true), so output[i]
/// always belongs to input[i].
///
/// Errors: InputError for no input, an empty cloud, an index outside the cloud, or a
/// parameter out of range.
template <typename PointIn, typename PointOut = PointXYZSemantic>
class GradientClassifier : public pcl::PCLBase<PointIn>
{
public:
  using PointCloudIn = pcl::PointCloud<PointIn>;
  using PointCloudOut = pcl::PointCloud<PointOut>;
  using Ptr = std::shared_ptr<GradientClassifier<PointIn, PointOut>>;
  using ConstPtr = std::shared_ptr<const GradientClassifier<PointIn, PointOut>>;

  enum class Mode { Paper, Central };
  using ProfileAxis = pcl_semantic::ProfileAxis; ///< common/profile_axis.h, shared with the reduction
  /// The method that labelled the cloud of the last filter() call (see the class comment).
  enum class Method { None, Profiles, RecoveredProfiles, LocalSurface };

  GradientClassifier() = default;

  /// τ in radians, 0 < τ < π/2 (default 20°).
  void setTau(double tau);
  double getTau() const { return tau_; }
  /// Range noise σ in metres (default 0.03); sets d_min = 2σ.
  void setSigma(double sigma);
  double getSigma() const { return min_distance_ / 2.0; }
  /// d_min in metres directly (> 0).
  void setMinDistance(double d_min);
  double getMinDistance() const { return min_distance_; }
  void setMode(Mode mode) { mode_ = mode; }
  /// Central mode: average the range over ±half_window profile neighbours (same segment)
  /// before the gradient (default 1, measured with bench_classifier; 0 = off).
  void setRangeSmoothing(int half_window) { smoothing_ = std::max(0, half_window); }
  int getRangeSmoothing() const { return smoothing_; }
  Mode getMode() const { return mode_; }
  /// Jump-edge criterion parameters (see class comment): jump_abs ≥ 0 metres, jump_rel ≥ 0.
  void setJumpEdgeThreshold(double jump_abs, double jump_rel);
  double getJumpAbsolute() const { return jump_abs_; }
  double getJumpRelative() const { return jump_rel_; }
  void setProfileAxis(ProfileAxis axis) { profile_axis_ = axis; }
  ProfileAxis getProfileAxis() const { return profile_axis_; }
  /// True (default) if the index along a profile grows upwards.
  void setProfileIndexGrowsUp(bool up) { index_grows_up_ = up; }
  bool getProfileIndexGrowsUp() const { return index_grows_up_; }
  /// Whether the artefact region is applied (default true; the default region is empty).
  void setArtefactRegionEnabled(bool enabled) { artefact_enabled_ = enabled; }
  bool getArtefactRegionEnabled() const { return artefact_enabled_; }
  /// The self-hit region (sensor frame), learned or given; replaces the current one.
  void setArtefactRegion(const SelfHitRegion& region) { artefact_region_ = region; }
  const SelfHitRegion& getArtefactRegion() const { return artefact_region_; }
  /// Adds a robot box (sensor frame, min < max per axis) to the region.
  void setRobotBox(const Eigen::Vector3f& min, const Eigen::Vector3f& max);
  /// Artefact cylinder about the scanner axis: radius > 0, z_min < z_max (heights along the
  /// up axis relative to the sensor); kept beside the region's other parts.
  void setArtefactRegion(double radius, double z_min, double z_max);
  /// The cylinder's parameters (radius 0 and NaN heights when none is set).
  double getArtefactRadius() const { return artefact_region_.getCylinderRadius(); }
  double getArtefactZMin() const { return artefact_region_.getCylinderZMin(); }
  double getArtefactZMax() const { return artefact_region_.getCylinderZMax(); }

  /// Up axis in the cloud's frame (non-zero, normalized here; default +z).
  void setUpAxis(const Eigen::Vector3f& up) { local_.setUpAxis(up); }
  const Eigen::Vector3f& getUpAxis() const { return local_.getUpAxis(); }
  /// Sensor position in the cloud's frame; overrides the cloud's sensor_origin_.
  void setSensorOrigin(const Eigen::Vector3f& origin) { local_.setSensorOrigin(origin); }
  void clearSensorOrigin() { local_.clearSensorOrigin(); }
  /// true: no sensor position is trusted (see the class comment).
  void setSensorOriginUnknown(bool unknown) { local_.setSensorOriginUnknown(unknown); }
  /// Local-surface method: k nearest neighbours of the adaptive radius (≥ 3, default 20).
  void setKSearch(int k) { local_.setKSearch(k); }
  int getKSearch() const { return local_.getKSearch(); }
  /// Local-surface method: fixed radius in metres, 0 (default) = adaptive.
  void setRadiusSearch(double radius) { local_.setRadiusSearch(radius); }
  double getRadiusSearch() const { return local_.getRadiusSearch(); }
  /// Try to recover the scan grid of unorganized clouds (default true).
  void setScanGridRecovery(bool enabled) { grid_recovery_ = enabled; }
  bool getScanGridRecovery() const { return grid_recovery_; }

  /// Labels the input cloud into output (resized to the input's layout).
  void filter(PointCloudOut& output);
  /// Same as filter().
  void classify(PointCloudOut& output) { filter(output); }

  /// Label of a gradient angle α ∈ [−π/2, 3π/2) for threshold τ (the paper's three rules).
  static SemanticLabel labelFromGradient(double alpha, double tau);
  /// α = atan2(dz, dr) mapped into [−π/2, 3π/2).
  static double gradientAngle(double dz, double dr);

  /// Label counts of the last filter() call over the labelled points (the indices).
  const std::array<std::size_t, kNumLabels>& getLabelCounts() const { return label_counts_; }
  Method getMethod() const { return method_; }
  /// "profiles", "recovered profiles" or "local surface" ("none" before filter()).
  static const char* methodName(Method method);
  /// The local-surface classifier as used by the last filter() call: its sensor source and
  /// height-rule levels (LocalSurface method only).
  const LocalSurfaceClassifier<PointIn, PointOut>& getLocalSurfaceClassifier() const { return local_; }

protected:
  using pcl::PCLBase<PointIn>::input_;
  using pcl::PCLBase<PointIn>::indices_;

private:
  /// The valid, selected, non-artefact points of one profile, bottom-up, and their segments.
  struct Profile
  {
    std::vector<int> cloud_index, position, segment_start, segment_end;
    std::vector<double> r, z, smoothed_r, smoothed_z;
  };
  /// The sensor the organized path measures (r, z) from.
  Eigen::Vector3d profileOrigin() const;
  void classifyOrganized(const std::vector<char>& selected, PointCloudOut& output) const;
  void collectProfile(int profile, const std::vector<char>& selected, const Eigen::Vector3d& origin,
                      Profile& work, PointCloudOut& output) const;
  void segmentProfile(const Eigen::Vector3d& origin, Profile& work) const;
  void smoothProfile(Profile& work) const;
  void labelProfile(const Profile& work, PointCloudOut& output) const;
  /// Central mode's label of profile point m; Unknown where no partner exists.
  SemanticLabel centralLabel(const Profile& work, int m) const;
  /// Grid recovery and the profile path on the grid; false if no grid was found.
  bool classifyRecovered(const std::vector<char>& selected, PointCloudOut& output);
  void classifyLocalSurface(PointCloudOut& output);

  double tau_ = 20.0 * M_PI / 180.0;
  double min_distance_ = 0.06;
  Mode mode_ = Mode::Central;
  int smoothing_ = 1;
  double jump_abs_ = 0.10;
  double jump_rel_ = 0.15;
  ProfileAxis profile_axis_ = ProfileAxis::Columns;
  bool index_grows_up_ = true;
  bool artefact_enabled_ = true;
  SelfHitRegion artefact_region_; ///< empty by default: no robot assumed
  bool grid_recovery_ = true;
  LocalSurfaceClassifier<PointIn, PointOut> local_;
  Method method_ = Method::None;
  std::array<std::size_t, kNumLabels> label_counts_{};
};
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/classification/impl/gradient_classifier.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternGradientClassifier(In, Out)                                          \
  extern template class pcl_semantic::GradientClassifier<In, Out>;
PCL_INSTANTIATE_PRODUCT(ExternGradientClassifier,
                        (PCL_SEMANTIC_CLASSIFIER_INPUT_TYPES)(PCL_SEMANTIC_LABELLED_POINT_TYPES))
#endif
