// bench_classifier: agreement of the gradient classifier with the simulator's ground-truth
// labels. Table 1: organized scans, confusion matrices for the default (central) and the paper
// mode, sigma 0/30/50 mm, both scenes. Table 2: unorganized copies of the same scans (shuffled
// with NaNs dropped; voxel-filtered at 5 and 10 cm with the ground truth of the nearest
// original point), each with the method GradientClassifier picks and with the local-surface
// method given the sensor or not. --real-scans DIR: instead, the labelling speed (points/s) on
// the first N scanNNN.pcd files of DIR, unorganized real scans, with the defaults.
// Usage: bench_classifier [--scans N] [--unorganized-only] [--real-scans DIR]
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numeric>
#include <random>

using namespace pcl_semantic;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
const char* kUsage = "usage: bench_classifier [--scans N] [--unorganized-only] [--robot kurt3d|wheeled|compact|none]\n"
                     "                        [--real-scans DIR]\n"
                     "  --real-scans: labelling speed on DIR/scan000.pcd ... (N scans, best of 3 runs each)\n"
                     "  --robot: the simulated robot (default kurt3d); with --robot, organized scans are also\n"
                     "  labelled with the self-hit region learned from the sequence (SelfHitRegion, >= 6 scans)\n";

/// confusion[truth][predicted] over valid points whose truth is not unknown or artefact.
using Confusion = std::array<std::array<std::size_t, kNumLabels>, kNumLabels>;

void
accumulate(const pcl::PointCloud<PointXYZSemantic>& out, const std::vector<std::uint32_t>& truth, Confusion& confusion)
{
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (truth[i] == 0 || truth[i] == 4 || !std::isfinite(out[i].x))
      continue;
    ++confusion[truth[i]][out[i].label < kNumLabels ? out[i].label : 0];
  }
}

/// Agreement and per-class recall (floor, object, ceiling) in percent.
std::array<double, 4>
summary(const Confusion& confusion)
{
  std::size_t total = 0, good = 0;
  std::array<double, 4> s{};
  for (std::uint32_t t = 1; t <= 3; ++t) {
    std::size_t row = 0;
    for (std::uint32_t p = 0; p < kNumLabels; ++p)
      row += confusion[t][p];
    total += row;
    good += confusion[t][t];
    s[t] = row ? 100.0 * confusion[t][t] / row : 0.0;
  }
  s[0] = total ? 100.0 * good / total : 0.0;
  return s;
}

void
organizedTable(const CommandLine& cl, int scans)
{
  std::printf("| scene | sigma (mm) | mode | agreement | floor→floor | object→object | ceiling→ceiling | ms/scan |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const std::string scene_name : {"corridor", "arena"}) {
    for (double sigma : {0.0, 0.03, 0.05}) {
      ScannerModel scanner;
      scanner.setRangeNoiseSigma(sigma);
      ScanSimulator sim(Scene::byName(scene_name), scanner);
      sim.setRobot(RobotModel::byName(cl.get("--robot", "kurt3d")));
      const auto sequence = sim.simulateSequence(scans, 7);
      // The self-hit region learned from the sequence (empty with fewer than 6 scans).
      SelfHitRegion self_hits;
      std::vector<SelfHitRegion::Cloud::ConstPtr> clouds;
      for (const auto& s : sequence)
        clouds.push_back(s.cloud);
      self_hits.learn(clouds);
      for (auto mode : {Classifier::Mode::Central, Classifier::Mode::Paper}) {
        Confusion confusion{};
        double ms = 0;
        for (const auto& s : sequence) {
          Classifier c;
          c.setMode(mode);
          c.setSigma(0.03); // the classifier keeps the nominal sensor sigma whatever the noise
          c.setArtefactRegion(self_hits);
          c.setInputCloud(s.cloud);
          if (cl.has("--smoothing"))
            c.setRangeSmoothing(cl.getInteger("--smoothing", 2, 0, 20));
          if (cl.has("--central-dmin") && mode == Classifier::Mode::Central)
            c.setMinDistance(cl.getNumber("--central-dmin", 0.06, 0.001, 1.0));
          pcl::PointCloud<PointXYZSemantic> out;
          const Stopwatch t0;
          c.filter(out);
          ms += t0.elapsedMs();
          std::vector<std::uint32_t> truth(out.size());
          for (std::size_t i = 0; i < out.size(); ++i)
            truth[i] = (*s.labels)[i].label;
          accumulate(out, truth, confusion);
        }
        const auto sm = summary(confusion);
        std::printf("| %s | %.0f | %s | %.2f %% | %.2f %% | %.2f %% | %.2f %% | %.2f |\n", scene_name.c_str(),
                    sigma * 1000, mode == Classifier::Mode::Central ? "central (default)" : "paper", sm[0], sm[1],
                    sm[2], sm[3], ms / scans);
        if (sigma == 0.03) {
          std::printf("|   | confusion (rows truth, cols predicted: unknown floor object ceiling artefact) | | |\n");
          for (std::uint32_t t = 1; t <= 3; ++t)
            std::printf("|   | %s: %zu %zu %zu %zu %zu | | |\n", labelName(t), confusion[t][0], confusion[t][1],
                        confusion[t][2], confusion[t][3], confusion[t][4]);
        }
      }
    }
  }
}

