// bench_real_pairs: the real sample pairs registered from the same guess, with the same d_max
// schedule, cap and epsilons, by our semantic ICP in paper mode and with the defaults (forest
// and single tree each: the paper's forest-vs-tree comparison on real scans), by
// pcl::IterativeClosestPoint, pcl::NormalDistributionsTransform and Open3D's ICP.
//
// Pairs: PCL's room scans (NDT tutorial guess), two 3DTK pairs (odometry guess), KITTI 00
// frames 95 -> 94 (identity guess; ground truth from KITTI's poses), ETH apartment cloud_1 ->
// cloud_0 (identity guess; libpointmatcher's result as reference, not ground truth). The first
// d_max of every method is wide enough for the pair's guess (see each table's title), then
// 0.05 m from iteration 15.
#include "bench_support.h"
#include "peers/open3d_icp.h"
#include "peers/pcl_peers.h"

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/io/kitti_reader.h>
#include <pcl_semantic/io/profile_organizer.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/uos_reader.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <tool_support/classify_scan.h>
#include <tool_support/command_line.h>

#include <pcl/console/print.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

using namespace pcl_semantic;
using namespace pcl_semantic::bench;
using Cloud = pcl::PointCloud<PointXYZSemantic>;
using Xyz = pcl::PointCloud<pcl::PointXYZ>;
using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;

