#pragma once
/// \file pose_graph.h
/// Pose-graph relaxation of a scan sequence with a closed loop (Ceres).

#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Spreads a loop's error over the sequence (the paper's [10] in pose-graph form, as 3DTK's
/// GraphSLAM and KISS-ICP's successors close loops): every pose at once, so that each edge's
/// measured relative pose holds as well as the others allow. Edges are the registered steps
/// and the loops' own ICP results. Each edge's error is weighed at its lever: the rotation in
/// radians, the translation over `lever` (m; the scans' median range), which is what a point at
/// that range moves by (AdaptiveThreshold::modelError's yardstick, the step checks' too). So
/// no edge has a σ of its own to tune, and a loop edge counts as a step does. Scan 0 keeps its
/// pose. Solved with Ceres (Debian's libceres-dev): Levenberg–Marquardt on poses as
/// translation + unit quaternion.
class PoseGraph
{
public:
  struct Edge
  {
    std::size_t older = 0, newer = 0;
    Eigen::Isometry3d newer_in_older = Eigen::Isometry3d::Identity(); ///< measured
    double lever = 1.0;                                               ///< m, > 0
  };

  struct Summary
  {
    bool converged = false;
    int iterations = 0;
    double initial_cost = 0.0, final_cost = 0.0;
    std::string report; ///< Ceres' one-line summary
  };

  /// The relaxed poses (map frame) from `poses`. Throws InputError for an edge naming a scan
  /// out of range, a non-positive lever, or fewer than two poses.
  static std::vector<Eigen::Isometry3d> relax(const std::vector<Eigen::Isometry3d>& poses,
                                              const std::vector<Edge>& edges, Summary* summary = nullptr);
};
} // namespace pcl_semantic