/// An unorganized copy of a scan with its ground truth: NaNs dropped, shuffled; then, for
/// leaf > 0, pcl::VoxelGrid at that leaf, each centroid carrying the label of the nearest
/// original point.
void
unorganizedCopy(const SimulatedScan& scan, double leaf, std::uint32_t seed, pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud,
                std::vector<std::uint32_t>& truth)
{
  cloud.reset(new pcl::PointCloud<pcl::PointXYZ>);
  truth.clear();
  for (std::size_t i = 0; i < scan.cloud->size(); ++i)
    if (std::isfinite((*scan.cloud)[i].x)) {
      cloud->push_back((*scan.cloud)[i]);
      truth.push_back((*scan.labels)[i].label);
    }
  std::vector<std::size_t> order(cloud->size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  pcl::PointCloud<pcl::PointXYZ>::Ptr shuffled(new pcl::PointCloud<pcl::PointXYZ>);
  std::vector<std::uint32_t> shuffled_truth;
  for (const auto i : order) {
    shuffled->push_back((*cloud)[i]);
    shuffled_truth.push_back(truth[i]);
  }
  if (leaf > 0) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setLeafSize(leaf, leaf, leaf);
    grid.setInputCloud(shuffled);
    cloud.reset(new pcl::PointCloud<pcl::PointXYZ>);
    grid.filter(*cloud);
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(shuffled);
    pcl::Indices nn(1);
    std::vector<float> d(1);
    truth.resize(cloud->size());
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      tree.nearestKSearch((*cloud)[i], 1, nn, d);
      truth[i] = shuffled_truth[nn[0]];
    }
  }
  else {
    cloud = shuffled;
    truth = shuffled_truth;
  }
  cloud->width = static_cast<std::uint32_t>(cloud->size());
  cloud->height = 1;
  cloud->is_dense = true;
  cloud->sensor_origin_ = scan.cloud->sensor_origin_; // (0,0,0): the scan is in its sensor frame
}

