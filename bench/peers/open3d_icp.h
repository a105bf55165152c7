#pragma once
/// \file open3d_icp.h
/// Open3D's ICP (point-to-point and point-to-plane, pipelines::registration::RegistrationICP)
/// as a benchmark peer. Open3D's headers stay inside open3d_icp.cpp; without Open3D (no
/// PCL_SEMANTIC_HAVE_OPEN3D) available() is false and every call throws std::logic_error.

#include <pcl_semantic/registration/convergence_rule.h>
#include <pcl_semantic/registration/distance_schedule.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace pcl_semantic
{
namespace bench
{
/// True when the bench was built with Open3D.
bool
open3dAvailable();
/// "Open3D 0.16.1", or "not built: Open3D not found" (for the table row).
std::string
open3dDescription();

/// What an Open3D run did.
struct Open3dOutcome
{
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  int iterations = -1;     ///< -1: not known (Open3D 0.16 does not report it)
  bool converged = false;  ///< only from alignInstrumented(): our rule, not Open3D's
  double normals_ms = 0.0; ///< point-to-plane: the target's normals (part of the pair's time)
};

/// One Open3D ICP variant on clouds converted once (the conversion is not timed, as the PCL
/// peers get their pcl::PointXYZ clouds ready-made).
class Open3dIcp
{
public:
  enum class Objective
  {
    PointToPoint,
    PointToPlane
  };

  /// `threads`: OpenMP threads for Open3D's correspondence search (0 = OpenMP default).
  /// Point-to-plane estimates the target's normals from up to `normal_neighbours` points
  /// within `normal_radius` (m), the same 20 neighbours GICP uses for its covariances.
  explicit Open3dIcp(Objective objective, int threads = 0, double normal_radius = 0.15,
                     int normal_neighbours = 20);
  ~Open3dIcp();
  Open3dIcp(const Open3dIcp&) = delete;
  Open3dIcp&
  operator=(const Open3dIcp&) = delete;

  /// Open3D's point cloud of `cloud`, kept for later align calls under index `key`.
  void
  addCloud(int key, const pcl::PointCloud<pcl::PointXYZ>& cloud);

  /// Open3D as it is: one RegistrationICP call per schedule step, chained through the guess,
  /// each with Open3D's own stopping rule (change of fitness and inlier RMSE below 1e-6) and
  /// the step's share of the iteration cap (the next step's first iteration minus this one's;
  /// the last step gets the rest). Normals of the target are estimated in the call (timed).
  Open3dOutcome
  align(int source, int target, const Eigen::Matrix4f& guess, const DistanceSchedule& schedule,
        int max_iterations) const;

  /// The same method one iteration per RegistrationICP call, so that iterations are counted
  /// and `rule` (our ConvergenceRule) decides convergence and moving on, as it does for every
  /// other method. Each call rebuilds Open3D's target tree: not for timing. The MSE the rule
  /// compares is Open3D's inlier RMSE² after each call.
  Open3dOutcome
  alignInstrumented(int source, int target, const Eigen::Matrix4f& guess, const DistanceSchedule& schedule,
                    int max_iterations, const ConvergenceRule& rule) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
} // namespace bench
} // namespace pcl_semantic
