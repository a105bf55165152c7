#pragma once
/// \file map_quality.h
/// How good a map is where no ground truth exists: how closely registered scans overlap
/// (the share of points with a partner within 5 cm, and their RMS), and how thick the floor
/// of the final map is (the spread of floor points about locally fitted planes).

#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// A partner farther than this is "not overlapping" (m): the paper's final d_max, so the
/// yardstick counts what the last ICP stage could pair.
constexpr double kOverlapDistance = 0.05;

/// How a source scan, moved onto a target, overlaps it.
struct PairOverlap
{
  std::size_t points = 0; ///< source points measured (finite; labelled: not artefact)
  std::size_t within = 0; ///< of which have a partner within max_distance
  double share = 0.0;     ///< within / points; 0 when nothing was measured
  double rms = 0.0;       ///< m, RMS distance of the `within` points to their partners; 0 if none
  /// False when no source point could be measured (say "not available", not 0 %).
  bool available() const { return points > 0; }
};

/// Label-blind overlap, as bench_real_pairs' yardstick: each finite source point, moved by
/// `source_to_target`, against its true nearest target point of any label (exact search).
PairOverlap
measureOverlap(const ApproximateKdTree<pcl::PointXYZ>& target, const pcl::PointCloud<pcl::PointXYZ>& source,
               const Eigen::Matrix4f& source_to_target, double max_distance = kOverlapDistance);

/// Same-label overlap, paired as the ICP pairs (pairSameLabel, exact search): each finite,
/// non-artefact source point against the nearest target point of its own label in `target`
/// (build it with artefacts excluded). A point whose label the target lacks counts as not
/// overlapping: what registration optimises is the measure.
PairOverlap
measureOverlap(const KdTreeForest<PointXYZSemantic>& target, const pcl::PointCloud<PointXYZSemantic>& source,
               const Eigen::Matrix4f& source_to_target, double max_distance = kOverlapDistance);

/// The same, building the target's forest (artefacts excluded).
PairOverlap
measureOverlap(const pcl::PointCloud<PointXYZSemantic>::ConstPtr& target,
               const pcl::PointCloud<PointXYZSemantic>& source, const Eigen::Matrix4f& source_to_target,
               double max_distance = kOverlapDistance);

/// Overlap of each scan with its predecessor in a registered sequence: entry i − 1 measures
/// scan i (source) against scan i − 1 (target), scans in their sensor frames, poses in the
/// map frame (e.g. ScanMapper::getLabelledScan and getPoses; the scans are only read during the
/// call). Throws InputError if the sizes differ or a scan is null.
std::vector<PairOverlap>
measureConsecutiveOverlaps(const std::vector<const pcl::PointCloud<PointXYZSemantic>*>& scans,
                           const std::vector<Eigen::Isometry3d>& poses, double max_distance = kOverlapDistance);

/// How the floor thickness is measured.
struct FloorThicknessOptions
{
  /// Cells of this size (m) in x-y each get their own plane: floors may be sloped or on
  /// several levels, and a misregistered map shows as a thick floor locally.
  double cell_size = 1.0;
  /// Fewer floor points and a cell is not fitted.
  std::size_t min_points = 50;
  /// Only points within this distance (m) of the cell's median height belong to its floor: a
  /// second level (a step, a ramp's other end) in the same cell is not its thickness.
  double gate = 0.10;
  /// A plane tilted more than this (degrees) is not a floor: the cell is not counted.
  double max_tilt_deg = 30.0;
  /// Keep each measured point's position and distance (FloorThickness::samples), for pictures.
  bool keep_samples = false;
};

/// One measured floor point: where it is, and its signed distance to its cell's plane.
struct FloorSample
{
  float x = 0, y = 0, z = 0;
  float distance = 0; ///< m, along the plane's upward normal
};

/// The floor's spread about its local planes. Per cell: a plane fitted to the cell's floor
/// points within `gate` of their median height (least squares, refitted to the points within
/// 3 robust σ = 3 · 1.4826 · MAD of the distances, until stable), then the signed distances of
/// all gated points to it: their RMS and their 5–95 % band (95th minus 5th percentile).
/// A 2 cm thick band (two layers 2 cm apart) reads as a 2 cm band; Gaussian noise of σ reads as
/// RMS σ and band 3.29 σ.
struct FloorThickness
{
  std::size_t floor_points = 0; ///< finite floor-labelled points of the cloud
  std::size_t points = 0;       ///< of which measured (in fitted cells, within the gate)
  std::size_t cells = 0;        ///< cells fitted
  std::size_t cells_skipped = 0; ///< cells with floor points but too few, too thin or too tilted
  double cell_size = 0;         ///< m, as measured with
  double median_cell_rms = 0;   ///< m, median over the cells of their RMS
  double median_cell_band = 0;  ///< m, median over the cells of their 5–95 % band: the thickness
  double pooled_rms = 0;        ///< m, RMS of all measured points' distances
  double pooled_p05 = 0, pooled_p95 = 0; ///< m, percentiles of all measured distances
  std::vector<FloorSample> samples; ///< with keep_samples only
  std::string why_not;          ///< why nothing was measured, when !available()

  bool available() const { return cells > 0; }
  /// The headline figure (m): median_cell_band.
  double thickness() const { return median_cell_band; }
};

/// Measures the floor thickness of a labelled cloud (e.g. the map) from its floor points.
/// Nothing measurable (no floor points, no cell with enough) is not an error: the result says
/// why in why_not. Throws InputError for options out of range.
FloorThickness
measureFloorThickness(const pcl::PointCloud<PointXYZSemantic>& cloud,
                      const FloorThicknessOptions& options = FloorThicknessOptions());
} // namespace pcl_semantic
