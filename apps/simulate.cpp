// pcl_semantic_simulate: writes a simulated scan sequence with ground truth (scans, label
// clouds, odometry and ground-truth poses) into a sequence directory (see sequence_io.h).

#include <tool_support/command_line.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/detail/atomic_file.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
const char* const kName = "pcl_semantic_simulate";

const char* const kUsage =
    "usage: pcl_semantic_simulate OUTDIR [--scene NAME] [--scans N] [--seed S] [--sigma M]\n"
    "                             [--profiles W] [--points H] [--multibeam] [--robot NAME]\n"
    "\n"
    "Simulates a robot driving through a scene and taking 360 deg scans; writes\n"
    "OUTDIR/scanNNN.pcd (organized PointXYZ, sensor frame, NaN = no return, binary),\n"
    "OUTDIR/scanNNN_labels.pcd (PointXYZSemantic ground-truth labels, same points),\n"
    "OUTDIR/odometry.txt and OUTDIR/groundtruth.txt (TUM, index = scan number).\n"
    "OUTDIR is created if missing; an older sequence there is replaced as a whole once the\n"
    "new one is complete (a directory holding other files is refused).\n"
    "\n"
    "  --scene NAME    corridor (default) or arena\n"
    "  --scans N       number of scans, >= 1 (default 32)\n"
    "  --seed S        random seed, 0..4294967295 (default 1); same seed, same files\n"
    "  --sigma M       range noise standard deviation in metres, >= 0 (default: scanner's)\n"
    "  --profiles W    vertical profiles per 360 deg = cloud width (default 240)\n"
    "  --points H      points per profile = cloud height (default 181)\n"
    "  --multibeam     Velodyne HDL-64E-like scanner (2000 x 64, -24.8..+2 deg)\n"
    "                  instead of the paper's yawing SICK scanner\n"
    "  --robot NAME    the robot the scanner sits on (its self-hits are labelled artefact):\n"
    "                  kurt3d (default; scanner 0.50 m above the floor), wheeled (large base,\n"
    "                  scanner on a mast at 1.20 m), compact (small tracked robot, 0.30 m),\n"
    "                  none (no robot, scanner at 0.50 m)\n"
    "  --help          this text\n";

struct Options
{
  std::string out_dir;
  std::string scene;
  int scans = 32;
  std::uint32_t seed = 1;
  bool have_sigma = false;
  double sigma = 0.0;
  int profiles = -1;  ///< -1: the scanner model's default
  int points = -1;
  bool multibeam = false;
  std::string robot;
};

std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted = true; }

/// The files of a simulated sequence: the only ones an older OUTDIR may hold to be replaced.
bool
isSequenceFile(const std::string& name)
{
  static const std::regex sequence_file("scan[0-9]+(_labels)?\\.pcd|odometry\\.txt|groundtruth\\.txt");
  return std::regex_match(name, sequence_file);
}

Options
parseOptions(const CommandLine& cl)
{
  cl.requirePositional(1, 1);
  Options o;
  o.out_dir = cl.positional().front();
  o.scene = cl.get("--scene", "corridor");
  const std::vector<std::string> known = Scene::knownNames();
  if (std::find(known.begin(), known.end(), o.scene) == known.end()) {
    std::string names;
    for (const std::string& n : known)
      names += (names.empty() ? "" : ", ") + n;
    throw UsageError("--scene: unknown scene '" + o.scene + "' (known scenes: " + names + ")");
  }
  o.scans = cl.getInteger("--scans", 32, 1, 100000);
  const double seed = cl.getNumber("--seed", 1.0, 0.0, 4294967295.0);
  if (seed != std::floor(seed))
    throw UsageError("--seed expects a whole number, got '" + cl.get("--seed", "") + "'");
  o.seed = static_cast<std::uint32_t>(seed);
  o.have_sigma = cl.has("--sigma");
  o.sigma = cl.getNumber("--sigma", 0.0, 0.0, 10.0);
  o.profiles = cl.getInteger("--profiles", -1, 1, 100000);
  o.points = cl.getInteger("--points", -1, 2, 100000);
  o.multibeam = cl.has("--multibeam");
  o.robot = cl.get("--robot", "kurt3d");
  const std::vector<std::string> robots = RobotModel::knownNames();
  if (std::find(robots.begin(), robots.end(), o.robot) == robots.end()) {
    std::string names;
    for (const std::string& n : robots)
      names += (names.empty() ? "" : ", ") + n;
    throw UsageError("--robot: unknown robot '" + o.robot + "' (known robots: " + names + ")");
  }
  return o;
}

/// What the simulation produced, for the summary.
struct SimulationStats
{
  double simulate_ms = 0.0;
  std::size_t returns = 0;
};

