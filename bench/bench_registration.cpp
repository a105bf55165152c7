// bench_registration: the paper's Table 1 on a simulated sequence, in paper mode and with the
// defaults, one row per setting that differs between them, and the peers, all in ONE run.
//
// Every consecutive scan pair of a simulated sequence is registered on its own (scan k is the
// source, scan k-1 the target, the initial guess is the odometry increment between them), by
// every method on the same points from the same guess, with the same d_max schedule (0.15 m
// for 15 iterations, then 0.05 m), the same cap (50 iterations) and the same epsilons (0.1 mm,
// 0.001 rad, relative MSE change 1e-6) as far as each method has them:
//  - ours in paper mode (setPaperPreset: plain approximate descent, no acceleration, no early
//    drop of d_max, no refinement, SVD), single tree and forest: Table 1's four rows;
//  - ours with the defaults, and one row for each default that is not the paper's (2 vs 1
//    thread, acceleration, early drop, leaf cache), changed alone;
//  - pcl::IterativeClosestPoint (FLANN; and with our ApproximateKdTree), GICP (the schedule
//    chained through align() calls), NDT (its own parameters), Open3D's point-to-point and
//    point-to-plane ICP.
// Scans are classified once (timed separately); artefact (label 4) and non-finite points are
// removed for every method, the peers get the same points as pcl::PointXYZ.  Times are the
// median over --repeat runs (methods interleaved, so load from other processes spreads over
// all of them).  Errors are those of each pair's relative pose against ground truth.
//
// Also: a whole 5-scan map (classification, reduction, registration) with ScanMapper.
#include "bench_support.h"
#include "peers/open3d_icp.h"
#include "peers/pcl_peers.h"

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <tool_support/command_line.h>

#include <pcl/console/print.h>

#include <csignal>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <tuple>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

using namespace pcl_semantic;
using namespace pcl_semantic::bench;
using Labelled = pcl::PointCloud<PointXYZSemantic>;
using Xyz = pcl::PointCloud<pcl::PointXYZ>;
using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;

