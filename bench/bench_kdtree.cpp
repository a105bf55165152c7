// bench_kdtree: build time and single-core query throughput of ApproximateKdTree (approximate,
// exact, cached) against pcl::search::KdTree (FLANN), nanoflann (exact and approximate, when
// built with it) and brute force on the same points and queries, the quality of the
// approximate answers, and a bucket-size / split-rule sweep.
//
// Without file arguments it simulates two overlapping 43440-point scans (paper's yawing
// scanner, 240 x 181) of the "corridor" scene 0.5 m apart; the second scan, moved into the
// first one's frame by the ground-truth poses, provides the queries (the correspondence search
// of a converged ICP).  With TARGET.pcd QUERY.pcd the query cloud is used as given, or moved by
// --query-transform tx,ty,tz,yaw (yaw in radians about z).
#include "bench_support.h"
#include "peers/nanoflann_kdtree.h"

#include <pcl_semantic/search/approximate_kd_tree.h>
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <pcl/common/transforms.h>
#include <pcl/io/pcd_io.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace pcl_semantic;
using namespace pcl_semantic::bench;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Tree = ApproximateKdTree<pcl::PointXYZ>;

namespace
{
const KdSearchParams kApproximate{KdSearchMode::Approximate};
const KdSearchParams kExact{KdSearchMode::Exact};

const char* kUsage =
    "usage: bench_kdtree [TARGET.pcd QUERY.pcd] [--query-transform tx,ty,tz,yaw] [--bucket N] "
    "[--repeat R] [--no-sweep] [--wait-quiet LOAD] [--md FILE]\n"
    "  Without files: two simulated 43440-point corridor scans 0.5 m apart.\n"
    "  --bucket N   bucket size of the main table (default: the tree's default)\n"
    "  --repeat R   timing repetitions, the fastest is reported (default 5)\n"
    "  --wait-quiet LOAD  first wait (up to 10 min) for the 1-minute load average to fall below LOAD\n"
    "  --md FILE    also write the output to FILE\n";

Cloud::Ptr
finiteOnly(const Cloud& in)
{
  Cloud::Ptr out(new Cloud);
  for (const auto& p : in)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      out->push_back(p);
  return out;
}

Cloud::Ptr
loadCloud(const std::string& path)
{
  Cloud::Ptr cloud(new Cloud);
  if (pcl::io::loadPCDFile(path, *cloud) != 0)
    throw IoError("cannot read point cloud '" + path + "'");
  return cloud;
}

struct Data
{
  Cloud::Ptr target;  ///< as loaded / simulated (may contain NaN: the tree skips them)
  Cloud::Ptr queries; ///< finite points only
  std::string description;
};

Data
simulatedCorridor()
{
  ScanSimulator sim; // corridor scene, the paper's 240 x 181 yawing scanner
  RoutePerturbation route = sim.getRoutePerturbation();
  route.step_length = 0.5;
  sim.setRoutePerturbation(route);
  const auto path = sim.groundTruthPath(2, 1);
  const SimulatedScan first = sim.simulate(path[0], ScanSimulator::scanSeed(1, 0));
  const SimulatedScan second = sim.simulate(path[1], ScanSimulator::scanSeed(1, 1));
  const Eigen::Isometry3d second_in_first = path[0].inverse() * path[1];
  Cloud moved;
  pcl::transformPointCloud(*second.cloud, moved, Eigen::Affine3f(second_in_first.matrix().cast<float>()));
  Data d;
  d.target = first.cloud;
  d.queries = finiteOnly(moved);
  d.description = "simulated corridor, two scans 0.5 m apart (" +
                  std::to_string(first.cloud->width) + " x " + std::to_string(first.cloud->height) +
                  " = " + std::to_string(first.cloud->size()) + " points per scan)";
  return d;
}

/// The command line, for the output's first line.
std::string g_command;

/// Pairs farther than this are dropped by ICP anyway (the paper's first d_max): the quality of
/// the approximation is also reported over the queries whose exact partner is this close.
constexpr double kIcpMaxDistance = 0.15;
/// eps of the approximate FLANN and nanoflann rows: an answer within (1 + eps) of the nearest distance.
constexpr float kApproximationEpsilon = 1.0f;

struct Quality
{
  double near_fraction = 0;        ///< queries with the exact partner within kIcpMaxDistance
  double near_exact_fraction = 0;  ///< ... whose approximate answer is the exact one
  double near_mean_extra_mm = 0;
  double near_lost_fraction = 0;   ///< ... whose approximate answer is beyond kIcpMaxDistance
  double exact_fraction = 0;  ///< approximate answer is the exact nearest neighbour
  double mean_extra_mm = 0;   ///< mean (approximate distance - exact distance)
  double max_extra_mm = 0;
};

Quality
approximationQuality(const Tree& tree, const Cloud& queries)
{
  Quality q;
  std::size_t equal = 0, n = 0, near = 0, near_equal = 0, near_lost = 0;
  double extra = 0, near_extra = 0;
  for (const auto& p : queries) {
    int ia, ie;
    float da, de;
    if (!tree.nearest(p, kApproximate, ia, da) || !tree.nearest(p, kExact, ie, de))
      continue;
    ++n;
    equal += ia == ie ? 1 : 0;
    const double e = std::sqrt(static_cast<double>(da)) - std::sqrt(static_cast<double>(de));
    extra += e;
    q.max_extra_mm = std::max(q.max_extra_mm, 1e3 * e);
    if (de <= kIcpMaxDistance * kIcpMaxDistance) {
      ++near;
      near_equal += ia == ie ? 1 : 0;
      near_extra += e;
      near_lost += da > kIcpMaxDistance * kIcpMaxDistance ? 1 : 0;
    }
  }
  q.near_fraction = n ? static_cast<double>(near) / n : 0.0;
  q.near_exact_fraction = near ? static_cast<double>(near_equal) / near : 0.0;
  q.near_mean_extra_mm = near ? 1e3 * near_extra / near : 0.0;
  q.near_lost_fraction = near ? static_cast<double>(near_lost) / near : 0.0;
  q.exact_fraction = n ? static_cast<double>(equal) / n : 0.0;
  q.mean_extra_mm = n ? 1e3 * extra / n : 0.0;
  return q;
}

/// Queries per second of `search(point)` over all queries, fastest of `repeat` runs.
template <typename Search>
double
queriesPerSecond(const Cloud& queries, int repeat, Search&& search, long& checksum)
{
  const double ms = fastestMs(repeat, [&] {
    long sum = 0;
    for (const auto& p : queries)
      sum += search(p);
    checksum += sum;
  });
  return 1e3 * static_cast<double>(queries.size()) / ms;
}

/// Moves the queries slightly, as one ICP iteration near convergence does: 5 mm and 0.05°.
Cloud
nudged(const Cloud& queries)
{
  Eigen::Affine3f step = Eigen::Affine3f::Identity();
  step.translate(Eigen::Vector3f(0.004f, -0.003f, 0.001f));
  step.rotate(Eigen::AngleAxisf(0.05f * static_cast<float>(M_PI) / 180.0f, Eigen::Vector3f::UnitZ()));
  Cloud out;
  pcl::transformPointCloud(queries, out, step);
  return out;
}

struct CachedResult
{
  double qps;
  double hit_rate;
};

CachedResult
cachedRun(const Tree& tree, const Cloud& queries, const Cloud& moved, int repeat, long& checksum)
{
  // Round 1 fills one hint per query (the ICP's cache); round 2, on the moved queries, is timed.
  std::vector<KdNearestHint> round1(queries.size());
  float d;
  bool hit;
  for (std::size_t i = 0; i < queries.size(); ++i)
    checksum += tree.nearestHinted(queries[i], kApproximate, round1[i], d, hit);
  std::vector<KdNearestHint> hints;
  std::size_t hits = 0;
  double best_ms = 1e300;
  for (int r = 0; r < repeat; ++r) {
    hints = round1;
    hits = 0;
    long sum = 0;
    const Stopwatch watch;
    for (std::size_t i = 0; i < moved.size(); ++i) {
      sum += tree.nearestHinted(moved[i], kApproximate, hints[i], d, hit);
      hits += hit ? 1 : 0;
    }
    best_ms = std::min(best_ms, watch.elapsedMs());
    checksum += sum;
  }
  return {1e3 * static_cast<double>(moved.size()) / best_ms,
          static_cast<double>(hits) / static_cast<double>(moved.size())};
}

/// Brute force over the finite target points, on every n-th query (about 300 of them).
double
bruteForceQps(const Cloud& target, const Cloud& queries, int repeat, std::size_t& used, long& checksum)
{
  Cloud sub;
  const std::size_t stride = std::max<std::size_t>(1, queries.size() / 300);
  for (std::size_t i = 0; i < queries.size(); i += stride)
    sub.push_back(queries[i]);
  used = sub.size();
  const Cloud::Ptr finite_target = finiteOnly(target);
  return queriesPerSecond(sub, std::min(repeat, 2), [&](const pcl::PointXYZ& p) {
    float best = std::numeric_limits<float>::infinity();
    int best_i = -1;
    for (std::size_t j = 0; j < finite_target->size(); ++j) {
      const auto& c = (*finite_target)[j];
      const float dx = c.x - p.x, dy = c.y - p.y, dz = c.z - p.z;
      const float d = dx * dx + dy * dy + dz * dz;
      if (d < best) {
        best = d;
        best_i = static_cast<int>(j);
      }
    }
    return best_i;
  }, checksum);
}

/// Share of `search`'s answers that are the exact nearest neighbour, and their mean extra
/// distance over it (mm), against our exact tree.
std::string
agreement(const Cloud& queries, const Tree& exact, const std::function<bool(const pcl::PointXYZ&, int&, float&)>& search)
{
  std::size_t n = 0, same = 0;
  double extra = 0.0;
  for (const auto& p : queries) {
    int ia, ie;
    float da, de;
    if (!search(p, ia, da) || !exact.nearest(p, kExact, ie, de))
      continue;
    ++n;
    same += ia == ie || da == de ? 1 : 0;
    extra += std::sqrt(static_cast<double>(da)) - std::sqrt(static_cast<double>(de));
  }
  return n ? fmt(100.0 * same / n, 1) + " % / " + fmt(1e3 * extra / n, 3) : "—";
}

/// The main table: every search on the same target points and the same queries.
std::string
mainTable(const Cloud::ConstPtr& target, const Cloud& queries, int bucket, int repeat, long& checksum)
{
  Tree tree;
  tree.setBucketSize(bucket);
  const double build_ms = fastestMs(repeat, [&] { tree.setInputCloud(target); });
  pcl::search::KdTree<pcl::PointXYZ> flann, flann_approx;
  const double flann_build_ms = fastestMs(repeat, [&] { flann.setInputCloud(target); });
  flann_approx.setEpsilon(kApproximationEpsilon);
  flann_approx.setInputCloud(target);
  NanoflannKdTree nano(bucket);
  const double nano_build_ms = fastestMs(repeat, [&] { nano.setInputCloud(*target); });

  pcl::Indices idx(1);
  std::vector<float> dist(1);
  auto flannSearch = [&](const pcl::search::KdTree<pcl::PointXYZ>& t) {
    return [&](const pcl::PointXYZ& p, int& i, float& d) {
      if (t.nearestKSearch(p, 1, idx, dist) < 1)
        return false;
      i = idx[0];
      d = dist[0];
      return true;
    };
  };
  auto ourSearch = [&](KdSearchMode mode) {
    return [&tree, mode](const pcl::PointXYZ& p, int& i, float& d) { return tree.nearest(p, {mode}, i, d); };
  };
  auto nanoSearch = [&](float eps) {
    return [&nano, eps](const pcl::PointXYZ& p, int& i, float& d) { return nano.nearest(p, i, d, eps); };
  };
  auto qps = [&](auto&& search) {
    return queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
      int i = -1;
      float d;
      search(p, i, d);
      return i;
    }, checksum);
  };
  const double flann_qps = qps(flannSearch(flann));
  MarkdownTable t({"method", "build (ms)", "queries/s", "vs FLANN exact", "answers: the exact nearest / mean extra distance (mm)"},
                  "lrrrr");
  auto row = [&](const std::string& name, double build, double q, const std::string& quality) {
    t.addRow({name, build >= 0 ? fmt(build, 2) : "", fmt(q, 0), fmt(q / flann_qps, 2) + "×", quality});
  };
  row("ApproximateKdTree, approximate (paper: plain descent), nearest()", build_ms, qps(ourSearch(KdSearchMode::Approximate)),
      agreement(queries, tree, ourSearch(KdSearchMode::Approximate)));
  row("ApproximateKdTree, approximate, nearestKSearch k=1", -1,
      queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
        tree.nearestKSearch(p, 1, kApproximate, idx, dist);
        return idx[0];
      }, checksum), "");
  const Cloud moved = nudged(queries);
  const CachedResult cached = cachedRun(tree, queries, moved, repeat, checksum);
  row("ApproximateKdTree, cached (BEST CASE: hints pre-warmed, queries then moved by 5 mm / 0.05°; hit rate " +
          fmt(100.0 * cached.hit_rate, 1) + " %)", -1, cached.qps, "as approximate");
  row("ApproximateKdTree, exact (backtracking), nearest()", -1, qps(ourSearch(KdSearchMode::Exact)), "100 % / 0");
  row("pcl::search::KdTree (FLANN), exact, nearestKSearch k=1", flann_build_ms, flann_qps, "100 % / 0");
  row("pcl::search::KdTree (FLANN), eps " + fmt(kApproximationEpsilon, 1) + ", nearestKSearch k=1", -1,
      qps(flannSearch(flann_approx)), agreement(queries, tree, flannSearch(flann_approx)));
  if (kNanoflannAvailable) {
    row(nanoflannDescription() + ", exact, leaf size " + std::to_string(bucket), nano_build_ms, qps(nanoSearch(0.0f)),
        agreement(queries, tree, nanoSearch(0.0f)));
    row(nanoflannDescription() + ", eps " + fmt(kApproximationEpsilon, 1), -1, qps(nanoSearch(kApproximationEpsilon)),
        agreement(queries, tree, nanoSearch(kApproximationEpsilon)));
  }
  else
    t.addRow({"nanoflann", nanoflannDescription()});
  return t.str();
}

