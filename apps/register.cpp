// pcl_semantic_register: semantic ICP of two scans; prints the transform and the statistics.
#include <tool_support/classify_scan.h>
#include <tool_support/command_line.h>
#include <tool_support/settings.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/pcd_header_check.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/registration/icp_settings.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/io/sequence_io.h>

#include <pcl/common/transforms.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <vector>

using namespace pcl_semantic;
using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;
using Cloud = pcl::PointCloud<PointXYZSemantic>;

namespace
{
const char* kUsage =
    "usage: pcl_semantic_register SOURCE.pcd TARGET.pcd [options]\n"
    "  Scans with a 'label' field are used as they are; others (organized or not) are classified.\n"
    "  --guess FILE           initial transform: 16 numbers (4x4 rigid, row-major) or one TUM line\n"
    "  --out FILE             aligned source (default aligned.pcd)\n"
    "  --out-initial FILE     also write the source moved by the guess only (for before/after views)\n"
    "  --config FILE          settings file: 'key = value' lines, '#' comments (keys below; README,\n"
    "                         Settings files); defaults < --paper < FILE < flags; the settings in\n"
    "                         effect are printed\n"
    "  --metric point-to-plane|point-to-point   what the ICP minimises (default point-to-plane:\n"
    "                         distances along the target's label-aware normals, robust weights,\n"
    "                         point to point in the coarse d_max steps; point-to-point: the paper's)\n"
    "  --no-semantic          one kd-tree of all points instead of the forest\n"
    "  --paper                the paper's method exactly (IcpSettings::paper): approximate forest\n"
    "                         (or tree, --no-semantic), no acceleration, d_max 0.15 m for all of\n"
    "                         the first 15 iterations then 0.05 m, SVD;\n"
    "                         all points; the paper's gradient rule for unlabelled scans; the\n"
    "                         settings file's keys still apply, but not another search or metric\n"
    "  --robot-box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX   unlabelled scans: the robot's box in the\n"
    "                         sensor frame (m), labelled artefact (self-hits; default none: two\n"
    "                         scans are too few to learn the robot from)\n"
    "settings file keys (besides paper, metric, semantic, robot_box, as the flags above;\n"
    "booleans true|false):\n"
    "  search = approximate|exact   nearest neighbours (default approximate: the paper's\n"
    "                         approximate answers, through a cache per point; exact: with\n"
    "                         backtracking, for comparison)\n"
    "  all_points = true      pair every source point in every iteration (default with point to\n"
    "                         plane: every 8th until the last d_max settles under 5x the epsilons,\n"
    "                         then all of them)\n"
    "  schedule = ITER:METRES,...   d_max steps (default point-to-plane: with --guess\n"
    "                         0:0.3,5:0.25, without 0:1,5:0.5,10:0.25; point-to-point: with --guess\n"
    "                         0:0.15,15:0.05, the paper's, without 0:1,5:0.5,10:0.25,15:0.125,20:0.05;\n"
    "                         coarse to fine, a step ending early when it converges)\n"
    "  max_iterations = N     iteration cap (default 50; reaching it is reported with the reason:\n"
    "                         the last d_max never reached, or still moving by how much)\n"
    "  profile_axis = columns|rows   layout for classifying unlabelled scans\n"
    "  artefacts = false      unlabelled scans: no self-hit handling at all\n";

/// The keys of pcl_semantic_register's settings (settings.h): the shared ones and all_points.
std::vector<SettingKey>
registerSettingKeys()
{
  std::vector<SettingKey> keys = sharedSettingKeys();
  keys.push_back({"all_points", SettingKey::Type::Boolean, 0, 0, {}, nullptr, "", "", true});
  return keys;
}

std::map<std::string, std::string>
registerRemovedFlags()
{
  std::map<std::string, std::string> removed = sharedRemovedFlags();
  removed["--all-points"] = movedToSettingsFile("--all-points", "all_points = true");
  return removed;
}

Cloud::Ptr
loadLabelledOrClassify(const std::string& path, bool rows, bool paper, const SelfHitRegion& self_hits)
{
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) // also keeps readHeader off directories
    throw IoError(path + (std::filesystem::exists(path, ec) ? ": not a regular file" : ": no such file"));
  bool has_label = false;
  for (const auto& field : checkPcdHeader(path)) // our own header check, before PCL reads it
    has_label |= field == "label";
  Cloud::Ptr labelled;
  if (has_label)
    labelled = loadLabelledScan(path); // validates header and points, naming the file
  else {
    // Unorganized scans too: the classifier recovers the scan grid or uses local surfaces.
    labelled = classifyScan(loadScan(path), rows, paper, self_hits);
  }
  std::size_t finite = 0;
  for (const auto& p : *labelled)
    finite += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  if (finite == 0)
    throw InputError(path + ": has no finite points");
  return labelled;
}