namespace
{
const char* kUsage =
    "usage: bench_registration [--scene corridor|arena] [--scans N] [--seed S] [--repeat R]\n"
    "                          [--method-budget S] [--quick] [--ours-only] [--plane-sweep] [--wait-quiet LOAD]\n"
    "                          [--json FILE] [--md FILE] [--dat FILE]\n"
    "  Registers every consecutive pair of a simulated sequence (default corridor, 32 scans of\n"
    "  240 x 181 points, seed 1) with every method and prints markdown tables.\n"
    "  --repeat R       runs of the whole sequence per method, the median time is reported (5)\n"
    "  --method-budget S  a method is not run again once its runs took S seconds (default 60),\n"
    "                   so the slow peers are timed once; the table gives the runs per row\n"
    "  --quick          8 scans, 1 run\n"
    "  --ours-only      skip the peers\n"
    "  --plane-sweep    only the point-to-plane defaults and each of their values changed alone (1 thread)\n"
    "  --busy-core      only the defaults with another process spinning on one core (not pinned): 1 thread,\n"
    "                   2 threads and the default thread count (ThreadBudget), alternating, each --repeat\n"
    "                   times; and the last two on a quiet machine\n"
    "  --wait-quiet LOAD  first wait (up to 10 min) for the 1-minute load average to fall below LOAD\n"
    "  --json FILE      all numbers, per pair too\n"
    "  --md FILE        the tables as printed\n"
    "  --dat FILE       one line per method (time per pair, errors), gnuplot columns\n";

/// The command line, for the outputs' first line.
std::string g_command;

/// The schedule, cap and stopping rule every method gets as far as it has them.
const DistanceSchedule kSchedule({{0, 0.15}, {15, 0.05}});
constexpr int kMaxIterations = 50;
const ConvergenceRule kRule; // 0.1 mm, 0.001 rad, relative MSE change 1e-6, early drop on

/// One scan, ready for every method.
struct PreparedScan
{
  Labelled::Ptr all;     ///< finite, non-artefact, labelled
  Labelled::Ptr reduced; ///< label-preserving voxel reduction, non-artefact
  Xyz::Ptr all_xyz, reduced_xyz;
};

struct Pair
{
  int source = 0, target = 0;
  Eigen::Matrix4f guess;   ///< odometry increment: source frame -> target frame
  Eigen::Isometry3d truth; ///< ground-truth increment
};

/// What one method did on one pair.
struct Outcome
{
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  int iterations = 0;     ///< -1: the method does not say
  int subset_iterations = 0; ///< ours: of which on the source subset (SourceSubset)
  bool converged = false; ///< the convergence test passed (the iteration cap never counts)
  double build_ms = 0.0, search_ms = 0.0, estimation_ms = 0.0; ///< ours: where the time went
  double normals_ms = 0.0; ///< Open3D point-to-plane: the target's normals
};

/// One row of the table.
struct Method
{
  std::string points;  ///< "all" / "reduced"
  std::string name;    ///< row label
  std::string key;     ///< short id (plots, JSON)
  std::string differs; ///< what differs from the paper's method
  bool ours = false;
  std::string not_built; ///< non-empty: the peer is missing, the row says so
  std::function<Outcome(const Pair&)> run;
  /// Peers that do not count iterations in `run` (Open3D): an untimed run that does.
  std::function<Outcome(const Pair&)> count;
  // Results.
  std::vector<std::vector<double>> pair_ms;   ///< [run][pair]
  std::vector<std::vector<Outcome>> outcomes; ///< [run][pair]
  std::vector<Outcome> counted;               ///< of `count`, per pair
  double spent_ms = 0.0;
};

/// The prepared points of one point set.
struct PointSet
{
  std::string points; ///< "all" / "reduced"
  std::vector<Labelled::Ptr> labelled;
  std::vector<Xyz::Ptr> xyz;
};

/// Our ICP configured by `configure`, one object reused for all pairs.
Method
ourMethod(const PointSet& set, const std::string& name, const std::string& key, const std::string& differs,
          const std::function<void(Icp&)>& configure)
{
  auto icp = std::make_shared<Icp>();
  configure(*icp);
  Method m;
  m.points = set.points;
  m.name = name;
  m.key = key;
  m.differs = differs;
  m.ours = true;
  m.run = [icp, &set](const Pair& p) {
    icp->setInputSource(set.labelled[p.source]);
    icp->setInputTarget(set.labelled[p.target]);
    Labelled aligned;
    icp->align(aligned, p.guess);
    const RegistrationResult& r = icp->getResult();
    Outcome o;
    o.transform = icp->getFinalTransformation();
    o.iterations = r.iterations;
    o.subset_iterations = r.subset_iterations;
    o.converged = r.converged;
    o.build_ms = r.build_ms;
    o.search_ms = r.search_ms;
    o.estimation_ms = r.estimation_ms;
    return o;
  };
  return m;
}

/// Paper mode and defaults for one point set, and one row for each default that is not the
/// paper's, changed alone.
void
addOurMethods(const PointSet& set, std::vector<Method>& methods, const PointSet* paper_rule_labels)
{
  const std::string defaults = "defaults: ";
  auto paper = [](bool forest) { return [forest](Icp& icp) { setPaperPreset(icp, forest); }; };
  const std::string two = "2 threads (the paper: one Pentium IV)";
  methods.push_back(ourMethod(set, "paper mode: single approximate kd-tree", "paper-tree", two, paper(false)));
  methods.push_back(ourMethod(set, "paper mode: forest of approximate kd-trees", "paper-forest", two, paper(true)));
  methods.push_back(ourMethod(set, "paper mode: forest, 1 thread", "paper-forest-1t", "—", [](Icp& icp) {
    setPaperPreset(icp, true);
    icp.setNumberOfThreads(1);
  }));
  if (paper_rule_labels) // the paper exactly: its gradient rule too (the other rows share the default labels)
    methods.push_back(ourMethod(*paper_rule_labels, "paper mode: forest, 1 thread, the paper's gradient rule",
                                "paper-exact", "— (the paper's method: labels by its gradient rule too)", [](Icp& icp) {
                                  setPaperPreset(icp, true);
                                  icp.setNumberOfThreads(1);
                                }));
  const std::string all_extras =
      "point-to-plane metric (point to point in the first step), d_max 0.3 m for iterations 0..4 then 0.25 m, "
      "source subset (every 8th point until the last d_max settles), leaf cache, acceleration, early drop, 2 threads";
  methods.push_back(ourMethod(set, "defaults: forest", "default-forest", all_extras, [](Icp&) {}));
  methods.push_back(ourMethod(set, "defaults: single tree", "default-tree", all_extras,
                              [](Icp& icp) { icp.setSemantic(false); }));
  methods.push_back(ourMethod(set, "defaults, 1 thread", "default-1t", "source subset, leaf cache, acceleration, early drop",
                              [](Icp& icp) { icp.setNumberOfThreads(1); }));
  methods.push_back(ourMethod(set, "defaults, acceleration off", "default-noaccel", "source subset, leaf cache, early drop, 2 threads",
                              [](Icp& icp) { icp.setAcceleration(false); }));
  methods.push_back(ourMethod(set, "defaults, early drop off", "default-nodrop", "source subset, leaf cache, acceleration, 2 threads",
                              [](Icp& icp) { icp.setAdvanceOnConvergence(false); }));
  methods.push_back(ourMethod(set, "defaults, exact search", "default-exact", "exact search, source subset, acceleration, early drop, 2 threads",
                              [](Icp& icp) { icp.setSearchMode(Icp::SearchMode::Exact); }));
  methods.push_back(ourMethod(set, "defaults, source subset off (all points in every iteration)", "default-nosubset",
                              "point-to-plane metric (point to point in the first step), d_max 0.3 m for iterations "
                              "0..4 then 0.25 m, leaf cache, acceleration, early drop, 2 threads",
                              [](Icp& icp) { icp.setSourceSubset(SourceSubset{1, 1.0}); }));
  methods.push_back(ourMethod(set, "defaults, source subset off, 1 thread", "default-nosubset-1t",
                              "leaf cache, acceleration, early drop", [](Icp& icp) {
                                icp.setSourceSubset(SourceSubset{1, 1.0});
                                icp.setNumberOfThreads(1);
                              }));
  // The metric and its schedule, each changed alone.
  const std::string point_extras = "leaf cache, acceleration, early drop, 2 threads"; // no subset: SourceSubset
  methods.push_back(ourMethod(set, "defaults, point-to-point metric and the paper's schedule", "default-p2p", point_extras,
                              [](Icp& icp) { icp.setErrorMetric(ErrorMetric::PointToPoint); }));
  methods.push_back(ourMethod(set, "defaults, point-to-point metric, 1 thread", "default-p2p-1t",
                              "leaf cache, acceleration, early drop", [](Icp& icp) {
                                icp.setErrorMetric(ErrorMetric::PointToPoint);
                                icp.setNumberOfThreads(1);
                              }));
  methods.push_back(ourMethod(set, "defaults, point-to-plane in the first step too", "default-plane-all",
                              all_extras + " (no point-to-point step)",
                              [](Icp& icp) { icp.setCoarseStepsPointToPoint(false); }));
  methods.push_back(ourMethod(set, "defaults with the paper's schedule (0.15 m, then 0.05 m)", "default-paper-schedule",
                              "point-to-plane metric (point to point in the first step), source subset, " + point_extras,
                              [](Icp& icp) { icp.setMaxDistanceSchedule(paperDistanceSchedule()); }));
}

/// --plane-sweep: how the point-to-plane defaults were chosen, each value changed alone from the
/// defaults (1 thread, so the rows compare on a loaded machine).
void
addPlaneSweep(const PointSet& set, std::vector<Method>& methods)
{
  using Options = PointToPlaneEstimation<PointXYZSemantic, float>::Options;
  auto variant = [](std::vector<DistanceStep> steps, Options options, bool coarse_point_to_point) {
    return [=](Icp& icp) {
      icp.setNumberOfThreads(1);
      if (!steps.empty())
        icp.setMaxDistanceSchedule(steps);
      icp.setPointToPlaneOptions(options);
      icp.setCoarseStepsPointToPoint(coarse_point_to_point);
    };
  };
  const Options defaults;
  auto with = [&](double kernel_ratio, double point_weight) {
    Options o = defaults;
    o.kernel_ratio = kernel_ratio;
    o.point_weight = point_weight;
    return o;
  };
  const std::string one = "1 thread";
  methods.push_back(ourMethod(set, "sweep: defaults, 1 thread", "sweep-defaults", one, variant({}, defaults, true)));
  for (const double final_d : {0.05, 0.1, 0.15, 0.5})
    methods.push_back(ourMethod(set, "sweep: last d_max " + fmt(final_d, 2) + " m", "sweep-final-" + fmt(final_d, 2), one,
                                variant({{0, 0.3}, {5, final_d}}, defaults, true)));
  for (const double first : {0.15, 0.5})
    methods.push_back(ourMethod(set, "sweep: first d_max " + fmt(first, 2) + " m", "sweep-first-" + fmt(first, 2), one,
                                variant({{0, first}, {5, 0.25}}, defaults, true)));
  methods.push_back(ourMethod(set, "sweep: first step 15 iterations", "sweep-first-15", one,
                              variant({{0, 0.3}, {15, 0.25}}, defaults, true)));
  methods.push_back(ourMethod(set, "sweep: one step, d_max 0.25 m", "sweep-one-step", one,
                              variant({{0, 0.25}}, defaults, true)));
  methods.push_back(ourMethod(set, "sweep: first d_max 1 m, halved every 5 iterations", "sweep-first-1", one,
                              variant(DistanceSchedule::coarseToFine(1.0, 0.25, 5).steps(), defaults, true)));
  for (const double ratio : {0.0, 0.2, 0.5, 1.0})
    methods.push_back(ourMethod(set, "sweep: kernel scale " + fmt(ratio, 2) + " d_max" + (ratio == 0 ? " (no kernel)" : ""),
                                "sweep-kernel-" + fmt(ratio, 2), one, variant({}, with(ratio, defaults.point_weight), true)));
  for (const double weight : {0.0, 0.001, 0.1})
    methods.push_back(ourMethod(set, "sweep: point weight ε " + fmt(weight, 3), "sweep-eps-" + fmt(weight, 3), one,
                                variant({}, with(defaults.kernel_ratio, weight), true)));
  methods.push_back(ourMethod(set, "sweep: point to plane in the first step too", "sweep-plane-all", one,
                              variant({}, defaults, false)));
  // The source subset: its stride (shrunk to keep SourceSubset::kMinPoints) and epsilon scale.
  const SourceSubset subset_defaults;
  auto subset = [&](int stride, double scale) {
    return [=](Icp& icp) {
      variant({}, defaults, true)(icp);
      icp.setSourceSubset(SourceSubset{stride, scale});
    };
  };
  for (const int stride : {1, 2, 4, 16})
    methods.push_back(ourMethod(set,
                                "sweep: source subset stride " + std::to_string(stride) +
                                    (stride == 1 ? " (all points)" : stride == 16 ? " (at most points / 4096)" : ""),
                                "sweep-subset-" + std::to_string(stride), one, subset(stride, subset_defaults.epsilon_scale)));
  for (const double scale : {1.0, 3.0, 10.0})
    methods.push_back(ourMethod(set, "sweep: source subset epsilons x" + fmt(scale, 0), "sweep-subset-eps-" + fmt(scale, 0),
                                one, subset(subset_defaults.stride, scale)));
  // The two best single changes together.
  for (const double final_d : {0.15, 0.25})
    for (const double ratio : {0.08, 0.12, 0.16, 0.2, 0.27})
      methods.push_back(ourMethod(set, "sweep: last d_max " + fmt(final_d, 2) + " m and kernel scale " + fmt(ratio, 2) + " d_max",
                                  "sweep-final-" + fmt(final_d, 2) + "-kernel-" + fmt(ratio, 2), one,
                                  variant({{0, 0.3}, {5, final_d}}, with(ratio, defaults.point_weight), true)));
}

Method
peer(const PointSet& set, const std::string& name, const std::string& key, const std::string& differs)
{
  Method m;
  m.points = set.points;
  m.name = name;
  m.key = key;
  m.differs = differs;
  return m;
}

Outcome
fromPeer(const PeerOutcome& r)
{
  Outcome o;
  o.transform = r.transform;
  o.iterations = r.iterations;
  o.converged = r.converged;
  return o;
}

/// pcl::IterativeClosestPoint with FLANN and with our tree, GICP and NDT.
void
addPclMethods(const PointSet& set, std::vector<Method>& methods)
{
  auto scheduled = [&set](auto reg) {
    return [reg, &set](const Pair& p) {
      return fromPeer(pclScheduled(*reg, set.xyz[p.source], set.xyz[p.target], p.guess, kSchedule, kMaxIterations, kRule));
    };
  };
  auto icp = std::make_shared<CountingIcp>();
  setPclEpsilons(*icp, kRule);
  Method m = peer(set, "pcl::IterativeClosestPoint, FLANN", "pcl-icp", "exact search (FLANN), 1 thread, no labels");
  m.run = scheduled(icp);
  methods.push_back(std::move(m));

  auto ours_tree = std::make_shared<CountingIcp>();
  setPclEpsilons(*ours_tree, kRule);
  ours_tree->setSearchMethodTarget(std::make_shared<ApproximateKdTree<pcl::PointXYZ>>());
  m = peer(set, "pcl::IterativeClosestPoint + our ApproximateKdTree", "pcl-icp-ours", "1 thread, no labels");
  m.run = scheduled(ours_tree);
  methods.push_back(std::move(m));

  auto gicp = std::make_shared<CountingGicp>();
  setGicpEpsilons(*gicp, kRule);
  m = peer(set, "pcl::GeneralizedIterativeClosestPoint", "pcl-gicp",
           "plane-to-plane (20-neighbour covariances), exact search, 1 thread, no labels");
  m.run = scheduled(gicp);
  methods.push_back(std::move(m));

  auto ndt = std::make_shared<CountingNdt>();
  setNdtParameters(*ndt, kRule, kMaxIterations);
  m = peer(set, "pcl::NormalDistributionsTransform", "pcl-ndt",
           "NDT: 1 m cells, step 0.1 (PCL tutorial), no d_max schedule, 1 thread, no labels");
  m.run = [ndt, &set](const Pair& p) { return fromPeer(ndtAlign(*ndt, set.xyz[p.source], set.xyz[p.target], p.guess, kRule)); };
  methods.push_back(std::move(m));
}

/// Open3D's ICP, timed as it is and counted one iteration per call.
Method
open3dMethod(const PointSet& set, Open3dIcp::Objective objective, int threads,
             const DistanceSchedule& schedule = kSchedule, bool plane_schedule = false)
{
  const bool plane = objective == Open3dIcp::Objective::PointToPlane;
  const std::string name = std::string("Open3D RegistrationICP, point-to-") + (plane ? "plane" : "point") +
                           (threads == 1 ? ", 1 thread" : "") +
                           (plane_schedule ? ", our point-to-plane schedule (0.3 m, then 0.25 m)" : "");
  Method m = peer(set, name,
                  std::string("open3d-") + (plane ? "plane" : "point") + (threads == 1 ? "-1t" : "") +
                      (plane_schedule ? "-plane-schedule" : ""),
                  std::string(plane ? "point-to-plane (target normals, 20 neighbours within 0.15 m), " : "") +
                      (plane_schedule ? "d_max 0.3 m for 5 iterations, then 0.25 m, " : "") +
                      "exact search, stops on fitness / RMSE change < 1e-6, " +
                      (threads == 1 ? "1 thread" : "2 OpenMP threads") + ", no labels");
  if (!open3dAvailable()) {
    m.not_built = open3dDescription();
    return m;
  }
  auto icp = std::make_shared<Open3dIcp>(objective, threads);
  for (std::size_t k = 0; k < set.xyz.size(); ++k)
    icp->addCloud(static_cast<int>(k), *set.xyz[k]);
  auto convert = [](const Open3dOutcome& r) {
    Outcome o;
    o.transform = r.transform;
    o.iterations = r.iterations;
    o.converged = r.converged;
    o.normals_ms = r.normals_ms;
    return o;
  };
  m.run = [icp, convert, schedule](const Pair& p) {
    return convert(icp->align(p.source, p.target, p.guess, schedule, kMaxIterations));
  };
  m.count = [icp, convert, schedule](const Pair& p) {
    return convert(icp->alignInstrumented(p.source, p.target, p.guess, schedule, kMaxIterations, kRule));
  };
  return m;
}

/// The simulated sequence, classified and reduced.
struct Sequence
{
  std::vector<SimulatedScan> scans;
  PointSet all{"all", {}, {}}, reduced{"reduced", {}, {}};
  /// The same points as `all`, labelled by the paper's gradient rule (the paper-exact row).
  PointSet all_paper_rule{"all", {}, {}};
  SelfHitRegion self_hit_region; ///< learned from the sequence, as pcl_semantic_map does
  std::string self_hits;     ///< what the learned self-hit region did
  std::size_t self_hit_points = 0; ///< points it marked over the sequence
  std::vector<Pair> pairs;
  double simulate_ms = 0.0, classify_ms = 0.0, reduce_ms = 0.0;
};

Sequence
makeSequence(const std::string& scene, int num_scans, int seed)
{
  Sequence seq;
  ScanSimulator simulator(Scene::byName(scene), ScannerModel());
  Stopwatch watch;
  seq.scans = simulator.simulateSequence(num_scans, seed);
  seq.simulate_ms = watch.elapsedMs();
  // The robot's self-hits as pcl_semantic_map finds them: learned from up to 16 scans spread
  // over the sequence (what stays fixed in the sensor frame while the robot moves).
  SelfHitRegion& self_hits = seq.self_hit_region;
  std::vector<Xyz::ConstPtr> learn_from;
  const std::size_t stride = std::max<std::size_t>(1, (seq.scans.size() + 15) / 16);
  for (std::size_t i = 0; i < seq.scans.size(); i += stride)
    learn_from.push_back(seq.scans[i].cloud);
  seq.self_hits = (self_hits.learn(learn_from) ? "learned: " : "none: ") + self_hits.getLearnMessage();
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> classifier, paper_rule;
  classifier.setArtefactRegion(self_hits);
  paper_rule.setArtefactRegion(self_hits);
  setPaperPreset(paper_rule);
  LabelPreservingReduction reduction; // median filter on (default)
  reduction.setVoxelSize(0.1);
  for (const auto& scan : seq.scans) {
    Labelled::Ptr labelled_points(new Labelled);
    Labelled& labelled = *labelled_points;
    Labelled reduced, labelled_paper;
    watch.restart();
    classifier.setInputCloud(scan.cloud);
    classifier.filter(labelled);
    seq.classify_ms += watch.elapsedMs();
    paper_rule.setInputCloud(scan.cloud);
    paper_rule.filter(labelled_paper);
    seq.all_paper_rule.labelled.push_back(withoutArtefacts(labelled_paper));
    seq.all_paper_rule.xyz.push_back(toXyz(*seq.all_paper_rule.labelled.back()));
    for (const auto& p : labelled)
      seq.self_hit_points += p.label == static_cast<std::uint32_t>(SemanticLabel::Artefact);
    watch.restart();
    reduction.setInputCloud(labelled_points);
    reduction.filter(reduced);
    seq.reduce_ms += watch.elapsedMs();
    seq.all.labelled.push_back(withoutArtefacts(labelled));
    seq.reduced.labelled.push_back(withoutArtefacts(reduced));
    seq.all.xyz.push_back(toXyz(*seq.all.labelled.back()));
    seq.reduced.xyz.push_back(toXyz(*seq.reduced.labelled.back()));
  }
  for (int k = 1; k < num_scans; ++k) {
    Pair p;
    p.source = k;
    p.target = k - 1;
    const auto& a = seq.scans[k - 1];
    const auto& b = seq.scans[k];
    p.guess = (a.odometry_pose.inverse() * b.odometry_pose).matrix().cast<float>();
    p.truth = a.groundtruth_pose.inverse() * b.groundtruth_pose;
    seq.pairs.push_back(p);
  }
  return seq;
}

/// All runs, methods interleaved within each run; a method whose runs took the budget is
/// not run again. Then the untimed counting runs (Open3D).
void
runMethods(std::vector<Method>& methods, const std::vector<Pair>& pairs, int repeat, double budget_ms)
{
  std::cerr << "bench_registration: " << pairs.size() << " pairs x " << methods.size() << " methods x up to "
            << repeat << " runs\n";
  for (int r = 0; r < repeat; ++r)
    for (Method& m : methods) {
      if (!m.not_built.empty() || (r > 0 && m.spent_ms >= budget_ms))
        continue;
      std::vector<double> times;
      std::vector<Outcome> outcomes;
      const Stopwatch run_watch;
      for (const auto& p : pairs) {
        const Stopwatch watch;
        outcomes.push_back(m.run(p));
        times.push_back(watch.elapsedMs());
      }
      m.pair_ms.push_back(times);
      m.outcomes.push_back(outcomes);
      m.spent_ms += run_watch.elapsedMs();
      std::cerr << "  run " << r + 1 << "/" << repeat << "  " << m.points << "  " << m.name << ": "
                << fmt(run_watch.elapsedMs(), 0) << " ms\n";
    }
  for (Method& m : methods)
    if (m.count && m.not_built.empty())
      for (const auto& p : pairs)
        m.counted.push_back(m.count(p));
}

/// A method's numbers, per pair.
struct Summary
{
  double ms = 0.0; ///< per pair: median over runs of the mean over pairs
  double build = 0.0, search = 0.0, estimation = 0.0, normals = 0.0, other = 0.0;
  int iterations = -1; ///< total over pairs; -1 unknown
  int subset_iterations = 0; ///< of which on the source subset, total over pairs
  int converged = 0;
  std::vector<double> t_cm, r_deg; ///< per pair (first run)
};

Summary
summarise(const Method& m, const std::vector<Pair>& pairs)
{
  Summary s;
  if (m.pair_ms.empty())
    return s;
  const double n = static_cast<double>(pairs.size());
  std::vector<double> total, build, search, estimation, normals;
  for (std::size_t r = 0; r < m.pair_ms.size(); ++r) {
    double t = 0, b = 0, se = 0, e = 0, no = 0;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const Outcome& o = m.outcomes[r][i];
      t += m.pair_ms[r][i];
      b += o.build_ms;
      se += o.search_ms;
      e += o.estimation_ms;
      no += o.normals_ms;
    }
    total.push_back(t / n);
    build.push_back(b / n);
    search.push_back(se / n);
    estimation.push_back(e / n);
    normals.push_back(no / n);
  }
  s.ms = median(total);
  s.build = median(build);
  s.search = median(search);
  s.estimation = median(estimation);
  s.normals = median(normals);
  s.other = s.ms - s.build - s.search - s.estimation - s.normals;
  const std::vector<Outcome>& counted = m.counted.empty() ? m.outcomes.front() : m.counted;
  s.iterations = 0;
  for (const Outcome& o : counted) {
    s.iterations = o.iterations < 0 || s.iterations < 0 ? -1 : s.iterations + o.iterations;
    s.subset_iterations += o.subset_iterations;
    s.converged += o.converged ? 1 : 0;
  }
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const PoseError e = relativePoseError(m.outcomes.front()[i].transform, pairs[i].truth);
    s.t_cm.push_back(e.translation_cm);
    s.r_deg.push_back(e.rotation_deg);
  }
  return s;
}

