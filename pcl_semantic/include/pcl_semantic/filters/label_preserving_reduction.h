#pragma once
/// \file label_preserving_reduction.h
/// Point reduction that keeps labels apart (the paper's "reduced points", after its ref. [10]).

#include <pcl_semantic/common/point_types.h>

#include <pcl/point_cloud.h>

namespace pcl_semantic
{
/// Reduces a labelled scan in two steps, never mixing labels:
///  1. median filter of the range along each vertical profile (organized input only,
///     window of 3 points, only where all three are valid, share the label and lie within
///     `median_jump` of each other): removes single-point range noise like ref. [10];
///  2. voxel reduction per label: all points of one label in one cube of `voxel_size` are
///     replaced by their centroid, carrying that label.
/// Unknown-label and NaN points are dropped (they are never matched). The output is
/// unorganized. voxel_size <= 0 skips step 2 (only drops unknown / NaN points).
class LabelPreservingReduction
{
public:
  using Cloud = pcl::PointCloud<PointXYZSemantic>;

  void setVoxelSize(double voxel_size) { voxel_size_ = voxel_size; }
  double getVoxelSize() const { return voxel_size_; }
  void setMedianFilter(bool enabled) { median_filter_ = enabled; }
  bool getMedianFilter() const { return median_filter_; }
  /// Largest distance between profile neighbours for the median (m, default 0.2).
  void setMedianJump(double jump) { median_jump_ = jump; }

  /// Throws InputError for an empty input or a non-finite voxel size.
  void reduce(const Cloud& input, Cloud& output) const;

private:
  double voxel_size_ = 0.1;
  bool median_filter_ = true;
  double median_jump_ = 0.2;
};
} // namespace pcl_semantic
