// bench_scaling: registration time and peak memory against the number of points per scan.
//
// The paper's yawing scanner at four resolutions (120 x 91, 240 x 181, 480 x 362, 960 x 724
// points: about 11k, 43k, 174k and 700k points per scan) scans the first stops of a simulated
// sequence; consecutive pairs are registered from their odometry guess by our semantic ICP
// (forest and single tree, all points and reduced points) and by pcl::IterativeClosestPoint
// with the same d_max schedule.  Each resolution runs in a child process of its own (this
// program re-executed), so its peak memory is its own; inside the child the kernel's peak-RSS
// mark is reset before each method (/proc/self/clear_refs), so "peak during registration" is
// that method's working memory on top of the scans already in memory.
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/io/detail/atomic_file.h>
#include "bench_support.h"
#include "heap_meter.h"
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <pcl/console/print.h>
#include <pcl/registration/icp.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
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
    "usage: bench_scaling [--scene corridor|arena] [--pairs N] [--seed S] [--repeat R]\n"
    "                     [--sizes WxH,WxH,...] [--no-pcl-above N] [--method-budget S] [--md FILE]\n"
    "  Time per registered pair and peak memory against points per scan.\n"
    "  --sizes         scanner resolutions, profiles x points per profile\n"
    "                  (default 120x91,240x181,480x362,960x724)\n"
    "  --pairs N       consecutive pairs per resolution, time is the mean per pair (default 3)\n"
    "  --repeat R      runs per method, the median is reported (default 3)\n"
    "  --no-pcl-above N  skip pcl::IterativeClosestPoint above N points per scan (default 200000)\n"
    "  --method-budget S  a method is not run again once its runs took S seconds (default 30)\n"
    "  --md FILE       write the table\n";

/// A "VmXXX:   1234 kB" value of /proc/self/status, in kB (-1 if absent).
long
procStatusKb(const std::string& key)
{
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(key + ":", 0) == 0)
      return std::stol(line.substr(key.size() + 1));
  return -1;
}

/// Resets the kernel's peak-RSS mark (VmHWM) to the current RSS; false if not allowed.
bool
resetPeakRss()
{
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  f.flush();
  return static_cast<bool>(f);
}

class CountingIcp : public pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>
{
public:
  int iterations() const { return nr_iterations_; }
};

struct MethodSpec
{
  const char* id;
  const char* name;
};
const std::vector<MethodSpec> kMethods = {
    {"forest_all", "ours (defaults: forest, cached approximate search), all points"},
    {"tree_all", "ours: single tree, cached approximate search, all points"},
    {"forest_reduced", "ours (defaults), reduced points (voxel 0.1 m)"},
    {"pcl_all", "pcl::IterativeClosestPoint, FLANN, d_max 0.15 -> 0.05 m, all points"}};

/// Scans the self-hit region is learned from (SelfHitRegion's minimum).
constexpr int kSelfHitLearnScans = 6;
std::string g_command;

