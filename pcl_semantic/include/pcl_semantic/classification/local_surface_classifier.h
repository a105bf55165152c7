#pragma once
/// \file local_surface_classifier.h
/// Floor / object / ceiling labels for clouds without scan structure (filtered, merged,
/// sub-sampled) from the slope of the local surface: the paper's gradient rule (Nüchter et
/// al. 2005, section 2) on a plane fitted to each point's neighbourhood instead of a profile.

#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/common/point_types.h>

#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace pcl_semantic
{
/// Labels every point of any cloud (organized or not), in the style of pcl::Filter:
/// setInputCloud(), setIndices(), parameter setters, filter(output).
///
/// Rule, per point p with unit up axis u:
///  1. neighbourhood N(p): the points within R(p) = max(r_k(p), 2·d_min), r_k(p) = distance to
///     the k-th nearest point (default k = 20, d_min = 2σ = 0.06 m), or a fixed radius
///     (setRadiusSearch). 2·d_min is the half-baseline of the organized path's central mode,
///     the scale at which the σ noise no longer decides the slope; r_k keeps enough points
///     for a plane where the cloud is sparse. k = 20: at R = 2·d_min = 4σ, a plane fitted to k
///     points with noise σ along its normal tilts by about 1/(2√k) rad = 6.4°, a third of τ.
///     The neighbours are the centroids of cubic cells of d_min/2 = σ (points closer than the
///     noise add nothing to the fit; a scan is densest near its sensor, where thousands of
///     points could lie within 2·d_min);
///  2. the surface normal n = eigenvector of the smallest eigenvalue of N(p)'s covariance
///     (PCA, as pcl::NormalEstimation). Within ±d_min (2σ) of a plane lie 95 % of its noisy
///     points; where the fitted plane holds fewer than 90 % of N(p), N(p) spans two surfaces
///     (an edge, a corner) and the point's plane is the one through p (within d_min) holding
///     the most of N(p): 64 planes through three neighbours each (a fixed pseudo-random
///     sequence per point, so results do not depend on threads; a surface holding 60 % of
///     N(p) is hit with probability 1 − (1 − 0.6³)⁶⁴ > 0.99999), refitted to the points it holds;
///  3. the slope β of the surface against the horizontal, cos β = |n·u|. As in the paper with
///     τ = 20°: β < τ → horizontal, otherwise object;
///  4. horizontal surfaces: facing up (n·u > 0 with n turned towards the sensor) → floor,
///     facing down → ceiling. Without a sensor position: the height rule below.
///
/// Sensor position, in this order:
///  - setSensorOrigin(o): used as given;
///  - otherwise the cloud's sensor_origin_ (a PCD file's VIEWPOINT; (0,0,0) when the file does
///    not say, which is also right for a scan in its own sensor frame), if it is plausible:
///    above the floor level F by more than one bin and, where a ceiling level C exists, below
///    it by more than one bin (levels: see the height rule). A sensor below its floor or above
///    its ceiling is not where the cloud was taken from;
///  - otherwise (or with setSensorOriginUnknown(true)) the position is unknown.
///
/// Height rule (sensor unknown): the heights h = p·u of the horizontal points go into a
/// histogram of 0.10 m bins, each bin counted with its two neighbours (a level floor seen
/// with σ ≤ 5 cm stays within them). A level is dominant if its count is at least 20 % of
/// the largest. F = the lowest dominant level, C = the highest one if C − F ≥ 1.0 m (a
/// sensor must fit between them), else there is no ceiling. A horizontal point is floor if
/// it is nearer to F than to C (h < (F + C) / 2), ceiling otherwise; without C every
/// horizontal point is floor. This is exact for floors and ceilings and for surfaces seen
/// from above in the lower half of the room and from below in the upper half; a table top
/// that lies above the sensor's height but below mid-height is labelled floor although the
/// sensor saw its underside (ceiling). Give the sensor position where it is known.
///
/// Artefact region: as in GradientClassifier, a SelfHitRegion in the sensor frame (empty by
/// default; learned, a robot box, or a cylinder about the up axis through the sensor): points
/// inside get label artefact and are left out of every neighbourhood. Applied only where the
/// sensor position is used.
///
/// Output: the input's size and layout (organized stays organized); x, y, z copied, label and
/// colour set. NaN points, points outside setIndices() and points whose neighbourhood has
/// fewer than 3 points keep label unknown. Only the points of setIndices() are classified
/// and only they are neighbours (as pcl::Filter uses only its indices); points outside them
/// are copied as they are, labelled unknown, as with pcl::Filter::setKeepOrganized(true).
///
/// Errors: InputError for no input, an empty cloud, or a parameter out of range.
template <typename PointIn, typename PointOut = PointXYZSemantic>
class LocalSurfaceClassifier : public pcl::PCLBase<PointIn>
{
public:
  using PointCloudIn = pcl::PointCloud<PointIn>;
  using PointCloudOut = pcl::PointCloud<PointOut>;
  using Ptr = std::shared_ptr<LocalSurfaceClassifier<PointIn, PointOut>>;
  using ConstPtr = std::shared_ptr<const LocalSurfaceClassifier<PointIn, PointOut>>;

  /// Where the floor/ceiling decision of the last filter() call came from.
  enum class SensorSource
  {
    Given,    ///< setSensorOrigin()
    Cloud,    ///< the cloud's sensor_origin_, found plausible
    Unknown   ///< height rule
  };

  LocalSurfaceClassifier() = default;

  /// τ in radians, 0 < τ < π/2 (default 20°).
  void setTau(double tau);
  double getTau() const { return tau_; }
  /// d_min in metres (> 0, default 0.06 = 2σ): sets the minimum neighbourhood radius 2·d_min.
  void setMinDistance(double d_min);
  double getMinDistance() const { return min_distance_; }
  /// Up axis in the cloud's frame (any non-zero length, normalized here; default +z).
  void setUpAxis(const Eigen::Vector3f& up);
  const Eigen::Vector3f& getUpAxis() const { return up_; }
  /// Sensor position in the cloud's frame; overrides the cloud's sensor_origin_.
  void setSensorOrigin(const Eigen::Vector3f& origin);
  /// Back to the default: the cloud's sensor_origin_ if plausible.
  void clearSensorOrigin() { origin_given_ = false; }
  bool hasSensorOrigin() const { return origin_given_; }
  const Eigen::Vector3f& getSensorOrigin() const { return origin_; }
  /// true: ignore every sensor position and use the height rule.
  void setSensorOriginUnknown(bool unknown) { origin_unknown_ = unknown; }
  bool getSensorOriginUnknown() const { return origin_unknown_; }
  /// k nearest neighbours for the adaptive radius, k ≥ 3 (default 20).
  void setKSearch(int k);
  int getKSearch() const { return k_; }
  /// Fixed neighbourhood radius in metres (> 0), or 0 (default) for the adaptive radius.
  void setRadiusSearch(double radius);
  double getRadiusSearch() const { return radius_; }
  /// Whether the artefact region is applied (default true; the default region is empty).
  void setArtefactRegionEnabled(bool enabled) { artefact_enabled_ = enabled; }
  bool getArtefactRegionEnabled() const { return artefact_enabled_; }
  /// The self-hit region (sensor frame), learned or given; replaces the current one.
  void setArtefactRegion(const SelfHitRegion& region) { artefact_region_ = region; }
  const SelfHitRegion& getArtefactRegion() const { return artefact_region_; }
  /// Artefact cylinder about the up axis through the sensor: radius > 0, z_min < z_max
  /// (heights along the up axis relative to the sensor), beside the region's other parts.
  void setArtefactRegion(double radius, double z_min, double z_max);
  /// The cylinder's parameters (radius 0 and NaN heights when none is set).
  double getArtefactRadius() const { return artefact_region_.getCylinderRadius(); }
  double getArtefactZMin() const { return artefact_region_.getCylinderZMin(); }
  double getArtefactZMax() const { return artefact_region_.getCylinderZMax(); }

  /// Labels the input cloud into output (the input's size and layout).
  void filter(PointCloudOut& output);

  /// Label of a horizontal-or-not surface from its normal n (any sign, unit length):
  /// object if |n·up| < cos τ; else floor if n·up · facing > 0, ceiling if < 0, where facing
  /// is the sign that turns n towards the sensor (+1 if n already points to it).
  static SemanticLabel labelFromNormal(const Eigen::Vector3f& n, const Eigen::Vector3f& up, double tau,
                                       float facing);

  /// Label counts of the last filter() call over the classified points (the indices).
  const std::array<std::size_t, kNumLabels>& getLabelCounts() const { return label_counts_; }
  SensorSource getSensorSource() const { return sensor_source_; }
  /// The sensor position used by the last filter() call (meaningless when Unknown).
  const Eigen::Vector3f& getSensorOriginUsed() const { return origin_used_; }
  /// Height rule levels of the last filter() call along the up axis (NaN where not found).
  double getFloorLevel() const { return floor_level_; }
  double getCeilingLevel() const { return ceiling_level_; }

  /// Histogram bin of the height rule (m), dominant fraction, minimum floor-ceiling distance.
  static constexpr double kLevelBin = 0.10;
  static constexpr double kDominantFraction = 0.20;
  static constexpr double kMinRoomHeight = 1.0;
  /// Candidate planes tried where no single plane fits a neighbourhood.
  static constexpr int kRobustTrials = 64;

protected:
  using pcl::PCLBase<PointIn>::input_;
  using pcl::PCLBase<PointIn>::indices_;

private:
  /// Finite indexed points not in the artefact region (when `origin` is used) go to `cloud`;
  /// artefact points are labelled in `output`.
  void collectPoints(PointCloudOut& output, const Eigen::Vector3f* origin,
                     pcl::PointCloud<pcl::PointXYZ>& cloud, std::vector<int>& source) const;
  /// PCA normal per point of `cloud` (NaN normal where fewer than 3 neighbours).
  void computeNormals(const pcl::PointCloud<pcl::PointXYZ>& cloud, std::vector<Eigen::Vector3f>& normals) const;
  /// Floor and ceiling levels of the height rule from the horizontal points.
  void findLevels(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std::vector<Eigen::Vector3f>& normals);
  bool isPlausibleOrigin(const Eigen::Vector3f& origin) const;
  /// A neighbourhood's points, gathered once per point in double (the plane fit, its
  /// check and the robust trials all read them, in the search's order).
  using Neighbourhood = std::vector<Eigen::Vector3d, Eigen::aligned_allocator<Eigen::Vector3d>>;
  /// PCA plane of the points nn: normal (smallest eigenvalue) and centroid.
  static void fitPlane(const Neighbourhood& nn, Eigen::Vector3d& normal, Eigen::Vector3d& centroid);
  /// Points of nn within d_min of the plane (normal, point).
  std::size_t countNear(const Neighbourhood& nn, const Eigen::Vector3d& normal, const Eigen::Vector3d& point) const;
  /// Normal of the plane through p that holds the most of nn, if more than the fitted plane
  /// (normal `fitted`, holding `held`); see computeNormals. `inliers`: scratch space.
  Eigen::Vector3d robustPlane(const Neighbourhood& nn, const Eigen::Vector3d& p, std::uint32_t seed,
                              const Eigen::Vector3d& fitted, std::size_t held, Neighbourhood& inliers) const;

  double tau_ = 20.0 * M_PI / 180.0;
  double min_distance_ = 0.06;
  Eigen::Vector3f up_ = Eigen::Vector3f::UnitZ();
  bool origin_given_ = false;
  bool origin_unknown_ = false;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  int k_ = 20;
  double radius_ = 0.0;
  bool artefact_enabled_ = true;
  SelfHitRegion artefact_region_; ///< empty by default: no robot assumed

  std::array<std::size_t, kNumLabels> label_counts_{};
  SensorSource sensor_source_ = SensorSource::Unknown;
  Eigen::Vector3f origin_used_ = Eigen::Vector3f::Zero();
  double floor_level_ = std::nan("");
  double ceiling_level_ = std::nan("");
};
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/classification/impl/local_surface_classifier.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternLocalSurfaceClassifier(In, Out)                                      \
  extern template class pcl_semantic::LocalSurfaceClassifier<In, Out>;
PCL_INSTANTIATE_PRODUCT(ExternLocalSurfaceClassifier,
                        (PCL_SEMANTIC_CLASSIFIER_INPUT_TYPES)(PCL_SEMANTIC_LABELLED_POINT_TYPES))
#endif