namespace
{
const char* kUsage =
    "usage: bench_real_pairs [DATA_DIR] [--repeat R] [--md FILE] [--json FILE] [--wait-quiet LOAD] [--ours-only]\n"
    "  DATA_DIR      the shared sample data (default: ../shared/data beside the source tree)\n"
    "  --repeat R    runs of each fast method (< 10 s), the median time is reported (default 3)\n"
    "  --md FILE     the tables as printed;  --json FILE  the numbers\n"
    "  --wait-quiet LOAD  first wait (up to 10 min) for the 1-minute load average to fall below LOAD\n"
    "  --ours-only   only our rows (no PCL or Open3D peers): minutes instead of an hour\n";

std::string g_command;
constexpr int kMaxIterations = 100;
const ConvergenceRule kRule; // 0.1 mm, 0.001 rad, relative MSE change 1e-6

/// One real pair and what it is compared with.
struct Case
{
  std::string title;
  Cloud::Ptr source, target;  ///< labelled; null when the classifier cannot label the clouds
  std::string unlabelled_why; ///< why the semantic rows are skipped
  Xyz::Ptr source_xyz, target_xyz; ///< finite, not on the robot: what every method matches
  Eigen::Matrix4f guess = Eigen::Matrix4f::Identity();
  double first_max_distance = 0.15; ///< with a guess: d_max of iterations 0..14, then 0.05 m
  /// No guess (the identity): every method gets the tools' no-guess schedule
  /// (DistanceSchedule::withoutGuess(), what pcl_semantic_register uses without --guess).
  bool no_guess = false;
  Eigen::Matrix4f reference = Eigen::Matrix4f::Identity();
  std::string reference_name; ///< "ground truth", "libpointmatcher's result" or "" (ours, defaults, forest)
  bool truth = false;
};

/// What one method did.
struct Row
{
  std::string method, key;
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  int iterations = -1;
  int subset_iterations = 0; ///< ours: of which on the source subset
  bool converged = false;
  double ms = 0.0;
  std::string split; ///< ours: build / search / estimation / other
  std::string note;
};

/// Labels a scan as pcl_semantic_register does (classifyScan: no self-hit region learned
/// from two scans; `robot`: the --robot-box a user of that robot gives, if any).
Cloud::Ptr
classify(const Xyz::Ptr& cloud, bool rows, const SelfHitRegion& robot = SelfHitRegion())
{
  return classifyScan(cloud, rows, false, robot);
}

Xyz::Ptr
finite(const Xyz& in)
{
  Xyz::Ptr out(new Xyz);
  for (const auto& p : in)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      out->push_back(p);
  return out;
}

void
setLabelled(Case& c, const Cloud::Ptr& source, const Cloud::Ptr& target)
{
  c.source = withoutArtefacts(*source);
  c.target = withoutArtefacts(*target);
  c.source_xyz = toXyz(*c.source);
  c.target_xyz = toXyz(*c.target);
}

Case
roomCase(const std::filesystem::path& data)
{
  // The robot under this scanner: 24 k points per scan within 1 m of the sensor, z −0.80 …
  // −0.09 m (the floor is at −1.3 m), so the user's --robot-box -0.6,-0.9,-1.0,0.6,0.7,0.0.
  // Without it (the default for a pair: nothing to learn from) the robot's points, fixed in
  // the sensor frame, pull every method towards no motion: docs/bench/real_pairs_no_robot_box.md.
  SelfHitRegion robot;
  robot.setBox(Eigen::Vector3f(-0.6f, -0.9f, -1.0f), Eigen::Vector3f(0.6f, 0.7f, 0.0f));
  auto load = [&](const char* name) {
    const auto raw = loadScan((data / "pcl_room_scans" / name).string());
    return classify(organizeProfiles(*raw, ProfileOrganizerOptions(), name).cloud, false, robot);
  };
  Case c;
  setLabelled(c, load("room_scan2.pcd"), load("room_scan1.pcd"));
  c.guess.topLeftCorner<3, 3>() = Eigen::AngleAxisf(0.6931f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  c.guess.topRightCorner<3, 1>() = Eigen::Vector3f(1.79387f, 0.720047f, 0.f);
  c.first_max_distance = 1.0; // the guess is ~0.7 m off
  c.title = "room_scan2 → room_scan1 (NDT tutorial guess, ~0.7 m off; first d_max 1.0 m; robot box)";
  return c;
}

Case
tdtkCase(const std::filesystem::path& data, int k)
{
  char a[32], b[32], pa[32], pb[32];
  std::snprintf(a, sizeof a, "scan%03d.3d", k);
  std::snprintf(b, sizeof b, "scan%03d.3d", k - 1);
  std::snprintf(pa, sizeof pa, "scan%03d.pose", k);
  std::snprintf(pb, sizeof pb, "scan%03d.pose", k - 1);
  const auto dir = data / "3dtk_dat";
  Case c;
  setLabelled(c, classify(readUosScan((dir / a).string()).cloud, false), classify(readUosScan((dir / b).string()).cloud, false));
  const Eigen::Isometry3d odo = readUosPose((dir / pb).string()).inverse() * readUosPose((dir / pa).string());
  c.guess = odo.matrix().cast<float>();
  c.first_max_distance = 0.5; // odometry ~6 cm and ~3.5° off: ~0.3 m at 5 m range
  c.title = std::string("3DTK ") + a + " → " + b + " (odometry guess; first d_max 0.5 m)";
  return c;
}

/// KITTI's Velodyne-frame relative pose of frame 95 in frame 94: inv(Tr)·P_i·Tr per frame.
Eigen::Matrix4f
kittiTruth(const std::filesystem::path& dir)
{
  std::ifstream calib(dir / "calib.txt");
  std::string line;
  Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
  while (std::getline(calib, line))
    if (line.rfind("Tr:", 0) == 0) {
      std::istringstream in(line.substr(3));
      for (int i = 0; i < 12; ++i)
        in >> tr(i / 4, i % 4);
    }
  const PoseList poses = readKittiPoses((dir / "poses.txt").string());
  const Eigen::Matrix4d v94 = tr.inverse() * poses.at(0).second.matrix() * tr;
  const Eigen::Matrix4d v95 = tr.inverse() * poses.at(1).second.matrix() * tr;
  return (v94.inverse() * v95).cast<float>();
}

Case
kittiCase(const std::filesystem::path& data)
{
  const auto dir = data / "kitti00_frames_94_95";
  auto load = [&](const char* name) {
    const auto sweep = readKittiBin((dir / "velodyne" / name).string());
    return classify(organizeVelodyne(*sweep, VelodyneOrganizerOptions(), name).cloud, false);
  };
  Case c;
  setLabelled(c, load("000095.bin"), load("000094.bin"));
  c.no_guess = true; // 0.47 m and 1.2° from the identity: ~0.9 m at 20 m range
  c.reference = kittiTruth(dir);
  c.reference_name = "KITTI ground truth";
  c.truth = true;
  c.title = "KITTI 00 Velodyne frame 95 → 94 (identity guess, truth 0.47 m / 1.24° away; the no-guess schedule 1 m → 0.05 m)";
  return c;
}

Case
ethCase(const std::filesystem::path& data)
{
  const auto dir = data / "eth_apartment";
  const auto source = loadScan((dir / "cloud_1.pcd").string());
  const auto target = loadScan((dir / "cloud_0.pcd").string());
  Case c;
  c.source_xyz = finite(*source);
  c.target_xyz = finite(*target);
  try {
    setLabelled(c, classify(source, false), classify(target, false));
  }
  catch (const std::exception& e) {
    c.unlabelled_why = std::string("the classifier cannot label these unorganized clouds (") + e.what() +
                       "): semantic rows skipped";
  }
  c.no_guess = true; // 0.61 m and 6.5° from the identity
  Eigen::Matrix4f r;
  r << 0.993552f, -0.113149f, 0.00713103f, 0.60831f, 0.113181f, 0.993565f, -0.00425984f, -0.00387758f,
      -0.00660312f, 0.00503951f, 0.999965f, 0.0107267f, 0, 0, 0, 1;
  c.reference = r;
  c.reference_name = "libpointmatcher's result (not ground truth)";
  c.title = "ETH apartment cloud_1 → cloud_0 (unorganized; identity guess; the no-guess schedule 1 m → 0.05 m)";
  return c;
}

/// Share of source points with a target point within 5 cm, and their RMS distance: a
/// label-blind yardstick, the same for every method.
std::string
overlapCell(const Xyz& source, const ApproximateKdTree<pcl::PointXYZ>& target_tree, const Eigen::Matrix4f& t)
{
  double sum = 0;
  std::size_t n = 0;
  for (const auto& p : source) {
    pcl::PointXYZ q;
    q.getVector3fMap() = t.topLeftCorner<3, 3>() * p.getVector3fMap() + t.topRightCorner<3, 1>();
    int index;
    float d;
    if (target_tree.nearest(q, {KdSearchMode::Exact, 0.05f}, index, d)) {
      sum += d;
      ++n;
    }
  }
  const double share = source.empty() ? 0.0 : double(n) / source.size();
  return fmt(100.0 * share, 1) + " % / " + fmt(n ? 100.0 * std::sqrt(sum / n) : 0.0, 2) + " cm";
}

/// Runs `f` once, and again up to `repeat` times in all if the first run took under 10 s;
/// the row's time is the median.
Row
timed(int repeat, const std::function<Row()>& f)
{
  std::vector<double> times;
  Row row;
  for (int r = 0; r < repeat; ++r) {
    const Stopwatch watch;
    row = f();
    times.push_back(watch.elapsedMs());
    if (times.front() > 10000.0)
      break;
  }
  row.ms = median(times);
  return row;
}

/// What a row of ours changes from the defaults.
enum class OursVariant
{
  Defaults,
  PointToPoint,    ///< the paper's metric (with the table's point-to-point schedule)
  PlaneEveryStep,  ///< point to plane in the coarse steps too
  AllPoints        ///< no source subset: every point in every iteration
};

/// Our ICP on the case, in paper mode or with the defaults (or a variant of them), forest or
/// single tree.
Row
oursRow(const Case& c, const DistanceSchedule& schedule, bool paper, bool forest,
        OursVariant variant = OursVariant::Defaults)
{
  Icp icp;
  // Each variant: its one setting, and its name and key in the table.
  const char* name = "defaults";
  const char* key = "default-";
  if (paper) {
    setPaperPreset(icp, forest);
    name = "paper mode";
    key = "paper-";
  }
  else
    icp.setSemantic(forest);
  switch (variant) {
  case OursVariant::Defaults:
    break;
  case OursVariant::PointToPoint:
    icp.setErrorMetric(ErrorMetric::PointToPoint);
    name = "defaults, point-to-point metric";
    key = "default-p2p-";
    break;
  case OursVariant::PlaneEveryStep:
    icp.setCoarseStepsPointToPoint(false);
    name = "defaults, point to plane in every step";
    key = "default-plane-all-";
    break;
  case OursVariant::AllPoints:
    icp.setSourceSubset(SourceSubset{1, 1.0});
    name = "defaults, source subset off (all points in every iteration)";
    key = "default-nosubset-";
    break;
  }
  icp.setMaxDistanceSchedule(schedule.steps());
  icp.setMaximumIterations(kMaxIterations);
  icp.setInputSource(c.source);
  icp.setInputTarget(c.target);
  Cloud aligned;
  icp.align(aligned, c.guess);
  const RegistrationResult& r = icp.getResult();
  Row row;
  row.method = std::string("ours, ") + name + ", " + (forest ? "forest" : "single tree");
  row.key = std::string(key) + (forest ? "forest" : "tree");
  row.transform = icp.getFinalTransformation();
  row.iterations = r.iterations;
  row.subset_iterations = r.subset_iterations;
  row.converged = r.converged;
  row.split = fmt(r.build_ms, 1) + " / " + fmt(r.search_ms, 1) + " / " + fmt(r.estimation_ms, 1) + " / " +
              fmt(r.time_ms - r.build_ms - r.search_ms - r.estimation_ms, 1);
  return row;
}

Row
peerRow(const std::string& method, const std::string& key, const PeerOutcome& o)
{
  Row row;
  row.method = method;
  row.key = key;
  row.transform = o.transform;
  row.iterations = o.iterations;
  row.converged = o.converged;
  return row;
}

/// Every method on one case.
std::vector<Row>
runCase(const Case& c, int repeat, bool ours_only)
{
  const DistanceSchedule schedule =
      c.no_guess ? DistanceSchedule::withoutGuess(ErrorMetric::PointToPoint) : DistanceSchedule({{0, c.first_max_distance}, {15, 0.05}});
  // The point-to-plane metric (our defaults): the same first stage, down to its own last d_max.
  const DistanceSchedule plane_schedule =
      c.no_guess ? DistanceSchedule::withoutGuess(ErrorMetric::PointToPlane)
                 : DistanceSchedule::coarseToFine(c.first_max_distance, DistanceSchedule::kPlaneFinal,
                                                  DistanceSchedule::kWithoutGuessIterationsPerStep);
  std::vector<Row> rows;
  if (c.source) {
    for (const bool paper : {true, false})
      for (const bool forest : {false, true})
        rows.push_back(timed(repeat, [&] { return oursRow(c, paper ? schedule : plane_schedule, paper, forest); }));
    rows.push_back(timed(repeat, [&] { return oursRow(c, schedule, false, true, OursVariant::PointToPoint); }));
    rows.push_back(timed(repeat, [&] { return oursRow(c, plane_schedule, false, true, OursVariant::PlaneEveryStep); }));
    rows.push_back(timed(repeat, [&] { return oursRow(c, plane_schedule, false, true, OursVariant::AllPoints); }));
  }
  if (ours_only)
    return rows;
  rows.push_back(timed(repeat, [&] {
    CountingIcp icp;
    setPclEpsilons(icp, kRule);
    return peerRow("pcl::IterativeClosestPoint, FLANN", "pcl-icp",
                   pclScheduled(icp, c.source_xyz, c.target_xyz, c.guess, schedule, kMaxIterations, kRule));
  }));
  rows.push_back(timed(repeat, [&] {
    CountingGicp gicp;
    setGicpEpsilons(gicp, kRule);
    return peerRow("pcl::GeneralizedIterativeClosestPoint", "pcl-gicp",
                   pclScheduled(gicp, c.source_xyz, c.target_xyz, c.guess, schedule, kMaxIterations, kRule));
  }));
  rows.push_back(timed(repeat, [&] {
    CountingNdt ndt;
    setNdtParameters(ndt, kRule, kMaxIterations);
    return peerRow("pcl::NormalDistributionsTransform (1 m cells, step 0.1)", "pcl-ndt",
                   ndtAlign(ndt, c.source_xyz, c.target_xyz, c.guess, kRule));
  }));
  for (const auto& [objective, own_schedule] :
       {std::pair{Open3dIcp::Objective::PointToPoint, false}, std::pair{Open3dIcp::Objective::PointToPlane, false},
        std::pair{Open3dIcp::Objective::PointToPlane, true}}) {
    const bool plane = objective == Open3dIcp::Objective::PointToPlane;
    const std::string name = std::string("Open3D ICP point-to-") + (plane ? "plane" : "point") +
                             (own_schedule ? ", our point-to-plane schedule" : "");
    const DistanceSchedule& used = own_schedule ? plane_schedule : schedule;
    if (!open3dAvailable()) {
      Row row;
      row.method = name;
      row.note = open3dDescription();
      rows.push_back(row);
      continue;
    }
    Open3dIcp icp(objective);
    icp.addCloud(0, *c.source_xyz);
    icp.addCloud(1, *c.target_xyz);
    Row row = timed(repeat, [&] {
      const Open3dOutcome o = icp.align(0, 1, c.guess, used, kMaxIterations);
      return peerRow(name, std::string(plane ? "open3d-plane" : "open3d-point") + (own_schedule ? "-plane-schedule" : ""),
                     {o.transform, -1, false});
    });
    const Open3dOutcome counted = icp.alignInstrumented(0, 1, c.guess, used, kMaxIterations, kRule);
    row.iterations = counted.iterations;
    row.converged = counted.converged;
    rows.push_back(row);
  }
  return rows;
}

/// One case's table; the reference is the case's own, else our defaults' forest result.
std::string
caseTable(const Case& c, const std::vector<Row>& rows, Eigen::Matrix4f& reference)
{
  reference = c.reference;
  std::string reference_name = c.reference_name;
  if (reference_name.empty()) {
    reference_name = "ours, defaults, forest (no ground truth)";
    for (const Row& r : rows)
      if (r.key == "default-forest")
        reference = r.transform;
  }
  ApproximateKdTree<pcl::PointXYZ> target_tree;
  target_tree.setInputCloud(c.target_xyz);
  MarkdownTable t({"method", "translation (m)", "yaw (°)", "iterations", "converged", "time (ms)",
                   "build / search / estimation / other (ms)", "Δt / ΔR vs " + reference_name + " (cm / °)",
                   "source points within 5 cm / their RMS"},
                  "lrrrrrrrr");
  std::vector<Row> all = rows;
  Row guess;
  guess.method = "the guess alone";
  guess.transform = c.guess;
  all.insert(all.begin(), guess);
  if (!c.reference_name.empty()) {
    Row ref;
    ref.method = c.reference_name;
    ref.transform = c.reference;
    all.insert(all.begin() + 1, ref);
  }
  for (const Row& r : all) {
    if (!r.note.empty()) {
      t.addRow({r.method, r.note});
      continue;
    }
    const Eigen::Matrix4f& m = r.transform;
    const PoseError e = relativePoseError(m, Eigen::Isometry3d(reference.cast<double>()));
    const bool registered = !r.key.empty();
    t.addRow({r.method, fmt(m(0, 3), 4) + " " + fmt(m(1, 3), 4) + " " + fmt(m(2, 3), 4),
              fmt(std::atan2(m(1, 0), m(0, 0)) * 180.0 / M_PI, 3),
              registered ? (r.iterations < 0           ? "—"
                            : r.subset_iterations > 0 ? std::to_string(r.iterations) + " (" +
                                                            std::to_string(r.subset_iterations) + " on the subset)"
                                                      : std::to_string(r.iterations))
                         : "—",
              registered ? (r.converged ? "yes" : "no") : "—", registered ? fmt(r.ms, 0) : "—",
              r.split.empty() ? "—" : r.split, fmt(e.translation_cm, 2) + " / " + fmt(e.rotation_deg, 3),
              overlapCell(*c.source_xyz, target_tree, m)});
  }
  std::string out = "### " + c.title + "\n\n" + std::to_string(c.source_xyz->size()) + " source and " +
                    std::to_string(c.target_xyz->size()) + " target points (finite, not on the robot) for every method.";
  if (!c.unlabelled_why.empty())
    out += " ETH: " + c.unlabelled_why + ".";
  return out + "\n\n" + t.str() + "\n";
}

/// The paper's forest-vs-tree comparison, one line per case.
void
addForestVsTree(MarkdownTable& t, const Case& c, const std::vector<Row>& rows)
{
  auto get = [&](const char* key) -> const Row* {
    for (const Row& r : rows)
      if (r.key == key)
        return &r;
    return nullptr;
  };
  std::vector<std::string> cells = {c.title.substr(0, c.title.find(" ("))};
  for (const char* mode : {"paper-", "default-"}) {
    const Row* tree = get((std::string(mode) + "tree").c_str());
    const Row* forest = get((std::string(mode) + "forest").c_str());
    if (!tree || !forest) {
      cells.insert(cells.end(), {"not labelled", "", ""});
      continue;
    }
    cells.push_back(fmt(tree->ms, 0) + " ms, " + std::to_string(tree->iterations) + " it." + (tree->converged ? "" : " (cap)"));
    cells.push_back(fmt(forest->ms, 0) + " ms, " + std::to_string(forest->iterations) + " it." + (forest->converged ? "" : " (cap)"));
    cells.push_back(fmt(tree->ms / forest->ms, 2) + "×");
  }
  t.addRow(cells);
}

std::string
rowsJson(const std::string& title, const std::vector<Row>& rows, const Eigen::Matrix4f& reference)
{
  std::ostringstream js;
  js << "    {\"pair\": " << jsonString(title) << ", \"rows\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    const PoseError e = relativePoseError(r.transform, Eigen::Isometry3d(reference.cast<double>()));
    js << "      {\"method\": " << jsonString(r.method) << ", \"key\": " << jsonString(r.key)
       << ", \"iterations\": " << r.iterations << ", \"subset_iterations\": " << r.subset_iterations
       << ", \"converged\": " << (r.converged ? "true" : "false")
       << ", \"ms\": " << fmt(r.ms, 2) << ", \"vs_reference_cm\": " << fmt(e.translation_cm, 3)
       << ", \"vs_reference_deg\": " << fmt(e.rotation_deg, 4) << ", \"note\": " << jsonString(r.note) << "}"
       << (i + 1 < rows.size() ? "," : "") << "\n";
  }
  js << "    ]}";
  return js.str();
}

const char* kNotes =
    "Every method: the same points, the same guess, the same d_max schedule: with a guess, the table's first "
    "d_max for iterations 0..14 then 0.05 m; from the identity (KITTI, ETH), the tools' point-to-point no-guess "
    "schedule (DistanceSchedule::withoutGuess(PointToPoint): 1 m, halved every 5 iterations or when a step "
    "converges, to 0.05 m). Our defaults pair every 8th source point until the last d_max settles under 5x the "
    "epsilons, then all points (SourceSubset; the iterations count both). Except the point-to-plane metric (ours, defaults; and the Open3D row that says so): "
    "the same first d_max, halved every 5 iterations down to 0.25 m (DistanceSchedule::kPlaneFinal; from the "
    "identity DistanceSchedule::withoutGuess(PointToPlane): 1, 0.5, 0.25 m, what pcl_semantic_register does "
    "without --guess), because a 5 cm cut inside the range noise biases it. at most 100 iterations, the epsilons 0.1 mm / 0.001 rad / relative MSE change 1e-6 where the method has "
    "them (PCL ICP: setTransformationEpsilon(1e-8), setTransformationRotationEpsilon(cos 0.001), "
    "setEuclideanFitnessEpsilon(1e-6); one align() per d_max step, chained). GICP: setTransformationEpsilon(1e-4), setRotationEpsilon(1e-3), "
    "20-neighbour covariances, chained the same way. Paper mode = setPaperPreset() with the table's schedule "
    "instead of 0.15 m → 0.05 m (the paper's 15 cm cannot cover these guesses). Labels: the tools' default "
    "classifier (no self-hit region: two scans are too few to learn one). NDT has no correspondence distance: 1 m cells, step 0.1 (PCL "
    "tutorial), our epsilons and cap. Open3D 0.16: one RegistrationICP call per step (its own stop: fitness "
    "and RMSE change < 1e-6), timed; its iterations and converged come from an untimed run of one iteration "
    "per call under our rule. \"Converged\" is the same test for every method: our rule passed at the last "
    "step (reaching the cap with it failing is \"no\"; PCL's and NDT's hasConverged() are not used). Time: "
    "median of the runs (a method whose first run took more than 10 s runs once).";

int
run(const CommandLine& cl)
{
  cl.requirePositional(0, 1);
  const std::filesystem::path data = cl.positional().empty() ? std::filesystem::path(PCL_SEMANTIC_DATA_DIR)
                                                             : std::filesystem::path(cl.positional()[0]);
  const int repeat = cl.getInteger("--repeat", 3, 1, 100);
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  std::vector<Case> cases = {roomCase(data), tdtkCase(data, 1), tdtkCase(data, 2), kittiCase(data), ethCase(data)};
  if (cl.has("--wait-quiet"))
    waitForQuiet(cl.getNumber("--wait-quiet", 1.0, 0.0, 1000.0), 600.0);
  const std::string load_start = loadAverage();
  std::ostringstream md, js;
  MarkdownTable ft({"pair", "paper mode: single tree", "paper mode: forest", "forest speed-up", "defaults: single tree",
                    "defaults: forest", "forest speed-up"},
                   "lrrrrrr");
  std::string tables;
  js << "{\n  \"command\": " << jsonString(g_command) << ",\n  \"pairs\": [\n";
  for (std::size_t k = 0; k < cases.size(); ++k) {
    std::cerr << "bench_real_pairs: " << cases[k].title << "\n";
    const std::vector<Row> rows = runCase(cases[k], repeat, cl.has("--ours-only"));
    Eigen::Matrix4f reference;
    tables += caseTable(cases[k], rows, reference);
    addForestVsTree(ft, cases[k], rows);
    js << rowsJson(cases[k].title, rows, reference) << (k + 1 < cases.size() ? ",\n" : "\n");
  }
  js << "  ],\n  \"load_start\": " << jsonString(load_start) << ", \"load_end\": " << jsonString(loadAverage())
     << "\n}\n";
  md << "# Real sample pairs: paper mode, defaults and peers from the same guess\n\nCommand: `" << g_command
     << "`\n\n" << machineLine() << " Load average at the start " << load_start << ", at the end " << loadAverage()
     << ".\n\n" << kNotes << "\n\n## Forest vs single tree (the paper's Table 1 comparison on real scans)\n\n"
     << ft.str() << "\n(it. = iterations; (cap) = stopped at the cap, not converged.)\n\n" << tables;
  std::cout << md.str();
  if (cl.has("--md"))
    writeText(cl.get("--md", ""), md.str());
  if (cl.has("--json"))
    writeText(cl.get("--json", ""), js.str());
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  g_command = "bench_real_pairs";
  for (int i = 1; i < argc; ++i)
    g_command += std::string(" ") + argv[i];
  return runTool("bench_real_pairs", kUsage, run, argc, argv, {"--ours-only"}, {"--repeat", "--md", "--json", "--wait-quiet"});
}
