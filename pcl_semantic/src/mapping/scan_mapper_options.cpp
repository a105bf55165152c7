/// \file scan_mapper_options.cpp
/// ScanMapper's settings: the paper's preset, and setOptions handing each part its own.
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/scan_mapper.h>

#include <cmath>

namespace pcl_semantic
{
IcpSettings
ScanMapper::Options::defaultIcp()
{
  IcpSettings icp;
  icp.source_subset = SourceSubset{1, 1.0};
  return icp;
}

void
ScanMapper::Options::setMetric(ErrorMetric metric)
{
  icp.setMetric(metric);
  icp.source_subset = SourceSubset{1, 1.0}; // the mapper's: see defaultIcp
  if (metric == ErrorMetric::PointToPoint) { // see ScanMapper::Visibility, LocalMap
    visibility.cull_back_faces = false;
    local_map.median = false;
  }
  adaptive.final_max_distance =
      metric == ErrorMetric::PointToPlane ? DistanceSchedule::kPlaneFinal : DistanceSchedule::kWithoutGuessFinal;
}

ScanMapper::Options
ScanMapper::Options::paper(bool forest)
{
  Options options;
  options.setMetric(ErrorMetric::PointToPoint);
  options.icp.setPaperMethod(forest);
  options.adaptive.enabled = false; // the paper's schedule for every scan, predicted or not
  options.retry.enabled = false;    // one registration per scan, as the paper's
  options.loop_closure.enabled = false; // the paper's mapping has no loop search
  options.local_map.crop = false;     // the paper's metascan: all of it, every point
  options.local_map.voxel_size = 0.0;
  options.local_map.pairwise_anchor = false; // the prediction against the metascan
  return options;
}

void
ScanMapper::setOptions(const Options& options)
{
  if (options.voxel_size < 0 || !std::isfinite(options.voxel_size))
    throw InputError("ScanMapper: the reduction voxel size must be >= 0");
  if (options.icp.max_iterations < 1)
    throw InputError("ScanMapper: max_iterations must be >= 1");
  options.icp.validate();
  if (!(options.local_map.margin >= 0) || !std::isfinite(options.local_map.margin))
    throw InputError("ScanMapper: the local map margin must be >= 0");
  if (!(options.local_map.voxel_size >= 0) || !std::isfinite(options.local_map.voxel_size) ||
      (options.local_map.voxel_size > 0 && options.local_map.voxel_size < 1e-3))
    throw InputError("ScanMapper: the metascan voxel size must be 0 or >= 0.001 m");
  if (!records_.empty() && options.local_map.voxel_size != options_.local_map.voxel_size)
    throw InputError("ScanMapper: the metascan voxel size cannot change once scans are mapped");
  if (!(options.visibility.tolerance >= 0) || !std::isfinite(options.visibility.tolerance))
    throw InputError("ScanMapper: the visibility tolerance must be >= 0");
  if (!records_.empty() && options.visibility.cull_back_faces && !options_.visibility.cull_back_faces)
    throw InputError("ScanMapper: back-face culling cannot be switched on once scans are mapped");
  if (options.retry.iteration_factor < 1 || !(options.retry.jump_factor > 0) ||
      !(options.retry.margin >= 0) || !std::isfinite(options.retry.margin))
    throw InputError("ScanMapper: the retry iteration factor must be >= 1, the jump factor > 0 and the margin "
                     ">= 0");
  // Validates the adaptive settings and the schedule; the learnt prediction errors start afresh.
  schedules_.setOptions(options.adaptive, options.icp.schedule.steps());
  options_ = options;
  step_check_ = StepCheck({options.min_pairs, options.max_rms, options.min_overlap, options.retry.jump_factor,
                           options.retry.margin});
  visibility_ = SurfaceVisibility(options.visibility);
  metascan_.setOptions(options.local_map);
  labeller_.setOptions(options.elevation_offset, options.voxel_size, options.median_all_points);
}
} // namespace pcl_semantic