/// Simulates every scan into `out`: scans, label clouds, odometry and ground truth. False if
/// interrupted.
bool
writeSequence(const AtomicDirectory& out, const ScanSimulator& simulator, const Options& o,
              const std::vector<Eigen::Isometry3d>& groundtruth, const std::vector<Eigen::Isometry3d>& odometry,
              SimulationStats& stats)
{
  PoseList odometry_poses, groundtruth_poses;
  for (int k = 0; k < o.scans; ++k) {
    if (g_interrupted)
      return false;
    const Stopwatch start;
    const SimulatedScan scan = simulator.simulate(groundtruth[k], ScanSimulator::scanSeed(o.seed, k));
    stats.simulate_ms += start.elapsedMs();
    for (const auto& p : scan.cloud->points)
      stats.returns += std::isfinite(p.x) ? 1 : 0;
    saveScan(out.file(scanFileName(k)), *scan.cloud);
    saveLabelledScan(out.file(labelFileName(k)), *scan.labels);
    odometry_poses.emplace_back(k, odometry[k]);
    groundtruth_poses.emplace_back(k, groundtruth[k]);
  }
  writeTumPoses(out.file("odometry.txt"), odometry_poses);
  writeTumPoses(out.file("groundtruth.txt"), groundtruth_poses);
  return true;
}

int
run(const Options& o)
{
  ScannerModel scanner = o.multibeam ? ScannerModel::velodyneHdl64e() : ScannerModel::yawingSick();
  if (o.profiles > 0)
    scanner.setNumProfiles(o.profiles);
  if (o.points > 0)
    scanner.setPointsPerProfile(o.points);
  if (o.have_sigma)
    scanner.setRangeNoiseSigma(o.sigma);

  ScanSimulator simulator(Scene::byName(o.scene), scanner);
  simulator.setRobot(RobotModel::byName(o.robot));

  // Every file goes into a temporary directory that replaces OUTDIR as a whole at the end:
  // no scans of an earlier, longer run survive, and a failed run leaves the old set intact.
  AtomicDirectory out(o.out_dir, isSequenceFile);

  const std::vector<Eigen::Isometry3d> groundtruth = simulator.groundTruthPath(o.scans, o.seed);
  const std::vector<Eigen::Isometry3d> odometry = simulator.odometryFromPath(groundtruth, o.seed);

  std::printf("scene %s, robot %s, scanner %s (%d profiles x %d points, sigma %.4g m, max range %.4g m), "
              "%d scans, seed %u\n",
              o.scene.c_str(), o.robot.c_str(), scanner.getName().c_str(), scanner.getNumProfiles(),
              scanner.getPointsPerProfile(), scanner.getRangeNoiseSigma(), scanner.getMaxRange(),
              o.scans, o.seed);

  std::signal(SIGINT, onSignal); // so that the temporary directory is removed on Ctrl-C
  std::signal(SIGTERM, onSignal);
  SimulationStats stats;
  try {
    if (!writeSequence(out, simulator, o, groundtruth, odometry, stats)) {
      std::fprintf(stderr, "%s: interrupted; no output written\n", kName);
      return 130;
    }
  }
  catch (const IoError& e) {
    throw IoError(out.inTargetTerms(e.what())); // name OUTDIR/scanNNN.pcd, not the temporary
  }
  out.commit();
  const std::string odometry_file = (fs::path(o.out_dir) / "odometry.txt").string();
  const std::string groundtruth_file = (fs::path(o.out_dir) / "groundtruth.txt").string();

  double path_length = 0.0;
  for (int k = 1; k < o.scans; ++k)
    path_length += (groundtruth[k].translation() - groundtruth[k - 1].translation()).norm();
  const std::size_t rays = static_cast<std::size_t>(scanner.numRays()) * o.scans;
  std::printf("wrote %s/%s .. %s (organized PointXYZ, binary)\n", o.out_dir.c_str(),
              scanFileName(0).c_str(), scanFileName(o.scans - 1).c_str());
  std::printf("wrote %s/%s .. %s (PointXYZSemantic ground-truth labels)\n", o.out_dir.c_str(),
              labelFileName(0).c_str(), labelFileName(o.scans - 1).c_str());
  std::printf("wrote %s, %s (TUM, index = scan number)\n", odometry_file.c_str(),
              groundtruth_file.c_str());
  std::printf("returns %.1f %% of %zu rays, path %.2f m, simulation %.1f ms per scan\n",
              100.0 * stats.returns / rays, rays, path_length, stats.simulate_ms / o.scans);
  return 0;
}

int
simulateTool(const CommandLine& cl) { return run(parseOptions(cl)); }
} // namespace

int
main(int argc, char** argv)
{
  return runTool(kName, kUsage, simulateTool, argc, argv, {"--multibeam"},
                 {"--scene", "--scans", "--seed", "--sigma", "--profiles", "--points", "--robot"});
}
