#pragma once
/// \file label_preserving_reduction.h
/// Point reduction that keeps labels apart (the paper's "reduced points", after its ref. [10]).

#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/common/profile_axis.h>

#include <pcl/filters/filter.h>
#include <pcl/point_cloud.h>

#include <memory>

namespace pcl_semantic
{
/// Reduces a labelled scan in two steps, never mixing labels:
///  1. median filter of the range along each profile (organized input only, profiles along
///     setProfileAxis: columns, the scanner's vertical profiles, by default, or rows; window of
///     3 points, only where all three are valid, share the label and lie within `median_jump`
///     of each other): removes single-point range noise like ref. [10];
///  2. voxel reduction per label: all points of one label in one cube of `voxel_size` are
///     replaced by their centroid, carrying that label.
/// Unknown-label and NaN points are dropped (they are never matched). The output is
/// unorganized. voxel_size <= 0 skips step 2 (only drops unknown / NaN points).
///
/// A pcl::Filter: setInputCloud, then filter(output). As PCL's filters, the output takes the
/// input's header and sensor pose. setIndices selects the points reduced (in the order given:
/// a voxel's centroid is output where its first point comes); the median still reads each
/// point's profile neighbours from the whole organized input. getRemovedIndices stays empty,
/// as pcl::VoxelGrid's: a centroid replaces its points, none is removed one for one.
/// Throws InputError for no input (PCL's filter only logs), an empty input, an index outside
/// the input, or a non-finite voxel size.
class LabelPreservingReduction : public pcl::Filter<PointXYZSemantic>
{
public:
  using Cloud = pcl::PointCloud<PointXYZSemantic>;
  using Ptr = std::shared_ptr<LabelPreservingReduction>;
  using ConstPtr = std::shared_ptr<const LabelPreservingReduction>;

  LabelPreservingReduction() { filter_name_ = "LabelPreservingReduction"; }

  void setVoxelSize(double voxel_size) { voxel_size_ = voxel_size; }
  double getVoxelSize() const { return voxel_size_; }
  void setMedianFilter(bool enabled) { median_filter_ = enabled; }
  bool getMedianFilter() const { return median_filter_; }
  /// Largest distance between profile neighbours for the median (m, default 0.2).
  void setMedianJump(double jump) { median_jump_ = jump; }
  double getMedianJump() const { return median_jump_; }
  /// The profiles the median runs along (default Columns: what the mapper has always used).
  void setProfileAxis(ProfileAxis axis) { profile_axis_ = axis; }
  ProfileAxis getProfileAxis() const { return profile_axis_; }

  /// pcl::Filter::filter, throwing InputError when no input cloud is set.
  void filter(Cloud& output);

protected:
  void applyFilter(Cloud& output) override;

private:
  /// Step 1: `input` with each profile's ranges median-filtered (a copy when it does not apply).
  Cloud medianAlongProfiles(const Cloud& input) const;
  /// Step 2: one centroid per (voxel, label) of the selected points of `filtered`.
  void voxelCentroids(const Cloud& filtered, Cloud& output) const;

  double voxel_size_ = 0.1;
  bool median_filter_ = true;
  double median_jump_ = 0.2;
  ProfileAxis profile_axis_ = ProfileAxis::Columns;
};
} // namespace pcl_semantic
