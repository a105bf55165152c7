// bench_registration: the paper's Table 1 on a simulated sequence, beside PCL's registration.
//
// Every consecutive scan pair of a simulated sequence is registered on its own (scan k is the
// source, scan k-1 the target, the initial guess is the odometry increment between them), by
// every method on the same points from the same guess:
//  - our SemanticIterativeClosestPoint: one approximate kd-tree (setSemantic(false)), the
//    forest of approximate kd-trees (default), exact single tree, exact forest, cached forest,
//    on all points and on reduced points (LabelPreservingReduction, voxel 0.1 m);
//  - pcl::IterativeClosestPoint with FLANN and our d_max schedule (0.15 m for 15 iterations,
//    then 0.05 m, chained through the guess), the same with our ApproximateKdTree plugged in
//    via setSearchMethodTarget, PCL ICP at its usual 0.25 m / 50 iterations, and
//    pcl::GeneralizedIterativeClosestPoint.
// Scans are classified once with the default GradientClassifier (timed separately); artefact
// points (label 4) and non-finite points are removed for every method, PCL methods get the
// same points as pcl::PointXYZ.  Times are the median over --repeat runs of the whole sequence
// (methods interleaved, so load from other processes spreads over all of them).  Errors are
// those of the relative pose of each pair against ground truth.
//
// Also: a whole 5-scan map (classification, reduction, registration) with ScanMapper.
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/io/atomic_file.h>
#include "bench_support.h"
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/pcl_config.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl_semantic;
using namespace pcl_semantic::bench;
using Labelled = pcl::PointCloud<PointXYZSemantic>;
using Xyz = pcl::PointCloud<pcl::PointXYZ>;
using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;

namespace
{
const char* kUsage =
    "usage: bench_registration [--scene corridor|arena] [--scans N] [--seed S] [--repeat R]\n"
    "                          [--gicp-stride K] [--method-budget S] [--quick] [--ours-only]\n"
    "                          [--json FILE] [--md FILE] [--dat FILE]\n"
    "  Registers every consecutive pair of a simulated sequence (default corridor, 32 scans of\n"
    "  240 x 181 points, seed 1) with every method and prints a markdown table.\n"
    "  --repeat R       runs of the whole sequence per method, the median time is reported (5)\n"
    "  --gicp-stride K  GICP on all points uses every K-th point (default 1: all of them)\n"
    "  --method-budget S  a method is not run again once its runs took S seconds (default 60),\n"
    "                   so the slow PCL rows are timed once; the table gives the runs per row\n"
    "  --quick          8 scans, 1 run, GICP on reduced points only\n"
    "  --ours-only      skip the PCL methods\n"
    "  --json FILE      all numbers, per pair too\n"
    "  --md FILE        the tables as printed\n"
    "  --dat FILE       time per pair and method (ms), gnuplot columns\n";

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
  Eigen::Matrix4f guess;          ///< odometry increment: source frame -> target frame
  Eigen::Isometry3d truth;        ///< ground-truth increment
};

/// What one method did on one pair.
struct Outcome
{
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  int iterations = 0;
  bool converged = false; ///< the method's own convergence test passed (not its iteration cap)
  double build_ms = 0.0;  ///< our ICP: search-tree build time (getResult().build_ms)
  double search_ms = 0.0; ///< our ICP: correspondence search time
  double estimation_ms = 0.0; ///< our ICP: transformation estimation time
};

struct Method
{
  std::string points;  ///< "all" / "reduced"
  std::string search;  ///< row label
  bool ours = false;
  std::string baseline; ///< key of the PCL ICP row to compare against ("" for none)
  std::function<Outcome(const Pair&)> run;
  // Results.
  std::vector<std::vector<double>> pair_ms; ///< [repeat][pair]
  std::vector<Outcome> outcomes;            ///< of the first run (all runs are deterministic)
  double build_ms = 0.0;                    ///< our ICP: search-tree builds of the first run
  std::vector<double> search_ms, estimation_ms; ///< our ICP: per run, totals over all pairs
  std::vector<double> t_err, r_err;         ///< per pair: m, degrees
  double total_ms = 0.0;                    ///< median over runs
  std::size_t mean_points = 0;
};