std::string
meanMax(const std::vector<double>& v, int digits)
{
  return fmt(mean(v), digits) + " / " + fmt(maxOf(v), digits);
}

std::string
pointsLabel(const std::string& points, std::size_t mean_points)
{
  return (points == "all" ? "all (" : "reduced, voxel 0.1 m (") + std::to_string(mean_points) + ")";
}

std::size_t
meanSourcePoints(const PointSet& set, const std::vector<Pair>& pairs)
{
  std::size_t sum = 0;
  for (const auto& p : pairs)
    sum += set.xyz[p.source]->size();
  return pairs.empty() ? 0 : sum / pairs.size();
}

/// The time split of a row: ours build / search / estimation / other, Open3D's normals.
std::string
splitCell(const Method& m, const Summary& s)
{
  if (m.ours)
    return fmt(s.build, 1) + " / " + fmt(s.search, 1) + " / " + fmt(s.estimation, 1) + " / " + fmt(s.other, 1);
  if (s.normals > 0)
    return "normals " + fmt(s.normals, 1) + ", rest " + fmt(s.ms - s.normals, 1);
  return "—";
}

/// Table 1 of the paper beside paper mode and the defaults.
std::string
tableOne(const std::vector<Method>& methods, const std::vector<Summary>& sums, std::size_t pairs)
{
  struct PaperRow { const char* points; const char* search; const char* paper_key; const char* default_key; const char* ms; int it; };
  const PaperRow rows[] = {{"all", "kd-trees", "paper-tree", "default-tree", "17151.00", 49},
                           {"reduced", "kd-trees", "paper-tree", "default-tree", "2811.21", 38},
                           {"all", "forest of kd-trees", "paper-forest", "default-forest", "12151.50", 39},
                           {"reduced", "forest of kd-trees", "paper-forest", "default-forest", "2417.19", 35}};
  auto find = [&](const std::string& points, const std::string& key) -> int {
    for (std::size_t j = 0; j < methods.size(); ++j)
      if (methods[j].points == points && methods[j].key == key)
        return static_cast<int>(j);
    return -1;
  };
  MarkdownTable t({"used points", "search method", "paper: computing time (ms)", "paper: iterations",
                   "paper mode: ms, all pairs / per pair", "paper mode: iterations per pair (total)",
                   "paper mode: converged", "defaults: ms, all pairs / per pair", "defaults: iterations per pair (total)",
                   "defaults: converged"},
                  "llrrrrrrrr");
  for (const PaperRow& row : rows) {
    std::vector<std::string> cells = {row.points, row.search, row.ms, std::to_string(row.it)};
    for (const char* key : {row.paper_key, row.default_key}) {
      const int j = find(row.points, key);
      if (j < 0 || sums[j].iterations < 0) {
        cells.insert(cells.end(), {"—", "—", "—"});
        continue;
      }
      const Summary& s = sums[j];
      cells.push_back(fmt(s.ms * pairs, 0) + " / " + fmt(s.ms, 1));
      cells.push_back(fmt(double(s.iterations) / pairs, 1) + " (" + std::to_string(s.iterations) + ")");
      cells.push_back(std::to_string(s.converged) + "/" + std::to_string(pairs));
    }
    t.addRow(cells);
  }
  return t.str();
}