/// Child: one resolution; prints "RESULT key=value ..." lines.
int
runChild(const CommandLine& cl)
{
  const int width = cl.getInteger("--child-width", 240, 1, 100000);
  const int height = cl.getInteger("--child-height", 181, 2, 100000);
  const int num_pairs = cl.getInteger("--pairs", 3, 1, 1000);
  const int seed = cl.getInteger("--seed", 1, 0, 1 << 30);
  const int repeat = cl.getInteger("--repeat", 3, 1, 1000);
  const bool run_pcl = cl.has("--child-pcl");
  const double budget_ms = 1000.0 * cl.getNumber("--method-budget", 30.0, 0.0, 1e6);
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);

  ScannerModel scanner;
  scanner.setNumProfiles(width);
  scanner.setPointsPerProfile(height);
  ScanSimulator simulator(Scene::byName(cl.get("--scene", "corridor")), scanner);
  // The robot's self-hits are learned as pcl_semantic_map learns them (SelfHitRegion needs 6
  // scans), so no method is pulled towards no motion by points fixed in the sensor frame.
  const std::vector<SimulatedScan> scans =
      simulator.simulateSequence(std::max(num_pairs + 1, kSelfHitLearnScans), seed);
  std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr> learn_from;
  for (const SimulatedScan& scan : scans)
    learn_from.push_back(scan.cloud);
  SelfHitRegion self_hits;
  self_hits.learn(learn_from);

  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> classifier;
  classifier.setArtefactRegion(self_hits);
  LabelPreservingReduction reduction;
  reduction.setVoxelSize(0.1);
  const std::size_t used_scans = static_cast<std::size_t>(num_pairs + 1);
  std::vector<Labelled::Ptr> all(used_scans), reduced(used_scans);
  std::vector<Xyz::Ptr> xyz(used_scans);
  double classify_ms = 0.0;
  for (std::size_t k = 0; k < used_scans; ++k) {
    Labelled::Ptr labelled_points(new Labelled);
    Labelled& labelled = *labelled_points;
    Labelled small;
    const Stopwatch t0;
    classifier.setInputCloud(scans[k].cloud);
    classifier.filter(labelled);
    classify_ms += t0.elapsedMs();
    reduction.setInputCloud(labelled_points);
    reduction.filter(small);
    all[k] = withoutArtefacts(labelled);
    reduced[k] = withoutArtefacts(small);
    xyz[k].reset(new Xyz);
    for (const auto& p : *all[k])
      xyz[k]->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  }
  // Only the clouds the registrations read stay alive.
  const long setup_peak_kb = procStatusKb("VmHWM");

  std::size_t all_points = 0, reduced_points = 0;
  for (int k = 1; k <= num_pairs; ++k) {
    all_points += all[k]->size();
    reduced_points += reduced[k]->size();
  }

  std::cout << "SCAN width=" << width << " height=" << height << " raw=" << scans[0].cloud->size()
            << " all=" << all_points / num_pairs << " reduced=" << reduced_points / num_pairs
            << " classify_ms=" << fmt(classify_ms / used_scans, 2) << " setup_peak_kb=" << setup_peak_kb
            << "\n";

  std::size_t largest_source = 0;
  for (int k = 1; k <= num_pairs; ++k)
    largest_source = std::max(largest_source, all[k]->size());

  for (const auto& spec : kMethods) {
    const std::string id = spec.id;
    if (id == "pcl_all" && !run_pcl)
      continue;
    std::function<int(int)> run; // registers pair (k source, k-1 target); returns iterations
    Icp icp;
    CountingIcp pcl_icp;
    // The aligned output clouds are sized before the heap count starts, as a caller that reuses
    // them has them: the table adds their bytes separately.
    Xyz aligned_xyz;
    aligned_xyz.reserve(largest_source);
    Labelled aligned;
    aligned.reserve(largest_source);
    if (id == "pcl_all") {
      pcl_icp.setTransformationEpsilon(1e-8);
      pcl_icp.setTransformationRotationEpsilon(std::cos(1e-3));
      pcl_icp.setEuclideanFitnessEpsilon(1e-6);
      run = [&](int k) {
        const Eigen::Matrix4f guess =
            (scans[k - 1].odometry_pose.inverse() * scans[k].odometry_pose).matrix().cast<float>();
        pcl_icp.setInputSource(xyz[k]);
        pcl_icp.setInputTarget(xyz[k - 1]);
        pcl_icp.setMaxCorrespondenceDistance(0.15);
        pcl_icp.setMaximumIterations(15);
        pcl_icp.align(aligned_xyz, guess);
        const int first = pcl_icp.iterations();
        pcl_icp.setMaxCorrespondenceDistance(0.05);
        pcl_icp.setMaximumIterations(50 - first);
        pcl_icp.align(aligned_xyz, pcl_icp.getFinalTransformation());
        return first + pcl_icp.iterations();
      };
    }
    else {
      icp.setSemantic(id != "tree_all");
      const bool use_all = id != "forest_reduced";
      run = [&, use_all](int k) {
        const Eigen::Matrix4f guess =
            (scans[k - 1].odometry_pose.inverse() * scans[k].odometry_pose).matrix().cast<float>();
        icp.setInputTarget(use_all ? all[k - 1] : reduced[k - 1]);
        icp.setInputSource(use_all ? all[k] : reduced[k]);
        icp.align(aligned, guess);
        return icp.getResult().iterations;
      };
    }
    const long rss_before_kb = procStatusKb("VmRSS");
    const bool reset = resetPeakRss();
    const std::size_t heap_before = heap_meter::liveBytes();
    heap_meter::resetPeak();
    std::vector<double> per_pair_ms; // median over runs of the mean per pair
    int iterations = 0;
    const Stopwatch method_start;
    for (int r = 0; r < repeat; ++r) {
      if (r > 0 && method_start.elapsedMs() > budget_ms)
        break; // slow methods are timed fewer times (the table says how often)
      const Stopwatch t0;
      int its = 0;
      for (int k = 1; k <= num_pairs; ++k)
        its += run(k);
      per_pair_ms.push_back(t0.elapsedMs() / num_pairs);
      iterations = its;
    }
    const long peak_kb = procStatusKb("VmHWM");
    const std::size_t heap_peak_extra = heap_meter::peakBytes() - heap_before;
    // What the ICP keeps for its last target, per point of that target's trees.
    const double kept_per_point =
        id == "pcl_all" ? -1.0
                        : double(icp.getTargetMemoryBytes()) /
                              double((id == "forest_reduced" ? reduced : all)[num_pairs - 1]->size());
    std::cout << "RESULT id=" << id << " ms=" << fmt(median(per_pair_ms), 3)
              << " runs=" << per_pair_ms.size() << " iterations=" << fmt(double(iterations) / num_pairs, 1) << " rss_before_kb=" << rss_before_kb
              << " peak_kb=" << peak_kb << " peak_reset=" << (reset ? 1 : 0)
              << " heap_meter=" << (heap_meter::available() ? 1 : 0) << " heap_peak_extra=" << heap_peak_extra
              << " kept_per_point=" << fmt(kept_per_point, 1) << "\n";
    std::cout.flush();
  }
  return 0;
}

