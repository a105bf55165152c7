#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/detail/takes_part.h>
#include <pcl_semantic/mapping/global_relaxation.h>
#include <pcl_semantic/mapping/map_quality.h>
#include <pcl_semantic/mapping/pose_graph.h>
#include <pcl_semantic/mapping/detail/sequence_relaxation.h>
#include <pcl_semantic/registration/icp_align.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <unordered_map>

namespace pcl_semantic
{
SequenceRelaxation::Loop
SequenceRelaxation::registerLoop(const Scans& scans, const LoopClosure::Candidate& candidate, const Options& options,
                                 const IcpSettings& icp, const PreparedTarget<PointXYZSemantic>& older,
                                 const AdaptiveDistanceSchedule& schedules, const StepCheck& check) const
{
  const std::string& older_name = scans.names[candidate.older];
  const std::string& newer_name = scans.names[candidate.newer];
  const double newer_range = scans.median_ranges[candidate.newer];
  Loop loop;
  loop.candidate = candidate;
  const Eigen::Isometry3d start = scans.poses[candidate.older].inverse() * scans.poses[candidate.newer];
  // Off by up to the search radius: its 3σ, bounded by the range, halved to the final d_max.
  const std::vector<DistanceStep> schedule =
      schedules.coarseToFine(candidate.radius / 3, newer_range, options.final_max_distance);
  loop.first_max_distance = schedule.front().max_distance;
  IcpSettings settings = icp;
  settings.schedule = DistanceSchedule(schedule);
  settings.max_iterations = options.loop_max_iterations;
  Eigen::Matrix4f transform;
  loop.registration = alignToTarget(*(*scans.reduced)[candidate.newer], older, Eigen::Matrix4f(start.matrix().cast<float>()),
                                    settings, transform);
  Eigen::Isometry3d result(transform.cast<double>());
  result.linear() = Eigen::Quaterniond(result.rotation()).normalized().toRotationMatrix();
  loop.newer_in_older = result;
  loop.correction = AdaptiveThreshold::modelError(start.inverse() * result, newer_range);
  loop.open = loop.correction > kLoopOpen;
  const RegistrationResult& r = loop.registration;
  loop.close_share = r.source_points ? double(r.close_pairs) / r.source_points : 0.0;
  // Trusted as a step is (StepCheck: converged, enough pairs, small residual, overlap), and
  // moved no further than the drift the search allowed: beyond it, it found another place.
  // Not by its share within 5 cm: two views of a place from metres apart share few points
  // that close (Hannover1's loop, 7 m: 2-3 % against the steps' 21 %), right as the match is.
  for (const std::string& doubt : check.doubts(r, newer_name))
    loop.doubts.push_back("loop to " + older_name + ": " + doubt);
  if (loop.correction > candidate.radius)
    loop.doubts.push_back("loop to " + older_name + ": " + newer_name + " moved " +
                          StepCheck::fixed(loop.correction, 2) + " m (at its median range), beyond the " +
                          StepCheck::fixed(candidate.radius, 2) + " m searched");
  return loop;
}

bool
SequenceRelaxation::relax(const Scans& scans, const Options& options, const IcpSettings& icp,
                          const AdaptiveDistanceSchedule& schedules, const StepCheck& check,
                          std::vector<Eigen::Isometry3d>& out)
{
  relaxation_ = Relaxation();
  loops_.clear();
  const std::vector<Eigen::Isometry3d>& registered = scans.poses;
  const std::size_t n = registered.size();
  if (n < 3)
    return false;
  // Loops: each candidate registered; the accepted ones and the registered steps make a pose
  // graph, each edge weighed at the scans' median range.
  const auto weight = [&](std::size_t a, std::size_t b) {
    return std::max(0.5 * (scans.median_ranges[a] + scans.median_ranges[b]), 1.0);
  };
  std::vector<PoseGraph::Edge> graph;
  for (std::size_t i = 1; i < n; ++i)
    graph.push_back({i - 1, i, registered[i - 1].inverse() * registered[i], weight(i - 1, i)});
  // One PreparedTarget per older scan: the loops to one place share it.
  std::map<std::size_t, PreparedTarget<PointXYZSemantic>::ConstPtr> targets;
  for (const LoopClosure::Candidate& candidate : LoopClosure::find(registered, options.loop_closure)) {
    PreparedTarget<PointXYZSemantic>::ConstPtr& older = targets[candidate.older];
    if (!older)
      older = std::make_shared<const PreparedTarget<PointXYZSemantic>>((*scans.reduced)[candidate.older], icp);
    loops_.push_back(registerLoop(scans, candidate, options, icp, *older, schedules, check));
    if (loops_.back().closes()) {
      graph.push_back({candidate.older, candidate.newer, loops_.back().newer_in_older,
                       weight(candidate.older, candidate.newer)});
      ++relaxation_.loop_edges;
    }
  }
  if (!options.global_relaxation && relaxation_.loop_edges == 0)
    return false;
  std::vector<Eigen::Isometry3d> relaxed = registered;
  if (relaxation_.loop_edges > 0)
    relaxed = PoseGraph::relax(registered, graph);
  if (options.global_relaxation) { // LUM on the scans' own pairs, from where the loops put them
    GlobalRelaxation::Options lum;
    lum.iterations = options.relaxation_iterations;
    lum.pair_distance = options.pair_distance;
    lum.min_pairs = options.min_pairs;
    const auto edges = GlobalRelaxation::neighbourEdges(
        relaxed, static_cast<std::size_t>(std::max(1, options.loop_closure.min_scans_apart)));
    relaxed = GlobalRelaxation::relax(*scans.reduced, relaxed, edges, lum, &relaxation_.edges);
  }
  double moved = 0.0;
  for (std::size_t i = 1; i < n; ++i)
    moved += (relaxed[i].translation() - registered[i].translation()).norm();
  moved /= (n - 1);
  relaxation_.moved = moved;
  relaxation_.ran = true;
  out = std::move(relaxed);
  return true;
}

bool
SequenceRelaxation::propose(const Scans& scans, const std::vector<Eigen::Isometry3d>& relaxed)
{
  if (relaxed.size() != scans.poses.size())
    throw InputError("ScanMapper::consistency: one pose per scan expected");
  const std::vector<Consistency> measured = measure(scans, {&scans.poses, &relaxed}, 0.05);
  const Consistency& before = measured[0];
  const Consistency& after = measured[1];
  relaxation_.share_before = before.share;
  relaxation_.rms_before = before.rms;
  relaxation_.share_after = after.share;
  relaxation_.rms_after = after.rms;
  relaxation_.retained_before = before.retained;
  relaxation_.retained_after = after.retained;
  // Not worse: at least as much of each edge's own overlap retained on average (to a
  // thousandth: round-off and noise), and no larger RMS where it is the same.
  const double tolerance = 1e-3;
  relaxation_.kept = after.retained > before.retained + tolerance ||
                     (after.retained >= before.retained - tolerance && after.rms <= before.rms);
  return relaxation_.kept;
}

SequenceRelaxation::Consistency
SequenceRelaxation::consistency(const Scans& scans, const std::vector<Eigen::Isometry3d>& poses,
                                double distance) const
{
  if (poses.size() != scans.poses.size())
    throw InputError("ScanMapper::consistency: one pose per scan expected");
  return measure(scans, {&poses}, distance).front();
}

std::vector<SequenceRelaxation::Consistency>
SequenceRelaxation::measure(const Scans& scans, const std::vector<const std::vector<Eigen::Isometry3d>*>& pose_sets,
                            double distance) const
{
  const std::vector<LabelledCloud::Ptr>& reduced = *scans.reduced;
  // The pairs (consecutive scans, closed loops), and where each one's own registration put it.
  struct Pair
  {
    std::size_t older, newer;
    Eigen::Isometry3d registered;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 1; i < scans.poses.size(); ++i)
    pairs.push_back({i - 1, i, (*scans.registered_steps)[i]});
  for (const Loop& loop : loops_)
    if (loop.closes())
      pairs.push_back({loop.candidate.older, loop.candidate.newer, loop.newer_in_older});
  // The map-quality yardstick (measureOverlap, as measureConsecutiveOverlaps) on the matching
  // points: one forest per target scan, artefacts excluded.
  std::unordered_map<std::size_t, std::unique_ptr<KdTreeForest<PointXYZSemantic>>> forests;
  struct Sums
  {
    std::size_t points = 0, within = 0, compared = 0;
    double sum_sq = 0.0, retained = 0.0;
  };
  std::vector<Sums> sums(pose_sets.size());
  for (const Pair& pair : pairs) {
    auto& forest = forests[pair.older];
    if (!forest) {
      forest.reset(new KdTreeForest<PointXYZSemantic>());
      forest->setExcludedLabels(excludedLabels(false));
      forest->setInputCloud(reduced[pair.older]);
    }
    const PairOverlap best =
        measureOverlap(*forest, *reduced[pair.newer], pair.registered.matrix().cast<float>(), distance);
    for (std::size_t k = 0; k < pose_sets.size(); ++k) {
      const std::vector<Eigen::Isometry3d>& poses = *pose_sets[k];
      const Eigen::Isometry3d at_poses = poses[pair.older].inverse() * poses[pair.newer];
      const PairOverlap now = measureOverlap(*forest, *reduced[pair.newer], at_poses.matrix().cast<float>(), distance);
      Sums& s = sums[k];
      s.points += now.points;
      s.within += now.within;
      s.sum_sq += now.rms * now.rms * double(now.within);
      if (best.share > 0) {
        s.retained += now.share / best.share;
        ++s.compared;
      }
    }
  }
  std::vector<Consistency> out;
  for (const Sums& s : sums) {
    Consistency c;
    c.share = s.points ? double(s.within) / s.points : 0.0;
    c.rms = s.within ? std::sqrt(s.sum_sq / s.within) : 0.0;
    c.retained = s.compared ? s.retained / s.compared : 0.0;
    out.push_back(c);
  }
  return out;
}
} // namespace pcl_semantic