/// Every method's row.
std::string
mainTable(const std::vector<Method>& methods, const std::vector<Summary>& sums, const Sequence& seq)
{
  MarkdownTable t({"used points", "method", "differs from the paper's method", "ms per pair", "runs",
                   "iterations per pair", "converged", "translation error mean / max (cm)",
                   "rotation error mean / max (°)", "build / search / estimation / other (ms per pair)",
                   "vs pcl ICP (same points)"},
                  "lllrrrrrrrr");
  std::vector<double> odo_t, odo_r;
  for (const auto& p : seq.pairs) {
    const PoseError e = relativePoseError(p.guess, p.truth);
    odo_t.push_back(e.translation_cm);
    odo_r.push_back(e.rotation_deg);
  }
  t.addRow({"—", "odometry guess (no registration)", "—", "—", "—", "—", "—", meanMax(odo_t, 2), meanMax(odo_r, 3), "—",
            "—"});
  const std::size_t n = seq.pairs.size();
  for (std::size_t j = 0; j < methods.size(); ++j) {
    const Method& m = methods[j];
    const PointSet& set = m.points == "all" ? seq.all : seq.reduced;
    const std::string used = pointsLabel(m.points, meanSourcePoints(set, seq.pairs));
    const std::string name = (m.ours ? "ours, " : "") + m.name;
    if (!m.not_built.empty()) {
      t.addRow({used, name, m.differs, m.not_built});
      continue;
    }
    const Summary& s = sums[j];
    double pcl_ms = 0.0;
    for (std::size_t k = 0; k < methods.size(); ++k)
      if (methods[k].key == "pcl-icp" && methods[k].points == m.points)
        pcl_ms = sums[k].ms;
    std::string iterations = s.iterations < 0 ? "—" : fmt(double(s.iterations) / n, 1);
    if (s.subset_iterations > 0)
      iterations += " (" + fmt(double(s.subset_iterations) / n, 1) + " on the subset)";
    t.addRow({used, name, m.differs, fmt(s.ms, 1), std::to_string(m.pair_ms.size()), iterations,
              std::to_string(s.converged) + "/" + std::to_string(n), meanMax(s.t_cm, 2), meanMax(s.r_deg, 3),
              splitCell(m, s), pcl_ms > 0 ? fmt(pcl_ms / s.ms, 1) + "×" : "—"});
  }
  return t.str();
}

