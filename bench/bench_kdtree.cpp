// bench_kdtree: build time and single-core query throughput of ApproximateKdTree (approximate,
// exact, cached) against pcl::search::KdTree (FLANN) and brute force, the quality of the
// approximate answers, and a bucket-size / split-rule sweep.
//
// Without file arguments it simulates two overlapping 43440-point scans (paper's yawing
// scanner, 240 x 181) of the "corridor" scene 0.5 m apart; the second scan, moved into the
// first one's frame by the ground-truth poses, provides the queries (the correspondence search
// of a converged ICP).  With TARGET.pcd QUERY.pcd the query cloud is used as given, or moved by
// --query-transform tx,ty,tz,yaw (yaw in radians about z).
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <pcl/common/transforms.h>
#include <pcl/io/pcd_io.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace pcl_semantic;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Tree = ApproximateKdTree<pcl::PointXYZ>;

namespace
{
const KdSearchParams kApproximate{KdSearchMode::Approximate};
const KdSearchParams kExact{KdSearchMode::Exact};
} // namespace

namespace
{
const char* kUsage =
    "usage: bench_kdtree [TARGET.pcd QUERY.pcd] [--query-transform tx,ty,tz,yaw] [--bucket N] "
    "[--repeat R] [--no-sweep]\n"
    "  Without files: two simulated 43440-point corridor scans 0.5 m apart.\n"
    "  --bucket N   bucket size of the main table (default: the tree's default)\n"
    "  --repeat R   timing repetitions, the fastest is reported (default 5)\n";

using Clock = std::chrono::steady_clock;

double
msSince(Clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// Fastest of `repeat` runs of f (ms): the least disturbed by the other work on the machine.
template <typename F>
double
fastestMs(int repeat, F&& f)
{
  double best = 1e300;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, msSince(t0));
  }
  return best;
}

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

/// Pairs farther than this are dropped by ICP anyway (the paper's first d_max): the quality of
/// the approximation is also reported over the queries whose exact partner is this close.
constexpr double kIcpMaxDistance = 0.15;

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
  // Round 1 fills one leaf hint per query; round 2, on the moved queries, is timed.
  std::vector<int> round1(queries.size(), -1);
  float d;
  bool hit;
  for (std::size_t i = 0; i < queries.size(); ++i)
    checksum += tree.nearestCached(queries[i], kApproximate, round1[i], d, hit);
  std::vector<int> hints;
  std::size_t hits = 0;
  double best_ms = 1e300;
  for (int r = 0; r < repeat; ++r) {
    hints = round1;
    hits = 0;
    long sum = 0;
    const auto t0 = Clock::now();
    for (std::size_t i = 0; i < moved.size(); ++i) {
      sum += tree.nearestCached(moved[i], kApproximate, hints[i], d, hit);
      hits += hit ? 1 : 0;
    }
    best_ms = std::min(best_ms, msSince(t0));
    checksum += sum;
  }
  return {1e3 * static_cast<double>(moved.size()) / best_ms,
          static_cast<double>(hits) / static_cast<double>(moved.size())};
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

  std::printf("## bench_kdtree\n\n%s; %zu finite queries; one core; fastest of %d runs\n\n",
              data.description.c_str(), queries.size(), repeat);

  // ---- main table ----
  Tree tree;
  tree.setBucketSize(bucket);
  const double build_ms = fastestMs(repeat, [&] { tree.setInputCloud(target); });
  pcl::search::KdTree<pcl::PointXYZ> flann;
  const double flann_build_ms = fastestMs(repeat, [&] { flann.setInputCloud(target); });

  pcl::Indices idx(1);
  std::vector<float> dist(1);
  const double flann_qps = queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
    flann.nearestKSearch(p, 1, idx, dist);
    return idx[0];
  }, checksum);

  // nearest() takes its parameters per call; the nearestKSearch rows go through PCL's
  // interface, which reads the tree's defaults (setSearchMode).
  tree.setSearchMode(KdSearchMode::Approximate);
  const double approx_qps = queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
    int i;
    float d;
    tree.nearest(p, kApproximate, i, d);
    return i;
  }, checksum);
  const double approx_pcl_qps = queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
    tree.nearestKSearch(p, 1, idx, dist);
    return idx[0];
  }, checksum);
  const Cloud moved = nudged(queries);
  const CachedResult cached = cachedRun(tree, queries, moved, repeat, checksum);
  tree.setSearchMode(KdSearchMode::Exact);
  const double exact_qps = queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
    int i;
    float d;
    tree.nearest(p, kExact, i, d);
    return i;
  }, checksum);
  const double exact_pcl_qps = queriesPerSecond(queries, repeat, [&](const pcl::PointXYZ& p) {
    tree.nearestKSearch(p, 1, idx, dist);
    return idx[0];
  }, checksum);

  // Brute force on a subsample of the queries.
  Cloud sub;
  const std::size_t stride = std::max<std::size_t>(1, queries.size() / 300);
  for (std::size_t i = 0; i < queries.size(); i += stride)
    sub.push_back(queries[i]);
  Cloud::Ptr finite_target = finiteOnly(*target);
  const double brute_qps = queriesPerSecond(sub, std::min(repeat, 2), [&](const pcl::PointXYZ& p) {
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

  std::printf("| method | build (ms) | queries/s | vs FLANN |\n|---|---:|---:|---:|\n");
  auto row = [&](const char* name, double b, double qps) {
    if (b >= 0)
      std::printf("| %s | %.2f | %.0f | %.1fx |\n", name, b, qps, qps / flann_qps);
    else
      std::printf("| %s | | %.0f | %.1fx |\n", name, qps, qps / flann_qps);
  };
  row("ApproximateKdTree approximate, nearest()", build_ms, approx_qps);
  row("ApproximateKdTree approximate, nearestKSearch k=1", -1, approx_pcl_qps);
  std::printf("| ApproximateKdTree cached (moved queries, hit rate %.1f %%) | | %.0f | %.1fx |\n",
              100.0 * cached.hit_rate, cached.qps, cached.qps / flann_qps);
  row("ApproximateKdTree exact, nearest()", -1, exact_qps);
  row("ApproximateKdTree exact, nearestKSearch k=1", -1, exact_pcl_qps);
  row("pcl::search::KdTree (FLANN) nearestKSearch k=1", flann_build_ms, flann_qps);
  std::printf("| brute force (%zu queries) | | %.0f | %.3fx |\n", sub.size(), brute_qps,
              brute_qps / flann_qps);

  const Quality quality = approximationQuality(tree, queries);
  std::printf("\nbucket %d, split %s, %d leaves, depth %d.  Approximate answers: %.1f %% are the "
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
    std::printf("| split | bucket | build (ms) | approx q/s | cached q/s (hit %%) | exact q/s | "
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
        std::printf("| %s | %d | %.2f | %.0f | %.0f (%.1f) | %.0f | %.1f %% | %.3f | %.1f %% | "
                    "%.3f | %.2f %% |\n",
                    rule == KdSplitRule::Median ? "median" : "box centre", b, bms, aq, c.qps,
                    100.0 * c.hit_rate, eq, 100.0 * qu.exact_fraction, qu.mean_extra_mm,
                    100.0 * qu.near_exact_fraction, qu.near_mean_extra_mm,
                    100.0 * qu.near_lost_fraction);
      }
  }
  std::printf("\n(checksum %ld)\n", checksum);
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("bench_kdtree", kUsage, run, argc, argv, {"--no-sweep"},
                 {"--bucket", "--repeat", "--query-transform"});
}
