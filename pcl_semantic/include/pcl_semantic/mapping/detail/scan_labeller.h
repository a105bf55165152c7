#pragma once
/// \file scan_labeller.h
/// The mapper's label stage: a raw scan to its labelled points and the points it is matched with.

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>

#include <pcl/point_cloud.h>

#include <array>
#include <cstddef>
#include <string>

namespace pcl_semantic
{
/// The scanner's elevation offset out (ElevationOffset::apply), the labels (GradientClassifier),
/// the matching points (LabelPreservingReduction), and for the metascan the median-filtered
/// points where the scan is matched with raw ones (ScanMapper::LocalMap::median).
class ScanLabeller
{
public:
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  /// What labelling one scan found and cost.
  struct Counts
  {
    std::size_t points = 0;         ///< valid points of the scan
    std::size_t reduced_points = 0; ///< points used for matching
    std::array<std::size_t, kNumLabels> label_counts{};
    double classify_ms = 0.0, reduce_ms = 0.0;
  };

  ScanLabeller();
  /// `elevation_offset` (rad, 0: none), the reduction's `voxel_size` (0: all points) and its
  /// median filter with all points (ScanMapper::Options::median_all_points).
  void setOptions(double elevation_offset, double voxel_size, bool median_all_points);
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic>& classifier() { return classifier_; }

  /// Labels `scan` into `labelled` (full resolution) and returns its matching points. Throws
  /// InputError, naming the scan `name`, for a scan without finite points.
  LabelledCloud::Ptr label(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, const std::string& name,
                           LabelledCloud& labelled, Counts& counts);
  /// What the metascan takes of a scan: `reduced`, or with `median` where the matching points
  /// are raw, `labelled` median-filtered (the map is what every later scan pairs with).
  LabelledCloud::ConstPtr mapPoints(const LabelledCloud::Ptr& reduced, const LabelledCloud& labelled,
                                    bool median) const;
  /// Median distance of the finite points from `sensor` (m; 0 for none): the lever of a
  /// rotation error, what the mapper's d_max bounds and step checks weigh at.
  static double medianRange(const LabelledCloud& cloud, const Eigen::Vector3f& sensor);

private:
  double elevation_offset_ = 0.0;
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> classifier_;
  LabelPreservingReduction reduction_;
  LabelPreservingReduction map_reduction_; ///< LocalMap::median: all points, median-filtered
};
} // namespace pcl_semantic
