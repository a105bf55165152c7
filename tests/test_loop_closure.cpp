#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/loop_closure.h>
#include <pcl_semantic/mapping/pose_graph.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl_semantic;

namespace
{
/// n poses around a circle of `radius` m, facing along it; the last one back at the first.
std::vector<Eigen::Isometry3d>
circle(int n, double radius)
{
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / (n - 1);
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(radius * std::sin(a), radius * (1 - std::cos(a)), 0.0);
    p.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    poses.push_back(p);
  }
  return poses;
}

/// The steps of `truth` each turned by `yaw_error` and pitched by `pitch_error` (rad): a drifting
/// registration, chained.
std::vector<Eigen::Isometry3d>
drifted(const std::vector<Eigen::Isometry3d>& truth, double yaw_error, double pitch_error)
{
  std::vector<Eigen::Isometry3d> poses{truth.front()};
  for (std::size_t i = 1; i < truth.size(); ++i) {
    Eigen::Isometry3d step = truth[i - 1].inverse() * truth[i];
    step.rotate(Eigen::AngleAxisd(yaw_error, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_error, Eigen::Vector3d::UnitY()));
    poses.push_back(poses.back() * step);
  }
  return poses;
}
} // namespace

TEST(LoopClosure, FindsTheNearestOlderScanWithinTheDriftRadius)
{
  const auto poses = drifted(circle(41, 10.0), 0.2 * M_PI / 180, 0.0); // a 63 m loop, ends ~2 m off
  LoopClosure::Options options;
  const auto found = LoopClosure::find(poses, options);
  ASSERT_FALSE(found.empty());
  for (const auto& c : found) {
    EXPECT_GE(c.newer - c.older, static_cast<std::size_t>(options.min_scans_apart));
    EXPECT_LE(c.distance, c.radius);
    EXPECT_GE(c.radius, options.min_radius);
    EXPECT_LE(c.radius, options.max_radius);
    EXPECT_GT(c.path, 2 * c.radius);
  }
  // The last scan comes back to the first ones; the nearest is taken.
  EXPECT_EQ(found.back().newer, 40u);
  EXPECT_LE(found.back().older, 2u);
  // At most one candidate per scan.
  for (std::size_t i = 1; i < found.size(); ++i)
    EXPECT_LT(found[i - 1].newer, found[i].newer);
}

TEST(LoopClosure, NoLoopOnAStraightPathOrWhenDisabled)
{
  std::vector<Eigen::Isometry3d> line;
  for (int i = 0; i < 40; ++i) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation().x() = 1.5 * i;
    line.push_back(p);
  }
  EXPECT_TRUE(LoopClosure::find(line, LoopClosure::Options()).empty());
  // Standing still is no loop either: the path between must be more than twice the radius.
  EXPECT_TRUE(LoopClosure::find(std::vector<Eigen::Isometry3d>(30, Eigen::Isometry3d::Identity()),
                                LoopClosure::Options()).empty());
  LoopClosure::Options off;
  off.enabled = false;
  EXPECT_TRUE(LoopClosure::find(circle(41, 10.0), off).empty());
}

TEST(PoseGraph, ALoopEdgeSpreadsTheLoopsErrorOverTheSteps)
{
  const auto truth = circle(41, 10.0);
  const auto chain = drifted(truth, 0.2 * M_PI / 180, 0.1 * M_PI / 180);
  std::vector<PoseGraph::Edge> edges;
  for (std::size_t i = 1; i < chain.size(); ++i)
    edges.push_back({i - 1, i, chain[i - 1].inverse() * chain[i], 5.0});
  // Without a loop edge the steps are all satisfied where they are: nothing moves.
  PoseGraph::Summary summary;
  const auto unchanged = PoseGraph::relax(chain, edges, &summary);
  for (std::size_t i = 0; i < chain.size(); ++i)
    EXPECT_LT((unchanged[i].translation() - chain[i].translation()).norm(), 1e-6) << i;
  // The loop edge: scan 40 measured in scan 0's frame as it truly is.
  edges.push_back({0, 40, truth[0].inverse() * truth[40], 5.0});
  const auto relaxed = PoseGraph::relax(chain, edges, &summary);
  EXPECT_TRUE(summary.converged) << summary.report;
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  const SequenceError before = evaluateSequence(chain, truth), after = evaluateSequence(relaxed, truth);
  EXPECT_GT(before.loop_end_m, 1.0);
  EXPECT_LT(after.loop_end_m, 0.05);
  EXPECT_LT(after.ate_m, before.ate_m / 5);
  EXPECT_TRUE(relaxed[0].isApprox(chain[0])); // scan 0 anchors the map
}

TEST(PoseGraph, BadEdgesAreRefusedNamingThem)
{
  const auto poses = circle(5, 3.0);
  EXPECT_THROW(PoseGraph::relax({poses[0]}, {}), InputError);
  EXPECT_THROW(PoseGraph::relax(poses, {{0, 7, Eigen::Isometry3d::Identity(), 1.0}}), InputError);
  EXPECT_THROW(PoseGraph::relax(poses, {{2, 2, Eigen::Isometry3d::Identity(), 1.0}}), InputError);
  EXPECT_THROW(PoseGraph::relax(poses, {{0, 1, Eigen::Isometry3d::Identity(), 0.0}}), InputError);
  try {
    PoseGraph::relax(poses, {{0, 7, Eigen::Isometry3d::Identity(), 1.0}});
  }
  catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scans 0 and 7 of 5"), std::string::npos) << e.what();
  }
}