void
unorganizedTable(int scans)
{
  std::printf("| scene | sigma (mm) | copy | classifier | method | points/scan | agreement | floor→floor | "
              "object→object | ceiling→ceiling | ms/scan |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  struct Variant { const char* name; bool recovery; bool sensor_unknown; };
  const Variant variants[] = {{"default", true, false},
                              {"local surface, sensor from cloud", false, false},
                              {"local surface, sensor unknown", false, true}};
  for (const std::string scene_name : {"corridor", "arena"})
    for (double sigma : {0.0, 0.03}) {
      ScannerModel scanner;
      scanner.setRangeNoiseSigma(sigma);
      ScanSimulator sim(Scene::byName(scene_name), scanner);
      const auto sequence = sim.simulateSequence(scans, 7);
      for (double leaf : {0.0, 0.05, 0.10}) {
        std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> clouds(sequence.size());
        std::vector<std::vector<std::uint32_t>> truths(sequence.size());
        std::size_t points = 0;
        for (std::size_t k = 0; k < sequence.size(); ++k) {
          unorganizedCopy(sequence[k], leaf, 11 + static_cast<std::uint32_t>(k), clouds[k], truths[k]);
          points += clouds[k]->size();
        }
        char copy[64];
        if (leaf > 0)
          std::snprintf(copy, sizeof(copy), "voxel %.0f cm", leaf * 100);
        else
          std::snprintf(copy, sizeof(copy), "shuffled");
        for (const Variant& v : variants) {
          if (leaf > 0 && v.recovery)
            continue; // same as "sensor from cloud": a voxel grid has no scan pattern
          Confusion confusion{};
          double ms = 0;
          std::string method;
          for (std::size_t k = 0; k < sequence.size(); ++k) {
            Classifier c;
            c.setSigma(0.03); // nominal sensor sigma, as in table 1
            c.setScanGridRecovery(v.recovery);
            c.setSensorOriginUnknown(v.sensor_unknown);
            c.setInputCloud(clouds[k]);
            pcl::PointCloud<PointXYZSemantic> out;
            const Stopwatch t0;
            c.filter(out);
            ms += t0.elapsedMs();
            accumulate(out, truths[k], confusion);
            method = Classifier::methodName(c.getMethod());
          }
          const auto sm = summary(confusion);
          std::printf("| %s | %.0f | %s | %s | %s | %zu | %.2f %% | %.2f %% | %.2f %% | %.2f %% | %.1f |\n",
                      scene_name.c_str(), sigma * 1000, copy, leaf > 0 && !v.sensor_unknown ? "default" : v.name,
                      method.c_str(), points / sequence.size(), sm[0], sm[1], sm[2], sm[3], ms / scans);
        }
      }
    }
}

/// Labelling speed on real scans with the defaults: best of 3 runs a scan (the machine may be
/// shared), in points per second, with the method picked and the label shares.
void
realScansTable(const std::string& folder, int scans)
{
  std::printf("| scan | points | method | floor | object | ceiling | ms (best of 3) | M points/s |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  double total_ms = 0.0;
  std::size_t total_points = 0;
  for (int k = 0; k < scans; ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "scan%03d.pcd", k);
    const std::string path = folder + "/" + name;
    if (!std::filesystem::exists(path))
      break;
    pcl::PointCloud<pcl::PointXYZ>::Ptr scan(new pcl::PointCloud<pcl::PointXYZ>);
    if (pcl::io::loadPCDFile(path, *scan) != 0)
      throw InputError("cannot read " + path);
    double best = 1e300;
    Classifier classifier;
    pcl::PointCloud<PointXYZSemantic> labelled;
    for (int run = 0; run < 3; ++run) {
      classifier.setInputCloud(scan);
      Stopwatch stopwatch;
      classifier.filter(labelled);
      best = std::min(best, stopwatch.elapsedMs());
    }
    const auto& counts = classifier.getLabelCounts();
    const double n = static_cast<double>(scan->size());
    std::printf("| %s | %zu | %s | %.1f %% | %.1f %% | %.1f %% | %.1f | %.2f |\n", name, scan->size(),
                Classifier::methodName(classifier.getMethod()), 100.0 * counts[1] / n, 100.0 * counts[2] / n,
                100.0 * counts[3] / n, best, n / best / 1000.0);
    total_ms += best;
    total_points += scan->size();
  }
  if (total_ms > 0)
    std::printf("\nAll: %zu points in %.1f ms, %.2f M points/s\n", total_points, total_ms,
                total_points / total_ms / 1000.0);
}

int
run(const CommandLine& cl)
{
  cl.requirePositional(0, 0);
  const int scans = cl.getInteger("--scans", 4, 1, 64);
  if (cl.has("--real-scans")) {
    realScansTable(cl.get("--real-scans", ""), scans);
    return 0;
  }
  if (!cl.has("--unorganized-only")) {
    std::printf("Organized scans:\n\n");
    organizedTable(cl, scans);
    std::printf("\n");
  }
  std::printf("Unorganized copies (classifier sigma 30 mm; the sensor origin in the cloud is (0,0,0), "
              "where the simulated sensor was):\n\n");
  unorganizedTable(scans);
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("bench_classifier", kUsage, run, argc, argv, {"--unorganized-only"},
                 {"--scans", "--smoothing", "--central-dmin", "--robot", "--real-scans"});
}