/// Each setting that differs between paper mode and the defaults, changed alone.
std::string
confoundTable(const std::vector<Method>& methods, const std::vector<Summary>& sums, std::size_t pairs)
{
  struct Change { const char* what; const char* from; const char* to; };
  const Change changes[] = {{"paper mode → defaults (forest)", "paper-forest", "default-forest"},
                            {"paper mode: 2 threads → 1 thread", "paper-forest", "paper-forest-1t"},
                            {"defaults: 2 threads → 1 thread", "default-forest", "default-1t"},
                            {"defaults: acceleration on → off", "default-forest", "default-noaccel"},
                            {"defaults: early drop on → off", "default-forest", "default-nodrop"},
                            {"defaults: source subset on → off", "default-forest", "default-nosubset"},
                            {"defaults, 1 thread: source subset on → off", "default-1t", "default-nosubset-1t"},
                            {"defaults: leaf cache → plain descent", "default-forest", "default-plain"},
                            {"defaults: forest → single tree", "default-forest", "default-tree"},
                            {"defaults: point-to-plane → point-to-point (with the paper's schedule)", "default-forest", "default-p2p"},
                            {"defaults: schedule 0.3 → 0.25 m → the paper's 0.15 → 0.05 m", "default-forest", "default-paper-schedule"},
                            {"defaults: point to point in the first step → point to plane", "default-forest", "default-plane-all"},
                            {"paper mode: forest → single tree", "paper-forest", "paper-tree"}};
  auto find = [&](const std::string& points, const std::string& key) -> int {
    for (std::size_t j = 0; j < methods.size(); ++j)
      if (methods[j].points == points && methods[j].key == key && !methods[j].pair_ms.empty())
        return static_cast<int>(j);
    return -1;
  };
  MarkdownTable t({"changed alone", "all points: ms per pair", "all points: iterations per pair",
                   "all points: translation error mean (cm)", "reduced: ms per pair", "reduced: iterations per pair",
                   "reduced: translation error mean (cm)"},
                  "lrrrrrr");
  for (const Change& c : changes) {
    std::vector<std::string> cells = {c.what};
    for (const std::string points : {"all", "reduced"}) {
      const int a = find(points, c.from), b = find(points, c.to);
      if (a < 0 || b < 0) {
        cells.insert(cells.end(), {"—", "—", "—"});
        continue;
      }
      const Summary &x = sums[a], &y = sums[b];
      cells.push_back(fmt(x.ms, 1) + " → " + fmt(y.ms, 1) + " (" + fmt(y.ms / x.ms, 2) + "×)");
      cells.push_back(fmt(double(x.iterations) / pairs, 1) + " → " + fmt(double(y.iterations) / pairs, 1));
      cells.push_back(fmt(mean(x.t_cm), 2) + " → " + fmt(mean(y.t_cm), 2));
    }
    t.addRow(cells);
  }
  return t.str();
}

