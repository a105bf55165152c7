#pragma once
/// \file global_relaxation.h
/// Global relaxation of a registered scan sequence (the paper's [10]) with pcl::registration::LUM.

#include <pcl_semantic/common/point_types.h>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include <cstddef>
#include <vector>

namespace pcl_semantic
{
/// Lu–Milios relaxation (pcl::registration::LUM, Borrmann et al.'s 6D form) of every scan's pose
/// at once. Each edge is a pair of scans and where one sits in the other's frame; its
/// correspondences are pairSameLabel's there (each point's nearest point of its own label within
/// Options::pair_distance, exact search, artefacts never paired), as the matching pairs them.
/// Scan 0 keeps its pose.
class GlobalRelaxation
{
public:
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  struct Edge
  {
    std::size_t older = 0, newer = 0;
    /// Scan `newer` in the frame of scan `older`: from the poses for neighbours, from the loop's
    /// own ICP for a loop edge.
    Eigen::Isometry3d newer_in_older = Eigen::Isometry3d::Identity();
  };

  struct Options
  {
    int iterations = 5;
    double pair_distance = 0.05; ///< m
    std::size_t min_pairs = 200; ///< an edge with fewer pairs is left out
  };

  /// Edges between every two scans at most `window` apart in the sequence, at `poses`.
  static std::vector<Edge> neighbourEdges(const std::vector<Eigen::Isometry3d>& poses, std::size_t window);

  /// The relaxed poses (map frame) of `scans` (sensor frames) from `poses`; `used` (if given)
  /// gets the number of edges that had min_pairs. Throws InputError for mismatched sizes.
  static std::vector<Eigen::Isometry3d> relax(const std::vector<LabelledCloud::Ptr>& scans,
                                              const std::vector<Eigen::Isometry3d>& poses,
                                              const std::vector<Edge>& edges, const Options& options,
                                              std::size_t* used = nullptr);
};
} // namespace pcl_semantic
