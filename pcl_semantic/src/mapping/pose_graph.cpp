#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/pose_graph.h>

#include <ceres/ceres.h>

#include <array>

namespace pcl_semantic
{
namespace
{
/// One edge's residual: the measured pose of scan b in scan a's frame against the estimate's,
/// translation over the lever, rotation as twice the quaternion error's vector part (radians).
struct RelativePoseError
{
  Eigen::Vector3d t_ab;
  Eigen::Quaterniond q_ab;
  double lever;

  template <typename T>
  bool
  operator()(const T* t_a, const T* q_a, const T* t_b, const T* q_b, T* residual) const
  {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> pa(t_a), pb(t_b);
    const Eigen::Map<const Eigen::Quaternion<T>> ra(q_a), rb(q_b);
    const Eigen::Quaternion<T> ra_inverse = ra.conjugate();
    const Eigen::Matrix<T, 3, 1> t_estimate = ra_inverse * (pb - pa);
    const Eigen::Quaternion<T> q_error = q_ab.template cast<T>().conjugate() * (ra_inverse * rb);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r.template head<3>() = (t_estimate - t_ab.template cast<T>()) / T(lever);
    r.template tail<3>() = T(2.0) * q_error.vec();
    return true;
  }
};
} // namespace

std::vector<Eigen::Isometry3d>
PoseGraph::relax(const std::vector<Eigen::Isometry3d>& poses, const std::vector<Edge>& edges, Summary* summary)
{
  if (poses.size() < 2)
    throw InputError("PoseGraph: at least two poses expected, got " + std::to_string(poses.size()));
  std::vector<std::array<double, 3>> translations(poses.size());
  std::vector<std::array<double, 4>> rotations(poses.size()); // x, y, z, w (Eigen's order)
  for (std::size_t i = 0; i < poses.size(); ++i) {
    Eigen::Map<Eigen::Vector3d>(translations[i].data()) = poses[i].translation();
    Eigen::Map<Eigen::Quaterniond>(rotations[i].data()) = Eigen::Quaterniond(poses[i].rotation()).normalized();
  }
  ceres::Problem problem;
  for (const Edge& e : edges) {
    if (e.older >= poses.size() || e.newer >= poses.size() || e.older == e.newer)
      throw InputError("PoseGraph: an edge between scans " + std::to_string(e.older) + " and " +
                       std::to_string(e.newer) + " of " + std::to_string(poses.size()));
    if (!(e.lever > 0.0))
      throw InputError("PoseGraph: an edge's lever must be positive");
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseError, 6, 3, 4, 3, 4>(new RelativePoseError{
        e.newer_in_older.translation(), Eigen::Quaterniond(e.newer_in_older.rotation()).normalized(), e.lever});
    problem.AddResidualBlock(cost, nullptr, translations[e.older].data(), rotations[e.older].data(),
                             translations[e.newer].data(), rotations[e.newer].data());
  }
  for (std::size_t i = 0; i < poses.size(); ++i)
    if (problem.HasParameterBlock(rotations[i].data()))
      problem.SetManifold(rotations[i].data(), new ceres::EigenQuaternionManifold);
  if (problem.HasParameterBlock(translations[0].data())) { // scan 0 anchors the map frame
    problem.SetParameterBlockConstant(translations[0].data());
    problem.SetParameterBlockConstant(rotations[0].data());
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.max_num_iterations = 100;
  options.logging_type = ceres::SILENT;
  options.num_threads = 1; // a few hundred poses: threads would cost more than they save
  ceres::Solver::Summary result;
  ceres::Solve(options, &problem, &result);
  if (summary) {
    summary->converged = result.termination_type == ceres::CONVERGENCE;
    summary->iterations = static_cast<int>(result.iterations.size());
    summary->initial_cost = result.initial_cost;
    summary->final_cost = result.final_cost;
    summary->report = result.BriefReport();
  }
  std::vector<Eigen::Isometry3d> relaxed(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    relaxed[i] = Eigen::Isometry3d::Identity();
    relaxed[i].linear() = Eigen::Map<const Eigen::Quaterniond>(rotations[i].data()).normalized().toRotationMatrix();
    relaxed[i].translation() = Eigen::Map<const Eigen::Vector3d>(translations[i].data());
  }
  return relaxed;
}
} // namespace pcl_semantic