/// A whole map of the first scans with ScanMapper.
struct MapRun
{
  std::string name;
  double voxel;
  std::vector<double> wall_ms, reg_ms;
  TrajectoryError error;
  int iterations = 0;
  std::size_t points = 0, warnings = 0;
};

std::vector<MapRun>
runMaps(const Sequence& seq, int map_scans, int repeat)
{
  std::vector<MapRun> runs = {{"ScanMapper, all points", 0.0, {}, {}, {}}, {"ScanMapper, reduced points (voxel 0.1 m)", 0.1, {}, {}, {}}};
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < map_scans; ++k)
    truth.push_back(seq.scans[k].groundtruth_pose);
  for (int r = 0; r < repeat; ++r)
    for (auto& mr : runs) {
      ScanMapper mapper;
      ScanMapper::Options options;
      options.voxel_size = mr.voxel;
      const Stopwatch watch;
      mapper.setOptions(options);
      mapper.classifier().setArtefactRegion(seq.self_hit_region);
      for (int k = 0; k < map_scans; ++k)
        mapper.addScan(seq.scans[k].cloud, seq.scans[k].odometry_pose);
      mapper.finish();
      const std::vector<Eigen::Isometry3d> poses = mapper.getPoses();
      mr.wall_ms.push_back(watch.elapsedMs());
      mr.reg_ms.push_back(mapper.getTotalRegistrationMs());
      mr.error = compareTrajectories(poses, truth);
      mr.iterations = mapper.getTotalIterations();
      mr.points = mr.warnings = 0;
      for (const auto& rec : mapper.getRecords()) {
        mr.points += seq.scans[rec.index].cloud->size();
        mr.warnings += rec.warnings.size();
      }
    }
  return runs;
}

std::string
mapTable(const std::vector<MapRun>& runs)
{
  MarkdownTable t({"mapper", "wall time (ms)", "of which registration (ms)", "iterations",
                   "trajectory error: translation RMSE / max (cm)", "rotation RMSE / max (°)", "warnings"},
                  "lrrrrrr");
  for (const auto& mr : runs)
    t.addRow({mr.name, fmt(median(mr.wall_ms), 0), fmt(median(mr.reg_ms), 0), std::to_string(mr.iterations),
              fmt(mr.error.translation_rmse * 100, 2) + " / " + fmt(mr.error.translation_max * 100, 2),
              fmt(mr.error.rotation_rmse_deg, 3) + " / " + fmt(mr.error.rotation_max_deg, 3),
              std::to_string(mr.warnings)});
  return t.str();
}

const char* kSettings =
    "Settings. Every method: the same points, the same guess, d_max 0.15 m for iterations 0..14 then 0.05 m "
    "(except our defaults' point-to-plane rows and the Open3D row that says so: 0.3 m for iterations 0..4, "
    "then 0.25 m, DistanceSchedule::withGuess(PointToPlane)), at most 50 iterations, the epsilons 0.1 mm / 0.001 rad / relative MSE change 1e-6 where the method has "
    "them. Paper mode = setPaperPreset(): plain approximate descent (no leaf cache), no Besl-McKay "
    "acceleration, d_max stays 0.15 m for all 15 first iterations (no early drop), no exact refinement, SVD "
    "(Arun) estimate; the paper gives no iteration cap and no epsilons, so ours are used. Defaults = "
    "SemanticIterativeClosestPoint as constructed: the point-to-plane metric (label-aware normals, robust "
    "Gauss-Newton; point to point while d_max is above the last step's), leaf-cached approximate search, "
    "acceleration on, d_max drops to the last step's as soon as the first stage converges, source subset (point to plane "
    "only: every 8th source point, the epsilons x5 at the last d_max, until it settles, then all points to the "
    "epsilons above; the iterations columns count both, and say how many were on the subset), 2 OpenMP threads. "
    "pcl::IterativeClosestPoint and GICP: "
    "one align() per d_max step, chained through the guess, the first capped at 15 iterations (it stops earlier "
    "when its test passes, like our early drop), the second at 50 minus those used; ICP: "
    "setTransformationEpsilon(1e-8) (PCL compares the squared translation), "
    "setTransformationRotationEpsilon(cos 0.001) (PCL compares the cosine), setEuclideanFitnessEpsilon(1e-6) "
    "(relative MSE change); GICP: setTransformationEpsilon(1e-4), setRotationEpsilon(1e-3) (GICP compares "
    "matrix entries), 20 neighbours for the covariances (default). NDT has no correspondence distance: its "
    "own parameters (PCL tutorial: 1 m cells, line-search step 0.1), our translation and rotation epsilons, cap "
    "50, one align(). Open3D 0.16: one RegistrationICP call per d_max step (15 iterations, then 35), its own "
    "stopping rule (change of fitness and of inlier RMSE below 1e-6; it has no step epsilons) and no iteration "
    "count, so the iterations and converged columns of its rows come from a second, untimed run of the same "
    "method one iteration per call under our rule (inlier RMSE² as the MSE); its errors are those of the timed "
    "run. \"Converged\" is computed the same way for every method: our rule passed at the last d_max step, "
    "also on the last iteration before the cap; reaching the cap with it failing is not convergence (PCL's and "
    "NDT's hasConverged() are true at the cap too and are not used). PCL's methods are single-threaded; ours "
    "and Open3D use the OpenMP threads unless the row says 1 thread.";

