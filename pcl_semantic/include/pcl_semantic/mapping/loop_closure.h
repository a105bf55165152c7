#pragma once
/// \file loop_closure.h
/// Revisited places in a registered scan sequence: where a loop may close.

#include <Eigen/Geometry>

#include <cstddef>
#include <vector>

namespace pcl_semantic
{
/// Finds the places a sequence comes back to (the paper's global relaxation [10] needs the loop's
/// edges; 3DTK's GraphSLAM looks the same way, by distance): a scan and an older one, at least
/// Options::min_scans_apart back, whose registered positions lie within the distance the
/// sequence may have drifted on the way between them. The pair is a candidate only: the mapper
/// registers it by ICP, from the registered poses (possibly metres apart), and keeps the edge
/// only if that match is trusted (ScanMapper::finish).
class LoopClosure
{
public:
  struct Options
  {
    bool enabled = true;
    /// Scans closer in the sequence are neighbours, not a loop: the relaxation links them by
    /// their own overlap (ScanMapper::Options::relaxation_window uses the same count).
    int min_scans_apart = 10;
    /// Search radius: this share of the path between the two scans (a map that drifts
    /// 3.5 % of its path, Hannover1's without loops, still finds its start), at least
    /// min_radius (a sensor's own reach of a place) and at most max_radius (beyond it an ICP
    /// from the registered poses would not find the right match anyway: the loop ICP's first
    /// d_max is this radius, bounded by the scan's median range).
    double drift_share = 0.05;
    double min_radius = 2.0;  ///< m
    double max_radius = 10.0; ///< m
  };

  /// One candidate: scan `newer` may see the place of scan `older` (indices into the poses).
  struct Candidate
  {
    std::size_t older = 0, newer = 0;
    double distance = 0.0; ///< m between the registered positions
    double radius = 0.0;   ///< m, the search radius it lay within
    double path = 0.0;     ///< m travelled from older to newer
  };

  /// For each scan, the nearest older scan at least min_scans_apart back within its search
  /// radius (none if disabled). At most one per scan, so the cost per scan stays bounded as
  /// the sequence grows.
  static std::vector<Candidate> find(const std::vector<Eigen::Isometry3d>& poses, const Options& options);
};
} // namespace pcl_semantic