void
relativeError(const Eigen::Matrix4f& estimate, const Eigen::Isometry3d& truth, double& t, double& r)
{
  Eigen::Isometry3d e(estimate.cast<double>());
  const Eigen::Isometry3d err = truth.inverse() * e;
  t = err.translation().norm();
  r = angleDeg(err.linear());
}

/// pcl::IterativeClosestPoint that tells its iteration count and why it stopped.
class CountingIcp : public pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>
{
public:
  int iterations() const { return nr_iterations_; }
  bool testPassed() const
  {
    using Criteria = pcl::registration::DefaultConvergenceCriteria<float>;
    const auto state = convergence_criteria_->getConvergenceState();
    return state == Criteria::CONVERGENCE_CRITERIA_TRANSFORM ||
           state == Criteria::CONVERGENCE_CRITERIA_ABS_MSE ||
           state == Criteria::CONVERGENCE_CRITERIA_REL_MSE;
  }
};

class CountingGicp : public pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>
{
public:
  int iterations() const { return nr_iterations_; }
  int maxIterations() const { return max_iterations_; }
};

/// Our stopping rule, expressed in PCL's terms (see the table notes).
void
setPclStoppingRule(CountingIcp& icp)
{
  icp.setTransformationEpsilon(1e-4 * 1e-4);           // PCL compares the SQUARED translation
  icp.setTransformationRotationEpsilon(std::cos(1e-3)); // PCL compares cos(angle)
  icp.setEuclideanFitnessEpsilon(1e-6);                 // relative change of the MSE
}

/// PCL ICP with our d_max schedule: 15 iterations at 0.15 m, then 0.05 m up to 50 in total.
/// Like our ICP it moves on to 0.05 m early when the first stage converges.
Outcome
pclScheduled(CountingIcp& icp, const Xyz::Ptr& source, const Xyz::Ptr& target,
             const Eigen::Matrix4f& guess)
{
  Xyz aligned;
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.setMaxCorrespondenceDistance(0.15);
  icp.setMaximumIterations(15);
  icp.align(aligned, guess);
  Outcome o;
  o.iterations = icp.iterations();
  const Eigen::Matrix4f coarse = icp.getFinalTransformation();
  icp.setMaxCorrespondenceDistance(0.05);
  icp.setMaximumIterations(50 - o.iterations);
  icp.align(aligned, coarse);
  o.iterations += icp.iterations();
  o.transform = icp.getFinalTransformation();
  o.converged = icp.testPassed();
  return o;
}

Xyz::Ptr
toXyzEvery(const Labelled& in, int stride)
{
  Xyz::Ptr out(new Xyz);
  for (std::size_t i = 0; i < in.size(); i += stride)
    out->push_back(pcl::PointXYZ(in[i].x, in[i].y, in[i].z));
  return out;
}