std::string
jsonNumbers(const std::vector<double>& v, int digits)
{
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i)
    out += (i ? ", " : "") + fmt(v[i], digits);
  return out + "]";
}

/// All numbers, per pair too.
std::string
toJson(const std::vector<Method>& methods, const std::vector<Summary>& sums, const Sequence& seq,
       const std::string& load_start, const std::string& load_end)
{
  std::ostringstream js;
  js << "{\n  \"command\": " << jsonString(g_command) << ",\n  \"machine\": {\"cpu\": " << jsonString(cpuModel())
     << ", \"openmp_threads\": " << threadCount() << ", \"load_start\": " << jsonString(load_start)
     << ", \"load_end\": " << jsonString(load_end) << "},\n  \"pairs\": " << seq.pairs.size()
     << ",\n  \"methods\": [\n";
  for (std::size_t j = 0; j < methods.size(); ++j) {
    const Method& m = methods[j];
    const Summary& s = sums[j];
    js << "    {\"points\": " << jsonString(m.points) << ", \"key\": " << jsonString(m.key)
       << ", \"name\": " << jsonString(m.name) << ", \"differs\": " << jsonString(m.differs)
       << ", \"ours\": " << (m.ours ? "true" : "false");
    if (!m.not_built.empty()) {
      js << ", \"not_built\": " << jsonString(m.not_built) << "}" << (j + 1 < methods.size() ? "," : "") << "\n";
      continue;
    }
    js << ", \"runs\": " << m.pair_ms.size() << ", \"ms_per_pair\": " << fmt(s.ms, 3) << ", \"build_ms\": "
       << fmt(s.build, 3) << ", \"search_ms\": " << fmt(s.search, 3) << ", \"estimation_ms\": " << fmt(s.estimation, 3)
       << ", \"normals_ms\": " << fmt(s.normals, 3) << ", \"other_ms\": " << fmt(s.other, 3)
       << ", \"iterations_total\": " << s.iterations << ", \"subset_iterations_total\": " << s.subset_iterations
       << ", \"converged\": " << s.converged
       << ",\n     \"translation_error_cm\": " << jsonNumbers(s.t_cm, 4)
       << ",\n     \"rotation_error_deg\": " << jsonNumbers(s.r_deg, 5);
    std::vector<double> per_pair, iterations, counted_t;
    for (std::size_t i = 0; i < seq.pairs.size(); ++i) {
      std::vector<double> runs;
      for (const auto& run : m.pair_ms)
        runs.push_back(run[i]);
      per_pair.push_back(median(runs));
      const Outcome& o = m.counted.empty() ? m.outcomes.front()[i] : m.counted[i];
      iterations.push_back(o.iterations);
      if (!m.counted.empty())
        counted_t.push_back(relativePoseError(o.transform, seq.pairs[i].truth).translation_cm);
    }
    js << ",\n     \"ms_per_pair_median\": " << jsonNumbers(per_pair, 3)
       << ",\n     \"iterations\": " << jsonNumbers(iterations, 0);
    if (!counted_t.empty())
      js << ",\n     \"counting_run_translation_error_cm\": " << jsonNumbers(counted_t, 4);
    js << "}" << (j + 1 < methods.size() ? "," : "") << "\n";
  }
  js << "  ]\n}\n";
  return js.str();
}

/// One line per method for gnuplot, one block per point set (gnuplot's "index 0" = all
/// points, "index 1" = reduced): index, ms per pair, error means, converged, key, label.
std::string
toDat(const std::vector<Method>& methods, const std::vector<Summary>& sums)
{
  std::ostringstream dat;
  dat << "# bench_registration, one line per method: " << g_command << "\n"
      << "# index points ms_per_pair translation_error_mean_cm rotation_error_mean_deg converged key \"label\"\n";
  for (const std::string points : {"all", "reduced"}) {
    int index = 0;
    for (std::size_t j = 0; j < methods.size(); ++j) {
      const Method& m = methods[j];
      if (m.points != points || !m.not_built.empty() || m.pair_ms.empty())
        continue;
      const Summary& s = sums[j];
      dat << index++ << " " << points << " " << fmt(s.ms, 3) << " " << fmt(mean(s.t_cm), 4) << " "
          << fmt(mean(s.r_deg), 5) << " " << s.converged << " " << m.key << " \"" << (m.ours ? "ours, " : "")
          << m.name << "\"\n";
    }
    dat << (points == "all" ? "\n\n" : "");
  }
  return dat.str();
}

std::string
header(const Sequence& seq, const std::string& scene, int seed, int repeat, double budget_ms,
       const std::string& load_start, const std::string& load_end)
{
  std::ostringstream md;
  const auto& cloud = *seq.scans.front().cloud;
  md << "# bench_registration\n\nCommand: `" << g_command << "`\n\n" << machineLine()
     << " Load average at the start " << load_start << ", at the end " << load_end
     << " (the machine is shared with other work).\n\n"
     << "Sequence: scene `" << scene << "`, " << seq.scans.size() << " simulated scans of " << cloud.width << " x "
     << cloud.height << " = " << cloud.size() << " points, seed " << seed << "; " << seq.pairs.size()
     << " consecutive pairs, each registered from the odometry increment (scan k source, scan k-1 target). "
     << "Classification (default GradientClassifier, not in the registration times): "
     << fmt(seq.classify_ms / seq.scans.size(), 1) << " ms per scan; label-preserving reduction (voxel 0.1 m): "
     << fmt(seq.reduce_ms / seq.scans.size(), 1) << " ms per scan. Self-hits (label artefact), as pcl_semantic_map finds them: " << seq.self_hits << " ("
     << seq.self_hit_points << " points over the sequence). Artefact and non-finite points are removed for "
     << "every method. Time = median over the runs (up to " << repeat << "; a method is not run again once its "
     << "runs took " << fmt(budget_ms / 1000.0, 0) << " s) of the mean per pair, tree builds included; methods "
     << "interleaved within each run. Errors: each pair's relative pose vs ground truth.\n\n"
     << "What differs from the paper's Table 1: the scans are simulated (the paper's were real scans of the RTS "
     << "corridor, Hannover), the machine is a shared 2-core " << cpuModel()
     << " (the paper's a Pentium IV 3.2 GHz), the paper gives no iteration cap or epsilons (ours: 50, 0.1 mm, "
     << "0.001 rad, 1e-6), and its caption says the times are for aligning all 32 scans while its text says "
     << "for matching two scans: both our total over the " << seq.pairs.size()
     << " pairs and the time per pair are given.\n\n";
  return md.str();
}

