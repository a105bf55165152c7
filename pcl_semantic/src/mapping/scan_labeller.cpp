#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/filters/elevation_offset.h>
#include <pcl_semantic/mapping/detail/scan_labeller.h>

#include <cmath>
#include <utility>

namespace pcl_semantic
{
namespace
{
/// `reduction` of `labelled` into `reduced`, the sensor pose left at PCL's default (the frame's
/// origin) as the mapper has always had it: pcl::Filter would copy the input's VIEWPOINT, which
/// the ICP's back-face check reads (point_to_plane_estimation.h), and the answers would change
/// for scans with one.
void
reduce(LabelPreservingReduction& reduction, const ScanLabeller::LabelledCloud& labelled,
       ScanLabeller::LabelledCloud& reduced)
{
  // Not owned: the filter holds the caller's cloud for this call only.
  reduction.setInputCloud(ScanLabeller::LabelledCloud::ConstPtr(&labelled, [](const void*) {}));
  reduction.filter(reduced);
  reduction.setInputCloud(nullptr);
  reduced.sensor_origin_ = Eigen::Vector4f::Zero();
  reduced.sensor_orientation_ = Eigen::Quaternionf::Identity();
}
} // namespace

ScanLabeller::ScanLabeller()
{
  map_reduction_.setVoxelSize(0.0);
  map_reduction_.setMedianFilter(true);
}

void
ScanLabeller::setOptions(double elevation_offset, double voxel_size, bool median_all_points)
{
  elevation_offset_ = elevation_offset;
  reduction_.setVoxelSize(voxel_size);
  // Without a voxel size the paper's "all points" rows: no median either, just usable points.
  reduction_.setMedianFilter(voxel_size > 0 || median_all_points);
}

ScanLabeller::LabelledCloud::Ptr
ScanLabeller::label(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, const std::string& name,
                    LabelledCloud& labelled, Counts& counts)
{
  pcl::PointCloud<pcl::PointXYZ>::ConstPtr input = scan;
  if (elevation_offset_ != 0.0) { // the scanner's floor cone out, before the labels see it
    pcl::PointCloud<pcl::PointXYZ>::Ptr corrected(new pcl::PointCloud<pcl::PointXYZ>);
    ElevationOffset::apply(*scan, elevation_offset_, *corrected);
    input = corrected;
  }
  Stopwatch stopwatch;
  classifier_.setInputCloud(input);
  try {
    classifier_.filter(labelled);
  }
  catch (const InputError& e) {
    throw InputError(name + ": " + e.what());
  }
  counts.classify_ms = stopwatch.elapsedMs();
  counts.label_counts = classifier_.getLabelCounts();
  for (const auto& p : labelled)
    counts.points += std::isfinite(p.x) ? 1 : 0;
  if (counts.points == 0)
    throw InputError(name + ": the scan has no valid (finite) points");

  stopwatch.restart();
  LabelledCloud::Ptr reduced(new LabelledCloud);
  reduce(reduction_, labelled, *reduced);
  counts.reduce_ms = stopwatch.elapsedMs();
  counts.reduced_points = reduced->size();
  return reduced;
}

ScanLabeller::LabelledCloud::ConstPtr
ScanLabeller::mapPoints(const LabelledCloud::Ptr& reduced, const LabelledCloud& labelled, bool median) const
{
  if (!median || reduction_.getMedianFilter())
    return reduced;
  LabelledCloud::Ptr filtered(new LabelledCloud); // raw points matched: a filtered map
  // A fresh filter with the map's settings: this is const, a filter's input and indices are not.
  LabelPreservingReduction median_only;
  median_only.setVoxelSize(map_reduction_.getVoxelSize());
  median_only.setMedianFilter(map_reduction_.getMedianFilter());
  median_only.setMedianJump(map_reduction_.getMedianJump());
  median_only.setProfileAxis(map_reduction_.getProfileAxis());
  reduce(median_only, labelled, *filtered);
  return filtered;
}

double
ScanLabeller::medianRange(const LabelledCloud& cloud, const Eigen::Vector3f& sensor)
{
  std::vector<double> ranges;
  ranges.reserve(cloud.size());
  for (const auto& p : cloud)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      ranges.push_back((p.getVector3fMap() - sensor).norm());
  return median(std::move(ranges));
}
} // namespace pcl_semantic