int
run(const CommandLine& cl)
{
  cl.requirePositional(0, 2);
  if (cl.positional().size() == 1)
    throw UsageError("give both TARGET.pcd and QUERY.pcd, or neither");
  const int repeat = cl.getInteger("--repeat", 5, 1, 1000);
  const int bucket = cl.getInteger("--bucket", Tree::kDefaultBucketSize, 1, 100000);

  Data data;
  if (cl.positional().empty())
    data = simulatedCorridor();
  else {
    data.target = loadCloud(cl.positional()[0]);
    Cloud::Ptr queries = loadCloud(cl.positional()[1]);
    const std::string tf = cl.get("--query-transform", "");
    if (!tf.empty()) {
      std::vector<float> v;
      std::stringstream ss(tf);
      std::string item;
      while (std::getline(ss, item, ','))
        v.push_back(std::stof(item));
      if (v.size() != 4)
        throw UsageError("--query-transform needs tx,ty,tz,yaw");
      Eigen::Affine3f t = Eigen::Affine3f::Identity();
      t.translate(Eigen::Vector3f(v[0], v[1], v[2]));
      t.rotate(Eigen::AngleAxisf(v[3], Eigen::Vector3f::UnitZ()));
      Cloud moved;
      pcl::transformPointCloud(*queries, moved, t);
      *queries = moved;
    }
    data.queries = finiteOnly(*queries);
    data.description = cl.positional()[0] + " (" + std::to_string(data.target->size()) +
                       " points), queries " + cl.positional()[1];
  }
  const Cloud::ConstPtr target = data.target;
  const Cloud& queries = *data.queries;
  long checksum = 0;
  if (cl.has("--wait-quiet"))
    waitForQuiet(cl.getNumber("--wait-quiet", 1.0, 0.0, 1000.0), 600.0);
  std::string out;

  appendf(out, "# bench_kdtree\n\nCommand: `%s`\n\n%s\n\n%s; %zu finite queries (the same for every search, "
              "against the same target points); one core; fastest of %d runs\n\n",
              g_command.c_str(), machineLine().c_str(), data.description.c_str(), queries.size(), repeat);

  // ---- main table ----
  appendf(out, "%s\n", mainTable(target, queries, bucket, repeat, checksum).c_str());
  std::size_t brute_queries = 0;
  const double brute_qps = bruteForceQps(*target, queries, repeat, brute_queries, checksum);
  appendf(out, "Brute force (%zu queries): %.0f queries/s. The cached row is a best case: each query's leaf "
              "hint was filled on the same queries just before, and the timed queries are those moved by 5 mm "
              "and 0.05° (one ICP iteration near convergence); far from convergence the hit rate and the "
              "speed-up are lower (bench_registration: plain vs cached search per ICP iteration). Approximate "
              "FLANN / nanoflann return a point within (1 + eps) of the nearest distance.\n\n",
              brute_queries, brute_qps);

  Tree tree;
  tree.setBucketSize(bucket);
  tree.setInputCloud(target);
  const Cloud moved = nudged(queries);
  const Quality quality = approximationQuality(tree, queries);
  appendf(out, "\nbucket %d, split %s, %d leaves, depth %d.  Approximate answers: %.1f %% are the "
              "exact nearest neighbour; mean extra distance %.3f mm, max %.1f mm.  Over the "
              "%.1f %% of queries with a partner within %.2f m: %.1f %% exact, mean extra %.3f mm, "
              "%.2f %% lose their partner (approximate answer beyond %.2f m).\n\n",
              bucket, tree.getSplitRule() == KdSplitRule::Median ? "median" : "box centre",
              tree.getNumLeaves(), tree.getDepth(), 100.0 * quality.exact_fraction,
              quality.mean_extra_mm, quality.max_extra_mm, 100.0 * quality.near_fraction,
              kIcpMaxDistance, 100.0 * quality.near_exact_fraction, quality.near_mean_extra_mm,
              100.0 * quality.near_lost_fraction, kIcpMaxDistance);

  // ---- sweep ----
  if (!cl.has("--no-sweep")) {
    appendf(out, "| split | bucket | build (ms) | approx q/s | cached q/s (hit %%) | exact q/s | "
                               "approx = exact | mean extra (mm) | near: approx = exact | near: mean extra (mm) | "
                "near: lost |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const KdSplitRule rule : {KdSplitRule::Median, KdSplitRule::BoxCentre})
      for (const int b : {1, 2, 4, 8, 10, 16, 32}) {
        Tree t;
        t.setSplitRule(rule);
        t.setBucketSize(b);
        const double bms = fastestMs(repeat, [&] { t.setInputCloud(target); });
        const double aq = queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
          int i;
          float d;
          t.nearest(p, kApproximate, i, d);
          return i;
        }, checksum);
        const double eq = queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
          int i;
          float d;
          t.nearest(p, kExact, i, d);
          return i;
        }, checksum);
        const CachedResult c = cachedRun(t, queries, moved, repeat, checksum);
        const Quality qu = approximationQuality(t, queries);
        appendf(out, "| %s | %d | %.2f | %.0f | %.0f (%.1f) | %.0f | %.1f %% | %.3f | %.1f %% | "
                    "%.3f | %.2f %% |\n",
                    rule == KdSplitRule::Median ? "median" : "box centre", b, bms, aq, c.qps,
                    100.0 * c.hit_rate, eq, 100.0 * qu.exact_fraction, qu.mean_extra_mm,
                    100.0 * qu.near_exact_fraction, qu.near_mean_extra_mm,
                    100.0 * qu.near_lost_fraction);
      }
  }
  appendf(out, "\n(checksum %ld) Load average at the end: %s.\n", checksum, loadAverage().c_str());
  std::fputs(out.c_str(), stdout);
  if (cl.has("--md"))
    writeText(cl.get("--md", ""), out);
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  g_command = "bench_kdtree";
  for (int i = 1; i < argc; ++i)
    g_command += std::string(" ") + argv[i];
  return runTool("bench_kdtree", kUsage, run, argc, argv, {"--no-sweep"},
                 {"--bucket", "--repeat", "--query-transform", "--wait-quiet", "--md"});
}