std::map<std::string, std::string>
parseFields(const std::string& line)
{
  std::map<std::string, std::string> f;
  std::istringstream in(line);
  std::string token;
  in >> token; // tag
  while (in >> token) {
    const auto eq = token.find('=');
    if (eq != std::string::npos)
      f[token.substr(0, eq)] = token.substr(eq + 1);
  }
  return f;
}

std::string
selfPath()
{
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0)
    throw IoError("cannot find this program's path (/proc/self/exe)");
  buf[n] = '\0';
  return buf;
}

int
body(const CommandLine& cl)
{
  cl.requirePositional(0, 0);
  if (cl.has("--child-width"))
    return runChild(cl);

  const std::string scene = cl.get("--scene", "corridor");
  const int num_pairs = cl.getInteger("--pairs", 3, 1, 1000);
  const int seed = cl.getInteger("--seed", 1, 0, 1 << 30);
  const int repeat = cl.getInteger("--repeat", 3, 1, 1000);
  const double no_pcl_above = cl.getNumber("--no-pcl-above", 200000, 0, 1e18);
  const double budget_s = cl.getNumber("--method-budget", 30.0, 0.0, 1e6);
  std::vector<std::pair<int, int>> sizes;
  {
    std::istringstream in(cl.get("--sizes", "120x91,240x181,480x362,960x724"));
    std::string item;
    while (std::getline(in, item, ',')) {
      int w = 0, h = 0;
      char x = 0;
      std::istringstream s(item);
      if (!(s >> w >> x >> h) || x != 'x' || w < 1 || h < 2)
        throw UsageError("--sizes: expected WxH,WxH,... , got '" + item + "'");
      sizes.emplace_back(w, h);
    }
  }
  if (scene.find_first_of(" '\"\\$`;&|") != std::string::npos)
    throw UsageError("--scene: not a scene name: '" + scene + "'");

  const std::string self = selfPath();
  struct Row { std::map<std::string, std::string> scan; std::map<std::string, std::map<std::string, std::string>> results; };
  std::vector<Row> rows;
  for (const auto& [w, h] : sizes) {
    const bool pcl = double(w) * h <= no_pcl_above; // its row is missing above that
    const std::string cmd = "'" + self + "' --child-width " + std::to_string(w) + " --child-height " +
                            std::to_string(h) + " --pairs " + std::to_string(num_pairs) + " --seed " +
                            std::to_string(seed) + " --repeat " + std::to_string(repeat) + " --method-budget " + fmt(budget_s, 3) + " --scene " + scene +
                            (pcl ? " --child-pcl" : "");
    std::cerr << "bench_scaling: " << w << " x " << h << " ...\n";
    FILE* pipe = popen(cmd.c_str(), "r");
    if (!pipe)
      throw IoError("cannot run '" + cmd + "'");
    Row row;
    char buf[4096];
    while (std::fgets(buf, sizeof buf, pipe)) {
      const std::string line(buf);
      std::cerr << "  " << line;
      if (line.rfind("SCAN ", 0) == 0)
        row.scan = parseFields(line);
      else if (line.rfind("RESULT ", 0) == 0) {
        auto f = parseFields(line);
        row.results[f["id"]] = f;
      }
    }
    const int status = pclose(pipe);
    if (status != 0 || row.scan.empty())
      throw IoError("the measurement at " + std::to_string(w) + " x " + std::to_string(h) + " failed");
    rows.push_back(row);
  }

  std::ostringstream md;
  md << "# bench_scaling\n\nCommand: `" << g_command << "`\n\n";
  md << "Machine: " << std::thread::hardware_concurrency() << " cores (nproc), " << cpuModel() << ".\n\n";
  md << "Scene `" << scene << "`, seed " << seed << ", the paper's yawing scanner at each resolution; " << num_pairs
     << " consecutive pairs (scan k source, scan k-1 target, odometry guess) per resolution. Time = median over "
     << repeat << " runs (fewer once a method's runs took " << fmt(budget_s, 0)
     << " s) of the mean time per pair, including the search-tree builds; iterations = mean per pair. "
        "Artefact and non-finite points removed (the robot's self-hits learned from the first "
     << std::max(num_pairs + 1, kSelfHitLearnScans) << " scans, as pcl_semantic_map does). Memory: the input = the labelled clouds the registrations read ("
     << sizeof(PointXYZSemantic) << " bytes per point: all points of " << num_pairs + 1
     << " scans, plus their reduced and XYZ copies). \"Heap peak\" = the most bytes allocated and not yet freed "
        "(every malloc of the process, counted by bench/heap_meter.cpp) during the method's runs, less those before "
        "them: the registration's working memory, with what the ICP keeps for its target. The aligned output clouds "
        "are sized before the count starts (as by a caller that reuses them); \"with the output\" adds one source "
        "cloud (0.5× of a pair's input) for a caller that does not. \"RSS peak\" = "
        "the kernel's peak-RSS mark during the runs (reset just before) less the RSS before: it also counts pages "
        "the allocator keeps after a free, and is negative when the runs reuse pages freed before them. \"Kept per "
        "target point\" = SemanticIterativeClosestPoint::getTargetMemoryBytes() after the last pair, over its "
        "target's points: trees, index lists and normals. \"Process peak\" = VmHWM of the child process after "
        "setting up the scans.\n\n";
  md << "| scan (profiles x points) | points per scan | used points per source scan | method | ms per pair | runs | "
        "µs per point | iterations per pair | µs per point and iteration | heap peak (MB) | heap peak / one "
        "source+target pair's input | with the output / pair's input | RSS peak / pair's input | kept per target point (bytes) |\n";
  md << "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& row : rows) {
    const auto& s = row.scan;
    const double all_pts = std::stod(s.at("all")), reduced_pts = std::stod(s.at("reduced"));
    for (const auto& spec : kMethods) {
      const auto it = row.results.find(spec.id);
      if (it == row.results.end())
        continue;
      const auto& f = it->second;
      const double used = std::string(spec.id) == "forest_reduced" ? reduced_pts : all_pts;
      const double ms = std::stod(f.at("ms"));
      const double its = std::stod(f.at("iterations"));
      const double rss_extra_mb = (std::stod(f.at("peak_kb")) - std::stod(f.at("rss_before_kb"))) / 1024.0;
      const double heap_mb = std::stod(f.at("heap_peak_extra")) / (1024.0 * 1024.0);
      const bool heap_counted = f.at("heap_meter") == "1";
      const double kept = std::stod(f.at("kept_per_point"));
      // One pair's input to this method: source + target points.
      const double bytes_per_point =
          std::string(spec.id) == "pcl_all" ? double(sizeof(pcl::PointXYZ)) : double(sizeof(PointXYZSemantic));
      const double pair_input_mb = 2.0 * used * bytes_per_point / (1024.0 * 1024.0);
      md << "| " << s.at("width") << " x " << s.at("height") << " | " << s.at("raw") << " | " << s.at("all")
         << (std::string(spec.id) == "forest_reduced" ? " (reduced " + s.at("reduced") + ")" : std::string())
         << " | " << spec.name << " | " << fmt(ms, 1) << " | " << f.at("runs") << " | " << fmt(1000.0 * ms / used, 3) << " | " << fmt(its, 1)
         << " | " << fmt(1000.0 * ms / used / std::max(1.0, its), 4) << " | "
         << (heap_counted ? fmt(heap_mb, 1) : std::string("n/a")) << " | "
         << (heap_counted ? fmt(heap_mb / pair_input_mb, 2) + "×" : std::string("n/a")) << " | "
         << (heap_counted ? fmt(heap_mb / pair_input_mb + 0.5, 2) + "×" : std::string("n/a")) << " | "
         << (f.at("peak_reset") == "1" ? fmt(rss_extra_mb / pair_input_mb, 2) + "×" : std::string("n/a")) << " | "
         << (kept >= 0.0 ? fmt(kept, 1) : std::string("–")) << " |\n";
    }
  }
  md << "\nProcess peak (VmHWM) after simulating, classifying and preparing the scans: ";
  for (std::size_t i = 0; i < rows.size(); ++i)
    md << (i ? "; " : "") << rows[i].scan.at("width") << " x " << rows[i].scan.at("height") << ": "
       << fmt(std::stod(rows[i].scan.at("setup_peak_kb")) / 1024.0, 0) << " MB";
  md << ". Classification per scan: ";
  for (std::size_t i = 0; i < rows.size(); ++i)
    md << (i ? "; " : "") << rows[i].scan.at("raw") << " points: " << rows[i].scan.at("classify_ms") << " ms";
  md << ".\n";
  const std::string table = md.str();
  std::cout << table;
  if (cl.has("--md"))
    writeFileAtomically(cl.get("--md", ""), [&](const std::string& tmp) {
      std::ofstream f(tmp);
      f << table;
      return static_cast<bool>(f);
    });
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  g_command = "bench_scaling";
  for (int i = 1; i < argc; ++i)
    g_command += std::string(" ") + argv[i];
  return runTool("bench_scaling", kUsage, body, argc, argv, {"--child-pcl"},
                 {"--scene", "--pairs", "--seed", "--repeat", "--sizes", "--no-pcl-above", "--method-budget", "--md",
                  "--child-width", "--child-height"});
}