int
body(const CommandLine& cl)
{
  cl.requirePositional(0, 0);
  const bool quick = cl.has("--quick");
  const std::string scene_name = cl.get("--scene", "corridor");
  const int num_scans = cl.getInteger("--scans", quick ? 8 : 32, 2, 10000);
  const int seed = cl.getInteger("--seed", 1, 0, 1 << 30);
  const int repeat = cl.getInteger("--repeat", quick ? 1 : 5, 1, 1000);
  const int gicp_stride = cl.getInteger("--gicp-stride", 1, 1, 1000);
  const double method_budget_ms = 1000.0 * cl.getNumber("--method-budget", 60.0, 0.0, 1e6);
  const bool ours_only = cl.has("--ours-only");
  const std::string load_before = loadAverage();
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);

  // ---- simulate and classify ----
  ScanSimulator simulator(Scene::byName(scene_name), ScannerModel());
  Stopwatch t0;
  const std::vector<SimulatedScan> scans = simulator.simulateSequence(num_scans, seed);
  const double simulate_ms = t0.elapsedMs();

  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> classifier;
  LabelPreservingReduction reduction; // voxel 0.1 m, median filter on (defaults)
  reduction.setVoxelSize(0.1);
  std::vector<PreparedScan> prepared(scans.size());
  double classify_ms = 0.0, reduce_ms = 0.0;
  std::size_t raw_points = 0;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    raw_points += scans[k].cloud->size();
    Labelled labelled;
    t0.restart();
    classifier.setInputCloud(scans[k].cloud);
    classifier.filter(labelled);
    classify_ms += t0.elapsedMs();
    t0.restart();
    Labelled reduced;
    reduction.reduce(labelled, reduced);
    reduce_ms += t0.elapsedMs();
    prepared[k].all = withoutArtefacts(labelled);
    prepared[k].reduced = withoutArtefacts(reduced);
    prepared[k].all_xyz = toXyz(*prepared[k].all);
    prepared[k].reduced_xyz = toXyz(*prepared[k].reduced);
  }

  std::vector<Pair> pairs;
  for (int k = 1; k < num_scans; ++k) {
    Pair p;
    p.source = k;
    p.target = k - 1;
    p.guess = (scans[k - 1].odometry_pose.inverse() * scans[k].odometry_pose).matrix().cast<float>();
    p.truth = scans[k - 1].groundtruth_pose.inverse() * scans[k].groundtruth_pose;
    pairs.push_back(p);
  }

  // GICP on all points may be subsampled (its row says so).
  std::vector<Xyz::Ptr> gicp_all(scans.size());
  for (std::size_t k = 0; k < scans.size(); ++k)
    gicp_all[k] = gicp_stride == 1 ? prepared[k].all_xyz : toXyzEvery(*prepared[k].all, gicp_stride);

  // ---- methods ----
  std::vector<Method> methods;
  struct OurVariant { const char* name; bool semantic; Icp::SearchMode mode; int threads; bool refine; bool all_only; };
  const std::vector<OurVariant> variants = {
      {"single approximate kd-tree", false, Icp::SearchMode::Approximate, 0, false, false},
      {"forest of approximate kd-trees", true, Icp::SearchMode::Approximate, 0, false, false},
      {"exact single kd-tree", false, Icp::SearchMode::Exact, 0, false, false},
      {"exact forest", true, Icp::SearchMode::Exact, 0, false, false},
      {"cached single kd-tree", false, Icp::SearchMode::Cached, 0, false, false},
      {"cached forest", true, Icp::SearchMode::Cached, 0, false, false},
      {"single approximate kd-tree + exact refinement", false, Icp::SearchMode::Approximate, 0, true, true},
      {"forest of approximate kd-trees + exact refinement", true, Icp::SearchMode::Approximate, 0, true, true},
      {"forest of approximate kd-trees, 1 thread", true, Icp::SearchMode::Approximate, 1, false, true}};
  for (const std::string points : {"all", "reduced"}) {
    const bool all = points == "all";
    for (const auto& v : variants) {
      if (v.all_only && !all)
        continue;
      auto icp = std::make_shared<Icp>();
      icp->setSemantic(v.semantic);
      icp->setSearchMode(v.mode);
      icp->setNumberOfThreads(v.threads);
      icp->setExactRefinement(v.refine);
      Method m;
      m.points = points;
      m.search = v.name;
      m.ours = true;
      m.baseline = "pcl-flann-" + points;
      m.run = [icp, all, &prepared](const Pair& p) {
        const auto& src = all ? prepared[p.source].all : prepared[p.source].reduced;
        const auto& tgt = all ? prepared[p.target].all : prepared[p.target].reduced;
        icp->setInputTarget(tgt);
        icp->setInputSource(src);
        Labelled aligned;
        icp->align(aligned, p.guess);
        Outcome o;
        o.transform = icp->getFinalTransformation();
        o.iterations = icp->getResult().iterations;
        o.converged = icp->getResult().converged;
        o.build_ms = icp->getResult().build_ms;
        o.search_ms = icp->getResult().search_ms;
        o.estimation_ms = icp->getResult().estimation_ms;
        return o;
      };
      methods.push_back(std::move(m));
    }
    auto xyz = [all, &prepared](int k) { return all ? prepared[k].all_xyz : prepared[k].reduced_xyz; };
    if (ours_only)
      continue;
    {
      auto icp = std::make_shared<CountingIcp>();
      setPclStoppingRule(*icp);
      Method m;
      m.points = points;
      m.search = "pcl::IterativeClosestPoint, FLANN, d_max 0.15 -> 0.05 m";
      m.baseline = "pcl-flann-" + points;
      m.run = [icp, xyz](const Pair& p) { return pclScheduled(*icp, xyz(p.source), xyz(p.target), p.guess); };
      methods.push_back(std::move(m));
    }
    {
      auto icp = std::make_shared<CountingIcp>();
      setPclStoppingRule(*icp);
      icp->setSearchMethodTarget(std::make_shared<ApproximateKdTree<pcl::PointXYZ>>());
      Method m;
      m.points = points;
      m.search = "pcl::IterativeClosestPoint + our ApproximateKdTree, d_max 0.15 -> 0.05 m";
      m.baseline = "pcl-flann-" + points;
      m.run = [icp, xyz](const Pair& p) { return pclScheduled(*icp, xyz(p.source), xyz(p.target), p.guess); };
      methods.push_back(std::move(m));
    }
    {
      auto icp = std::make_shared<CountingIcp>();
      setPclStoppingRule(*icp);
      icp->setMaxCorrespondenceDistance(0.25);
      icp->setMaximumIterations(50);
      Method m;
      m.points = points;
      m.search = "pcl::IterativeClosestPoint, FLANN, d_max 0.25 m";
      m.baseline = "pcl-flann-" + points;
      m.run = [icp, xyz](const Pair& p) {
        Xyz aligned;
        icp->setInputSource(xyz(p.source));
        icp->setInputTarget(xyz(p.target));
        icp->align(aligned, p.guess);
        return Outcome{icp->getFinalTransformation(), icp->iterations(), icp->testPassed()};
      };
      methods.push_back(std::move(m));
    }
    if (!(quick && all)) {
      auto gicp = std::make_shared<CountingGicp>();
      gicp->setMaxCorrespondenceDistance(0.25);
      gicp->setMaximumIterations(50);
      gicp->setTransformationEpsilon(1e-4); // GICP compares each matrix entry: ~metres
      gicp->setRotationEpsilon(1e-3);       // ~radians
      Method m;
      m.points = points;
      m.search = "pcl::GeneralizedIterativeClosestPoint, d_max 0.25 m";
      if (all && gicp_stride > 1)
        m.search += " (every " + std::to_string(gicp_stride) + "th point)";
      m.baseline = "pcl-flann-" + points;
      m.run = [gicp, all, xyz, &gicp_all](const Pair& p) {
        Xyz aligned;
        gicp->setInputSource(all ? gicp_all[p.source] : xyz(p.source));
        gicp->setInputTarget(all ? gicp_all[p.target] : xyz(p.target));
        gicp->align(aligned, p.guess);
        // GICP stops on its own test before the cap, or at the cap (not converged).
        return Outcome{gicp->getFinalTransformation(), gicp->iterations(),
                       gicp->iterations() < gicp->maxIterations()};
      };
      methods.push_back(std::move(m));
    }
  }
  for (auto& m : methods) {
    const bool all = m.points == "all";
    std::size_t sum = 0;
    for (const auto& p : pairs) {
      if (m.search.rfind("pcl::Generalized", 0) == 0 && all)
        sum += gicp_all[p.source]->size();
      else
        sum += all ? prepared[p.source].all->size() : prepared[p.source].reduced->size();
    }
    m.mean_points = sum / pairs.size();
  }

  // ---- run: methods interleaved within each repetition ----
  std::cerr << "bench_registration: " << pairs.size() << " pairs x " << methods.size()
            << " methods x " << repeat << " runs\n";
  std::vector<double> spent_ms(methods.size(), 0.0);
  for (int r = 0; r < repeat; ++r)
    for (std::size_t j = 0; j < methods.size(); ++j) {
      Method& m = methods[j];
      if (r > 0 && spent_ms[j] >= method_budget_ms)
        continue;
      std::vector<double> times;
      double search_ms = 0.0, estimation_ms = 0.0;
      const Stopwatch run_start;
      for (const auto& p : pairs) {
        const Stopwatch t;
        const Outcome o = m.run(p);
        times.push_back(t.elapsedMs());
        search_ms += o.search_ms;
        estimation_ms += o.estimation_ms;
        if (r == 0) {
          m.outcomes.push_back(o);
          m.build_ms += o.build_ms;
        }
      }
      m.pair_ms.push_back(times);
      m.search_ms.push_back(search_ms);
      m.estimation_ms.push_back(estimation_ms);
      spent_ms[j] += run_start.elapsedMs();
      std::cerr << "  run " << r + 1 << "/" << repeat << "  " << m.points << "  " << m.search
                << ": " << fmt(run_start.elapsedMs(), 0) << " ms\n";
    }

  // ---- results ----
  std::map<std::string, double> baseline_ms;
  for (auto& m : methods) {
    std::vector<double> totals;
    for (const auto& run : m.pair_ms) {
      double s = 0.0;
      for (const double t : run)
        s += t;
      totals.push_back(s);
    }
    m.total_ms = median(totals);
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      double t, rot;
      relativeError(m.outcomes[i].transform, pairs[i].truth, t, rot);
      m.t_err.push_back(t);
      m.r_err.push_back(rot);
    }
    if (m.search == "pcl::IterativeClosestPoint, FLANN, d_max 0.15 -> 0.05 m")
      baseline_ms["pcl-flann-" + m.points] = m.total_ms;
    if (m.search == "pcl::IterativeClosestPoint, FLANN, d_max 0.25 m")
      baseline_ms["pcl-025-" + m.points] = m.total_ms;
  }
  // Odometry (the guess itself) for reference.
  std::vector<double> odo_t, odo_r;
  for (const auto& p : pairs) {
    double t, r;
    relativeError(p.guess, p.truth, t, r);
    odo_t.push_back(t);
    odo_r.push_back(r);
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (const double x : v)
      s += x;
    return v.empty() ? 0.0 : s / v.size();
  };
  auto maxOf = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };

  // ---- whole-map number: 5 scans from scans to poses with ScanMapper ----
  struct MapRun { std::string name; double voxel; std::vector<double> wall_ms, reg_ms; TrajectoryError error; int iterations = 0; std::size_t points = 0; std::size_t warnings = 0; };
  std::vector<MapRun> map_runs = {{"ScanMapper, all points", 0.0}, {"ScanMapper, reduced points (voxel 0.1 m)", 0.1}};
  const int map_scans = std::min(5, num_scans);
  for (int r = 0; r < repeat; ++r)
    for (auto& mr : map_runs) {
      ScanMapper mapper;
      ScanMapper::Options options;
      options.voxel_size = mr.voxel;
      const Stopwatch start;
      mapper.setOptions(options);
      for (int k = 0; k < map_scans; ++k)
        mapper.addScan(scans[k].cloud, scans[k].odometry_pose);
      mapper.finish();
      const std::vector<Eigen::Isometry3d> poses = mapper.getPoses();
      mr.wall_ms.push_back(start.elapsedMs());
      mr.reg_ms.push_back(mapper.getTotalRegistrationMs());
      std::vector<Eigen::Isometry3d> truth;
      for (int k = 0; k < map_scans; ++k)
        truth.push_back(scans[k].groundtruth_pose);
      mr.error = compareTrajectories(poses, truth);
      mr.iterations = mapper.getTotalIterations();
      mr.points = 0;
      mr.warnings = 0;
      for (const auto& rec : mapper.getRecords()) {
        mr.points += scans[rec.index].cloud->size();
        mr.warnings += rec.warnings.size();
      }
    }

  // ---- markdown ----
  std::ostringstream md;
  const int hw = static_cast<int>(std::thread::hardware_concurrency());
  md << "# bench_registration\n\n";
  md << "Machine: " << hw << " cores (nproc), " << cpuModel() << ", OpenMP threads " << threadCount()
     << ", PCL " << PCL_VERSION_PRETTY << ", compiler " << __VERSION__ << ". Load average (1/5/15 min) at "
     << "the start " << load_before << ", at the end " << loadAverage()
     << " (the machine is shared with other work).\n\n";
  md << "Sequence: scene `" << scene_name << "`, " << num_scans << " scans of "
     << scans[0].cloud->width << " x " << scans[0].cloud->height << " = " << scans[0].cloud->size()
     << " points, seed " << seed << "; " << pairs.size()
     << " consecutive pairs, each registered from the odometry increment (scan k source, scan k-1 "
        "target). Simulation " << fmt(simulate_ms, 0) << " ms.\n\n";
  md << "Classification (default GradientClassifier, not part of the registration times): "
     << fmt(classify_ms, 0) << " ms for " << scans.size() << " scans (" << fmt(classify_ms / scans.size(), 1)
     << " ms per scan); label-preserving reduction (voxel 0.1 m, median filter): "
     << fmt(reduce_ms / scans.size(), 1) << " ms per scan.\n\n";
  md << "Points: artefact (label 4) and non-finite points removed for every method; \"all\" = "
     << methods.front().mean_points << " points per source scan on average (of " << raw_points / scans.size()
     << "), \"reduced\" = LabelPreservingReduction, voxel 0.1 m. Time = median over the runs (up to "
     << repeat << "; a method is not run again once its runs took " << fmt(method_budget_ms / 1000.0, 0)
     << " s) of the total over all " << pairs.size()
     << " pairs, including the search-tree builds; methods interleaved within each run. Errors: relative "
        "pose of each pair vs ground truth.\n\n";
  md << "| used points | search | time (ms, total over all pairs) | runs | ms per pair | of which tree builds (ms, total) "
        "| iterations (total) | search / estimation per iteration (ms) | converged pairs | translation error mean / max (cm) | rotation error mean / max (°) "
        "| speedup vs pcl ICP (0.15 -> 0.05 m, same points) | speedup vs pcl ICP 0.25 m (same points) |\n";
  md << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  md << "| — | odometry guess (no registration) | — | — | — | — | — | — | — | " << fmt(mean(odo_t) * 100, 2) << " / "
     << fmt(maxOf(odo_t) * 100, 2) << " | " << fmt(mean(odo_r), 3) << " / " << fmt(maxOf(odo_r), 3)
     << " | — | — |\n";
  for (const auto& m : methods) {
    int iterations = 0, converged = 0;
    for (const auto& o : m.outcomes) {
      iterations += o.iterations;
      converged += o.converged ? 1 : 0;
    }
    const std::string used = m.points == "all" ? "all (" + std::to_string(m.mean_points) + ")"
                                               : "reduced, voxel 0.1 m (" + std::to_string(m.mean_points) + ")";
    const double b1 = baseline_ms["pcl-flann-" + m.points], b2 = baseline_ms["pcl-025-" + m.points];
    md << "| " << used << " | " << (m.ours ? "ours: " : "") << m.search << " | " << fmt(m.total_ms, 0) << " | "
       << m.pair_ms.size() << " | " << fmt(m.total_ms / pairs.size(), 1) << " | "
       << (m.ours ? fmt(m.build_ms, 0) : std::string("—")) << " | " << iterations << " | "
       << (m.ours && iterations > 0
               ? fmt(median(m.search_ms) / iterations, 2) + " / " + fmt(median(m.estimation_ms) / iterations, 2)
               : std::string("—"))
       << " | " << converged << "/" << pairs.size()
       << " | " << fmt(mean(m.t_err) * 100, 2) << " / " << fmt(maxOf(m.t_err) * 100, 2) << " | "
       << fmt(mean(m.r_err), 3) << " / " << fmt(maxOf(m.r_err), 3) << " | "
       << (b1 > 0 ? fmt(b1 / m.total_ms, 1) + "×" : "—") << " | " << (b2 > 0 ? fmt(b2 / m.total_ms, 1) + "×" : "—")
       << " |\n";
  }
  // The paper's comparison, in one line per point set.
  for (const std::string points : {"all", "reduced"}) {
    const Method* tree = nullptr;
    const Method* forest = nullptr;
    for (const auto& m : methods)
      if (m.ours && m.points == points) {
        if (m.search == "single approximate kd-tree")
          tree = &m;
        if (m.search == "forest of approximate kd-trees")
          forest = &m;
      }
    if (!tree || !forest || tree->total_ms <= 0 || forest->total_ms <= 0)
      continue;
    int tree_iterations = 0, forest_iterations = 0;
    for (const auto& o : tree->outcomes)
      tree_iterations += o.iterations;
    for (const auto& o : forest->outcomes)
      forest_iterations += o.iterations;
    if (tree_iterations == 0 || forest_iterations == 0)
      continue;
    md << (points == "all" ? "\n" : "") << "Forest vs single approximate tree, " << points << " points: "
       << fmt(tree->total_ms / forest->total_ms, 2) << "× the speed (" << fmt(tree->total_ms, 0) << " -> "
       << fmt(forest->total_ms, 0) << " ms), iterations " << tree_iterations << " -> " << forest_iterations
       << ", search per iteration " << fmt(median(tree->search_ms) / tree_iterations, 2) << " -> "
       << fmt(median(forest->search_ms) / forest_iterations, 2) << " ms, translation error mean / max "
       << fmt(mean(tree->t_err) * 100, 2) << " / " << fmt(maxOf(tree->t_err) * 100, 2) << " -> "
       << fmt(mean(forest->t_err) * 100, 2) << " / " << fmt(maxOf(forest->t_err) * 100, 2) << " cm.\n";
  }
  md << "\nWhole map: first " << map_scans << " scans (" << (map_runs[0].points) << " points) from raw scans "
     << "to poses with ScanMapper (classification + reduction + registration, pairwise, no relaxation), "
        "median of " << repeat << " runs:\n\n";
  md << "| mapper | wall time (ms) | of which registration (ms) | iterations | trajectory error: "
        "translation RMSE / max (cm) | rotation RMSE / max (°) | warnings |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& mr : map_runs)
    md << "| " << mr.name << " | " << fmt(median(mr.wall_ms), 0) << " | " << fmt(median(mr.reg_ms), 0) << " | "
       << mr.iterations << " | " << fmt(mr.error.translation_rmse * 100, 2) << " / "
       << fmt(mr.error.translation_max * 100, 2) << " | " << fmt(mr.error.rotation_rmse_deg, 3) << " / "
       << fmt(mr.error.rotation_max_deg, 3) << " | " << mr.warnings << " |\n";
  md << "\nSettings: our ICP = SemanticIterativeClosestPoint defaults (d_max 0.15 m for iterations 0..14, then "
        "0.05 m, moving on early when a step converges; cap 50; converged when the step is below 0.1 mm and "
        "0.001 rad, or the MSE changes by less than 1e-6 relative, at the last step). PCL ICP with the schedule: "
        "align() with 0.15 m and at most 15 iterations, then align() from its result with 0.05 m and at most "
        "50 - (iterations used) more; setTransformationEpsilon(1e-8) (PCL compares the squared translation: "
        "0.1 mm), setTransformationRotationEpsilon(cos 0.001 rad), setEuclideanFitnessEpsilon(1e-6) (relative "
        "MSE change). PCL ICP 0.25 m: one align() with 0.25 m, cap 50, same epsilons. GICP: 0.25 m, cap 50, "
        "setTransformationEpsilon(1e-4), setRotationEpsilon(1e-3) (GICP compares matrix entries), 20 "
        "neighbours for the covariances (default). \"Converged pairs\" counts runs whose convergence test "
        "passed before the iteration cap (PCL's hasConverged() is also true at the cap; this column is "
        "not). PCL methods are single-threaded; ours use " << threadCount() << " OpenMP threads unless the "
        "row says 1 thread.\n";

  const std::string table = md.str();
  std::cout << table;

  if (cl.has("--md")) {
    const std::string path = cl.get("--md", "");
    writeFileAtomically(path, [&](const std::string& tmp) {
      std::ofstream f(tmp);
      f << table;
      return static_cast<bool>(f);
    });
  }
  if (cl.has("--dat")) {
    std::ostringstream dat;
    dat << "# time per scan pair (ms, median over " << repeat << " runs) by method; column 1 = pair "
        << "(source scan index)\n# columns:";
    for (std::size_t j = 0; j < methods.size(); ++j)
      dat << " " << j + 2 << "=" << methods[j].points << ":" << methods[j].search << ";";
    dat << "\n";
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      dat << pairs[i].source;
      for (const auto& m : methods) {
        std::vector<double> per_run;
        for (const auto& run : m.pair_ms)
          per_run.push_back(run[i]);
        dat << " " << fmt(median(per_run), 3);
      }
      dat << "\n";
    }
    const std::string text = dat.str();
    writeFileAtomically(cl.get("--dat", ""), [&](const std::string& tmp) {
      std::ofstream f(tmp);
      f << text;
      return static_cast<bool>(f);
    });
  }
  if (cl.has("--json")) {
    std::ostringstream js;
    js << "{\n  \"machine\": {\"nproc\": " << hw << ", \"cpu\": " << jsonString(cpuModel())
       << ", \"openmp_threads\": " << threadCount() << ", \"pcl\": " << jsonString(PCL_VERSION_PRETTY) << "},\n";
    js << "  \"sequence\": {\"scene\": " << jsonString(scene_name) << ", \"scans\": " << num_scans
       << ", \"points_per_scan\": " << scans[0].cloud->size() << ", \"seed\": " << seed << ", \"repeat\": " << repeat
       << ", \"classify_ms_total\": " << fmt(classify_ms, 2) << ", \"reduce_ms_total\": " << fmt(reduce_ms, 2) << "},\n";
    js << "  \"odometry\": {\"translation_error_m\": [";
    for (std::size_t i = 0; i < pairs.size(); ++i)
      js << (i ? ", " : "") << fmt(odo_t[i], 6);
    js << "], \"rotation_error_deg\": [";
    for (std::size_t i = 0; i < pairs.size(); ++i)
      js << (i ? ", " : "") << fmt(odo_r[i], 5);
    js << "]},\n  \"methods\": [\n";
    for (std::size_t j = 0; j < methods.size(); ++j) {
      const auto& m = methods[j];
      js << "    {\"points\": " << jsonString(m.points) << ", \"search\": " << jsonString(m.search)
         << ", \"ours\": " << (m.ours ? "true" : "false") << ", \"mean_source_points\": " << m.mean_points
         << ", \"total_ms_median\": " << fmt(m.total_ms, 3) << ", \"runs\": " << m.pair_ms.size()
         << ", \"tree_build_ms\": " << fmt(m.build_ms, 3);
      if (m.ours)
        js << ", \"search_ms_median\": " << fmt(median(m.search_ms), 3)
           << ", \"estimation_ms_median\": " << fmt(median(m.estimation_ms), 3);
      js << ",\n     \"pairs\": [";
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        std::vector<double> per_run;
        for (const auto& run : m.pair_ms)
          per_run.push_back(run[i]);
        js << (i ? ",\n       " : "\n       ") << "{\"source\": " << pairs[i].source << ", \"ms\": [";
        for (std::size_t r = 0; r < per_run.size(); ++r)
          js << (r ? ", " : "") << fmt(per_run[r], 3);
        js << "], \"iterations\": " << m.outcomes[i].iterations << ", \"converged\": "
           << (m.outcomes[i].converged ? "true" : "false") << ", \"translation_error_m\": " << fmt(m.t_err[i], 6)
           << ", \"rotation_error_deg\": " << fmt(m.r_err[i], 5) << "}";
      }
      js << "]}" << (j + 1 < methods.size() ? "," : "") << "\n";
    }
    js << "  ],\n  \"map\": [\n";
    for (std::size_t j = 0; j < map_runs.size(); ++j) {
      const auto& mr = map_runs[j];
      js << "    {\"name\": " << jsonString(mr.name) << ", \"scans\": " << map_scans << ", \"points\": " << mr.points
         << ", \"wall_ms_median\": " << fmt(median(mr.wall_ms), 3) << ", \"registration_ms_median\": "
         << fmt(median(mr.reg_ms), 3) << ", \"iterations\": " << mr.iterations << ", \"translation_rmse_m\": "
         << fmt(mr.error.translation_rmse, 6) << ", \"rotation_rmse_deg\": " << fmt(mr.error.rotation_rmse_deg, 5)
         << ", \"warnings\": " << mr.warnings << "}" << (j + 1 < map_runs.size() ? "," : "") << "\n";
    }
    js << "  ]\n}\n";
    const std::string text = js.str();
    writeFileAtomically(cl.get("--json", ""), [&](const std::string& tmp) {
      std::ofstream f(tmp);
      f << text;
      return static_cast<bool>(f);
    });
  }
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("bench_registration", kUsage, body, argc, argv, {"--quick", "--ours-only"},
                 {"--scene", "--scans", "--seed", "--repeat", "--gicp-stride", "--method-budget", "--json",
                  "--md", "--dat"});
}