/// Another process keeping one core busy while it lives (a spinning loop, not pinned).
class Spinner
{
public:
  Spinner() : pid_(fork())
  {
    if (pid_ == 0) {
      volatile unsigned long n = 0;
      for (;;)
        n = n + 1;
    }
    if (pid_ < 0)
      throw std::runtime_error("bench_registration: cannot fork the spinning process");
  }
  ~Spinner()
  {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  Spinner(const Spinner&) = delete;
  Spinner& operator=(const Spinner&) = delete;

private:
  pid_t pid_;
};

/// The defaults with one core kept busy by another process: 1 thread, 2 threads and the
/// default (ThreadBudget), in alternating runs (spinner started afresh for each), then the 2-
/// thread and default runs on the quiet machine. Median time per pair over all runs.
std::string
busyCoreTable(const Sequence& seq, int repeat)
{
  struct Row
  {
    std::string name;
    int threads; ///< setNumberOfThreads
    bool busy;
    Method method;
  };
  std::vector<Row> rows;
  for (const auto& [name, threads, busy] : std::vector<std::tuple<std::string, int, bool>>{
           {"defaults, 1 thread, one core busy", 1, true},
           {"defaults, 2 threads, one core busy", 2, true},
           {"defaults (threads: ThreadBudget), one core busy", 0, true},
           {"defaults, 2 threads, quiet", 2, false},
           {"defaults (threads: ThreadBudget), quiet", 0, false}}) {
    const int t = threads;
    rows.push_back({name, threads, busy, ourMethod(seq.all, name, name, "", [t](Icp& icp) {
                      if (t > 0)
                        icp.setNumberOfThreads(t);
                    })});
  }
  std::vector<std::vector<double>> ms(rows.size());
  for (int r = 0; r < repeat; ++r)
    for (std::size_t i = 0; i < rows.size(); ++i) {
      std::unique_ptr<Spinner> spinner;
      if (rows[i].busy) {
        spinner = std::make_unique<Spinner>();
        Stopwatch settle; // the spinner running before the first pair, as a user's other job
        while (settle.elapsedMs() < 200) {
        }
      }
      for (const auto& p : seq.pairs) {
        const Stopwatch watch;
        rows[i].method.run(p);
        ms[i].push_back(watch.elapsedMs());
      }
      std::cerr << "  run " << r + 1 << "/" << repeat << "  " << rows[i].name << "\n";
    }
  std::ostringstream md;
  md << "| threads | another process | median ms / pair | × 1 thread (busy) |\n|---|---|---:|---:|\n";
  const double one = median(ms[0]);
  for (std::size_t i = 0; i < rows.size(); ++i)
    md << "| " << rows[i].name << " | " << (rows[i].busy ? "spinning on one core" : "none") << " | "
       << fmt(median(ms[i]), 1) << " | " << fmt(median(ms[i]) / one, 2) << " |\n";
  return md.str();
}

int
body(const CommandLine& cl)
{
  cl.requirePositional(0, 0);
  const bool quick = cl.has("--quick");
  const std::string scene = cl.get("--scene", "corridor");
  const int num_scans = cl.getInteger("--scans", quick ? 8 : 32, 2, 10000);
  const int seed = cl.getInteger("--seed", 1, 0, 1 << 30);
  const int repeat = cl.getInteger("--repeat", quick ? 1 : 5, 1, 1000);
  const double budget_ms = 1000.0 * cl.getNumber("--method-budget", 60.0, 0.0, 1e6);
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);

  const Sequence seq = makeSequence(scene, num_scans, seed);
  if (cl.has("--busy-core")) {
    if (cl.has("--wait-quiet"))
      waitForQuiet(cl.getNumber("--wait-quiet", 1.0, 0.0, 1000.0), 600.0);
    const std::string load_start = loadAverage();
    const std::string table = busyCoreTable(seq, repeat);
    std::ostringstream md;
    md << "# Registration on a busy machine\n\nCommand: `" << g_command << "`\n\n" << seq.pairs.size()
       << " consecutive pairs of the simulated " << scene << " (seed " << seed << "), all points, from odometry, "
       << "our defaults; " << repeat << " alternating runs per row; load average at the start " << load_start
       << ", at the end " << loadAverage() << ". The spinning process is started afresh for each run, 0.2 s "
       << "before its first pair.\n\n" << table;
    std::cout << md.str();
    if (cl.has("--md"))
      writeText(cl.get("--md", ""), md.str());
    return 0;
  }
  std::vector<Method> methods;
  for (const PointSet* set : {&seq.all, &seq.reduced}) {
    if (cl.has("--plane-sweep")) {
      addPlaneSweep(*set, methods);
      continue;
    }
    addOurMethods(*set, methods, set == &seq.all ? &seq.all_paper_rule : nullptr);
    if (cl.has("--ours-only"))
      continue;
    addPclMethods(*set, methods);
    methods.push_back(open3dMethod(*set, Open3dIcp::Objective::PointToPoint, 0));
    methods.push_back(open3dMethod(*set, Open3dIcp::Objective::PointToPlane, 0));
    methods.push_back(open3dMethod(*set, Open3dIcp::Objective::PointToPlane, 0,
                                   DistanceSchedule::withGuess(ErrorMetric::PointToPlane), true));
    if (set == &seq.all)
      methods.push_back(open3dMethod(*set, Open3dIcp::Objective::PointToPoint, 1));
  }
  if (cl.has("--wait-quiet"))
    waitForQuiet(cl.getNumber("--wait-quiet", 1.0, 0.0, 1000.0), 600.0);
  const std::string load_start = loadAverage();
  runMethods(methods, seq.pairs, repeat, budget_ms);
  std::vector<Summary> sums;
  for (const Method& m : methods)
    sums.push_back(summarise(m, seq.pairs));
  const int map_scans = std::min(5, num_scans);
  const std::vector<MapRun> maps = runMaps(seq, map_scans, repeat);
  const std::string load_end = loadAverage();

  std::ostringstream md;
  md << header(seq, scene, seed, repeat, budget_ms, load_start, load_end)
     << "## Table 1: paper mode and defaults beside the paper\n\n" << tableOne(methods, sums, seq.pairs.size())
     << "\n## Every method, one run\n\n" << mainTable(methods, sums, seq)
     << "\n## Each setting that differs between paper mode and the defaults, changed alone\n\n"
     << confoundTable(methods, sums, seq.pairs.size()) << "\n## Whole map\n\nFirst " << map_scans
     << " scans from raw scans to poses with ScanMapper defaults (classification + reduction + registration, "
        "pairwise, no relaxation), median of " << repeat << " runs:\n\n" << mapTable(maps) << "\n" << kSettings << "\n";
  std::cout << md.str();
  if (cl.has("--md"))
    writeText(cl.get("--md", ""), md.str());
  if (cl.has("--dat"))
    writeText(cl.get("--dat", ""), toDat(methods, sums));
  if (cl.has("--json"))
    writeText(cl.get("--json", ""), toJson(methods, sums, seq, load_start, load_end));
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  g_command = "bench_registration";
  for (int i = 1; i < argc; ++i)
    g_command += std::string(" ") + argv[i];
  return runTool("bench_registration", kUsage, body, argc, argv, {"--quick", "--ours-only", "--plane-sweep", "--busy-core"},
                 {"--scene", "--scans", "--seed", "--repeat", "--method-budget", "--wait-quiet", "--json", "--md",
                  "--dat"});
}