/// A guess must be a rigid motion: ICP estimates rotations and translations only, so a scale,
/// shear or mirror in the guess would stay in the result unnoticed.
void
checkRigid(const std::string& path, const Eigen::Matrix4d& m)
{
  const auto show = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.3g", x);
    return std::string(buf);
  };
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6)
    throw InputError(path + ": not a rigid transform: the last row must be 0 0 0 1, got " + show(m(3, 0)) +
                     " " + show(m(3, 1)) + " " + show(m(3, 2)) + " " + show(m(3, 3)));
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-4)
    throw InputError(path + ": not a rigid transform: the 3x3 rotation is not orthonormal (R^T R differs "
                            "from the identity by " + show(off) + ", more than 1e-4)");
  if (r.determinant() < 0)
    throw InputError(path + ": not a rigid transform: the rotation is a reflection (determinant " +
                     show(r.determinant()) + ")");
}

Eigen::Matrix4f
readGuess(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open the guess file");
  std::vector<double> v;
  std::string token;
  while (in >> token) {
    if (token[0] == '#') {
      std::getline(in, token);
      continue;
    }
    try {
      std::size_t used = 0;
      v.push_back(std::stod(token, &used));
      if (used != token.size())
        throw std::invalid_argument(token);
    }
    catch (const std::exception&) {
      throw InputError(path + ": '" + token + "' is not a number");
    }
  }
  for (double x : v)
    if (!std::isfinite(x))
      throw InputError(path + ": non-finite value");
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (v.size() == 16) {
    for (int i = 0; i < 16; ++i)
      m(i / 4, i % 4) = v[i];
    checkRigid(path, m);
  }
  else if (v.size() == 8) { // index tx ty tz qx qy qz qw
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (q.norm() < 1e-6)
      throw InputError(path + ": zero quaternion");
    m.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
    m.topRightCorner<3, 1>() = Eigen::Vector3d(v[1], v[2], v[3]);
  }
  else
    throw InputError(path + ": expected 16 numbers (4x4 matrix) or one TUM line (8 numbers), got " +
                     std::to_string(v.size()));
  return m.cast<float>();
}

/// The ICP's settings as the settings ask: defaults < the paper preset < the settings file <
/// the flags; without a guess (and no schedule given) the wide schedule.
IcpSettings
icpSettings(const Settings& s, bool has_guess)
{
  const bool paper = s.boolean("paper", false);
  ErrorMetric metric = ErrorMetric::PointToPlane;
  parseErrorMetric(s.text("metric", paper ? "point-to-point" : "point-to-plane"), metric); // checked when read
  IcpSettings settings;
  settings.setMetric(metric);
  const bool semantic = s.boolean("semantic", true);
  if (paper)
    settings.setPaperMethod(semantic);
  settings.semantic = semantic;
  if (s.given("search"))
    settings.search_mode = searchModeOf(s.text("search", ""));
  if (s.boolean("all_points", false))
    settings.source_subset = SourceSubset{1, 1.0};
  settings.max_iterations = s.integer("max_iterations", settings.max_iterations);
  if (s.given("schedule")) {
    std::vector<DistanceStep> schedule;
    for (const auto& [iteration, metres] : parseDistanceSchedule(s.where("schedule"), s.text("schedule", "")))
      schedule.push_back({iteration, metres});
    try {
      settings.schedule = DistanceSchedule(schedule);
    }
    catch (const InputError& e) {
      throw UsageError(s.where("schedule") + ": " + e.what());
    }
  }
  else if (!paper && !has_guess) {
    // No guess: the identity may be as far off as a car's sweep-to-sweep motion, so start wide.
    settings.schedule = DistanceSchedule::withoutGuess(settings.metric);
  }
  return settings;
}

