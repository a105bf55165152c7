// Open3D's ICP behind open3d_icp.h: the only translation unit that sees Open3D's headers.
#include "open3d_icp.h"

#include <pcl_semantic/common/stopwatch.h>

#include <stdexcept>

#ifdef PCL_SEMANTIC_HAVE_OPEN3D
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>
#include <open3d/Open3DConfig.h>

#include <map>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
namespace bench
{
namespace reg = open3d::pipelines::registration;

bool
open3dAvailable()
{
  return true;
}

std::string
open3dDescription()
{
  return std::string("Open3D ") + OPEN3D_VERSION;
}

struct Open3dIcp::Impl
{
  Objective objective;
  int threads;
  double normal_radius;
  int normal_neighbours;
  /// Mutable: point-to-plane (re-)estimates a target's normals in every align call.
  mutable std::map<int, open3d::geometry::PointCloud> clouds;

  /// Sets Open3D's OpenMP thread count for the lifetime of the guard.
  struct Threads
  {
    explicit Threads(int n)
    {
#ifdef _OPENMP
      saved = omp_get_max_threads();
      if (n > 0)
        omp_set_num_threads(n);
#else
      (void)n;
#endif
    }
    ~Threads()
    {
#ifdef _OPENMP
      omp_set_num_threads(saved);
#endif
    }
    int saved = 1;
  };

  open3d::geometry::PointCloud&
  cloud(int key) const
  {
    const auto it = clouds.find(key);
    if (it == clouds.end())
      throw std::logic_error("Open3dIcp: no cloud " + std::to_string(key));
    return it->second;
  }

  /// The target, with normals for point-to-plane (their time goes to `normals_ms`).
  const open3d::geometry::PointCloud&
  prepareTarget(int key, double& normals_ms) const
  {
    open3d::geometry::PointCloud& target = cloud(key);
    if (objective == Objective::PointToPlane) {
      const Stopwatch watch;
      target.EstimateNormals(open3d::geometry::KDTreeSearchParamHybrid(normal_radius, normal_neighbours), false);
      normals_ms = watch.elapsedMs();
    }
    return target;
  }

  reg::RegistrationResult
  icp(const open3d::geometry::PointCloud& source, const open3d::geometry::PointCloud& target, double max_distance,
      const Eigen::Matrix4d& init, int max_iterations) const
  {
    const reg::ICPConvergenceCriteria criteria(1e-6, 1e-6, max_iterations);
    if (objective == Objective::PointToPlane)
      return reg::RegistrationICP(source, target, max_distance, init, reg::TransformationEstimationPointToPlane(),
                                  criteria);
    return reg::RegistrationICP(source, target, max_distance, init, reg::TransformationEstimationPointToPoint(false),
                                criteria);
  }
};

Open3dIcp::Open3dIcp(Objective objective, int threads, double normal_radius, int normal_neighbours)
  : impl_(new Impl{objective, threads, normal_radius, normal_neighbours, {}})
{
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
}

Open3dIcp::~Open3dIcp() = default;

void
Open3dIcp::addCloud(int key, const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  open3d::geometry::PointCloud out;
  out.points_.reserve(cloud.size());
  for (const auto& p : cloud)
    out.points_.emplace_back(p.x, p.y, p.z);
  impl_->clouds[key] = std::move(out);
}

Open3dOutcome
Open3dIcp::align(int source, int target, const Eigen::Matrix4f& guess, const DistanceSchedule& schedule,
                 int max_iterations) const
{
  const Impl::Threads threads(impl_->threads);
  Open3dOutcome outcome;
  const auto& tgt = impl_->prepareTarget(target, outcome.normals_ms);
  const auto& src = impl_->cloud(source);
  Eigen::Matrix4d estimate = guess.cast<double>();
  const auto& steps = schedule.steps();
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const int end = schedule.isLast(s) ? max_iterations : std::min(max_iterations, steps[s + 1].first_iteration);
    const int budget = end - steps[s].first_iteration;
    if (budget <= 0)
      break;
    estimate = impl_->icp(src, tgt, steps[s].max_distance, estimate, budget).transformation_;
  }
  outcome.transform = estimate.cast<float>();
  return outcome;
}

Open3dOutcome
Open3dIcp::alignInstrumented(int source, int target, const Eigen::Matrix4f& guess, const DistanceSchedule& schedule,
                             int max_iterations, const ConvergenceRule& rule) const
{
  const Impl::Threads threads(impl_->threads);
  Open3dOutcome outcome;
  const auto& tgt = impl_->prepareTarget(target, outcome.normals_ms);
  const auto& src = impl_->cloud(source);
  Eigen::Matrix4d estimate = guess.cast<double>();
  std::size_t step = 0;
  double previous_mse = ConvergenceRule::kNoMse;
  int iteration = 0;
  for (; iteration < max_iterations; ++iteration) {
    const std::size_t now = schedule.stepAt(iteration, step);
    if (now != step) {
      step = now;
      previous_mse = ConvergenceRule::kNoMse;
    }
    const reg::RegistrationResult r = impl_->icp(src, tgt, schedule.maxDistance(step), estimate, 1);
    const Eigen::Matrix4d increment = r.transformation_ * estimate.inverse();
    estimate = r.transformation_;
    const double mse = r.inlier_rmse_ * r.inlier_rmse_;
    const auto verdict = rule.check(increment, mse, previous_mse, schedule.isLast(step));
    previous_mse = mse;
    if (verdict == ConvergenceRule::Verdict::Converged) {
      outcome.converged = true;
      ++iteration;
      break;
    }
    if (verdict == ConvergenceRule::Verdict::Advance) {
      ++step;
      previous_mse = ConvergenceRule::kNoMse;
    }
  }
  outcome.iterations = iteration;
  outcome.transform = estimate.cast<float>();
  return outcome;
}
} // namespace bench
} // namespace pcl_semantic

#else // no Open3D: the bench prints "not built" rows

namespace pcl_semantic
{
namespace bench
{
bool
open3dAvailable()
{
  return false;
}

std::string
open3dDescription()
{
  return "not built: Open3D not found";
}

struct Open3dIcp::Impl
{
};

Open3dIcp::Open3dIcp(Objective, int, double, int) {}
Open3dIcp::~Open3dIcp() = default;

void
Open3dIcp::addCloud(int, const pcl::PointCloud<pcl::PointXYZ>&)
{
  throw std::logic_error(open3dDescription());
}

Open3dOutcome
Open3dIcp::align(int, int, const Eigen::Matrix4f&, const DistanceSchedule&, int) const
{
  throw std::logic_error(open3dDescription());
}

Open3dOutcome
Open3dIcp::alignInstrumented(int, int, const Eigen::Matrix4f&, const DistanceSchedule&, int,
                             const ConvergenceRule&) const
{
  throw std::logic_error(open3dDescription());
}
} // namespace bench
} // namespace pcl_semantic
#endif