/// Each key's value in effect, as the settings file spells it.
std::map<std::string, std::string>
settingsInEffect(Icp& icp, bool paper, const SelfHitChoice& self_hits, const std::string& axis)
{
  const auto yes = [](bool b) { return std::string(b ? "true" : "false"); };
  return {{"paper", yes(paper)},
          {"metric", errorMetricName(icp.getErrorMetric())},
          {"semantic", yes(icp.getSemantic())},
          {"robot_box", self_hits.robot_box.empty() ? "none" : self_hits.robot_box},
          {"search", searchModeName(icp.getSearchMode())},
          {"max_iterations", std::to_string(icp.getMaximumIterations())},
          {"schedule", scheduleText(icp.getMaxDistanceSchedule())},
          {"profile_axis", axis},
          {"artefacts", yes(self_hits.artefacts)},
          {"all_points", yes(icp.getSourceSubset().stride <= 1)}};
}

/// The registration's outcome: the transform and its statistics.
void
printResult(Icp& icp) // PCL's getters are not const
{
  const auto& r = icp.getResult();
  const Eigen::Matrix4f t = icp.getFinalTransformation();
  std::printf("metric: %s\n", errorMetricName(icp.getErrorMetric()));
  std::printf("transform (source -> target):\n");
  for (int i = 0; i < 4; ++i)
    std::printf("  %12.6f %12.6f %12.6f %12.6f\n", t(i, 0), t(i, 1), t(i, 2), t(i, 3));
  std::printf("converged: %s (%s), iterations %d (%d on the source subset), pairs %zu of %zu source points, "
              "RMS %.4f m, %.1f ms (tree build %.1f ms)\n",
              r.converged ? "yes" : "no", r.stop_reason.c_str(), r.iterations, r.subset_iterations, r.pairs,
              r.source_points, r.rms, r.time_ms, r.build_ms);
  std::printf("pairs per label:");
  for (std::uint32_t l = 0; l < kNumLabels; ++l)
    std::printf(" %s %zu", labelName(l), r.pairs_per_label[l]);
  std::printf("\n");
}

int
run(const CommandLine& cl)
{
  cl.requirePositional(2, 2);
  const Settings s(registerSettingKeys(), cl);
  checkPaperConflicts(s);
  const bool paper = s.boolean("paper", false);
  const std::string axis = s.text("profile_axis", "columns");
  Icp icp; // its default estimator is the paper's SVD (ArunTransformationEstimation)
  icp.setSettings(icpSettings(s, cl.has("--guess")));
  const SelfHitChoice self_hit_choice{s.boolean("artefacts", true), s.text("robot_box", ""), false,
                                      s.given("artefacts") ? s.quote("artefacts") : std::string()};
  const Eigen::Matrix4f guess = cl.has("--guess") ? readGuess(cl.get("--guess", "")) : Eigen::Matrix4f::Identity();
  const std::string out = cl.get("--out", "aligned.pcd");

  // Self-hits of unlabelled scans: the robot box only. Two scans are too few to learn from
  // (SelfHitRegion needs 6: with 2, scenery that stays put is learned too).
  std::string self_hit_note;
  const SelfHitRegion self_hits = selfHitRegion(self_hit_choice, {}, self_hit_note);
  const auto source = loadLabelledOrClassify(cl.positional()[0], axis == "rows", paper, self_hits);
  const auto target = loadLabelledOrClassify(cl.positional()[1], axis == "rows", paper, self_hits);
  std::printf("%s", s.describe(settingsInEffect(icp, paper, self_hit_choice, axis), paper).c_str());
  std::printf("self-hits: %s\n", self_hit_note.c_str());
  const std::string schedule_used = scheduleText(icp.getMaxDistanceSchedule());
  icp.setInputSource(source);
  icp.setInputTarget(target);
  Cloud aligned;
  icp.align(aligned, guess);
  std::printf("d_max schedule (%s): %s\n",
              s.given("schedule") ? "settings file" : paper ? "--paper" : cl.has("--guess") ? "--guess given" : "no --guess",
              schedule_used.c_str());
  printResult(icp);
  saveLabelledScan(out, aligned);
  if (cl.has("--out-initial")) {
    Cloud initial;
    pcl::transformPointCloud(*source, initial, guess);
    saveLabelledScan(cl.get("--out-initial", ""), initial);
  }
  std::printf("wrote %s\n", out.c_str());
  return icp.getResult().converged ? 0 : 3;
}
} // namespace

int
main(int argc, char** argv)
{
  const std::vector<SettingKey> keys = registerSettingKeys();
  return runTool("pcl_semantic_register", kUsage, run, argc, argv, settingSwitches(keys, {}),
                 settingOptions(keys, {"--guess", "--out", "--out-initial"}), registerRemovedFlags());
}
