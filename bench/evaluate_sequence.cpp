/// evaluate_sequence: the figures of a sequence's estimated poses against a reference
/// trajectory (evaluateSequence): one table row for docs/bench/sequences.md.

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <tool_support/command_line.h>

#include "bench_support.h"

#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

using namespace pcl_semantic;
using namespace pcl_semantic::bench;

namespace
{
const char* kUsage =
    "usage: evaluate_sequence ESTIMATED.txt REFERENCE.txt [--name NAME] [--md] [--prefix]\n"
    "  ESTIMATED.txt, REFERENCE.txt: TUM pose files (scan index or timestamp first); the k-th\n"
    "       pose of one is matched with the k-th pose of the other\n"
    "  --name NAME  the row's name (default: ESTIMATED.txt)\n"
    "  --md         a markdown table (default: aligned columns)\n"
    "  --prefix     if the files hold different numbers of poses, compare the common prefix\n"
    "               (default: refuse, exit 1)\n"
    "  Prints one row: scans, the reference's path length, ATE (positions RMSE, first poses\n"
    "  aligned), loop end (first^-1 * last against the reference's), the median and largest\n"
    "  error of a step (step i: scan i-1 to scan i), steps more than 10 cm off, and the drift\n"
    "  (the last pose's error over the path length).\n";

const std::vector<std::string> kHeaders = {"name", "scans", "path m", "ATE m", "loop end m / deg",
                                           "median step mm", "max step mm (index)", "steps > 10 cm",
                                           "drift %"};

std::vector<Eigen::Isometry3d>
posesOf(const TumPoseFile& file)
{
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& entry : file.poses)
    poses.push_back(entry.second);
  return poses;
}

/// Cuts both lists to the shorter one (with --prefix) or refuses to guess which poses match.
void
matchCounts(std::vector<Eigen::Isometry3d>& est, std::vector<Eigen::Isometry3d>& ref,
            const std::string& est_path, const std::string& ref_path, bool prefix)
{
  if (est.size() == ref.size())
    return;
  const std::string counts = est_path + " holds " + std::to_string(est.size()) + " poses, " + ref_path +
                             " " + std::to_string(ref.size());
  if (!prefix)
    throw InputError(counts + " (pass --prefix to compare the common prefix)");
  const std::size_t n = std::min(est.size(), ref.size());
  std::cerr << "evaluate_sequence: " << counts << ": comparing the first " << n << "\n";
  est.resize(n);
  ref.resize(n);
}

std::vector<std::string>
rowOf(const std::string& name, const SequenceError& e)
{
  return {name,
          std::to_string(e.scans),
          fmt(e.path_length_m, 2),
          fmt(e.ate_m, 3),
          fmt(e.loop_end_m, 3) + " / " + fmt(e.loop_end_deg, 2),
          fmt(e.step_median_m * 1000.0, 1),
          fmt(e.step_max_m * 1000.0, 0) + " (" + std::to_string(e.step_max_index) + ")",
          std::to_string(e.steps_over_threshold),
          fmt(e.drift_percent, 2)};
}

/// The header and one row in columns as wide as their widest cell.
std::string
alignedTable(const std::vector<std::string>& row)
{
  std::string out[2];
  for (std::size_t c = 0; c < kHeaders.size(); ++c) {
    const std::size_t width = std::max(kHeaders[c].size(), row[c].size()) + 2;
    out[0] += kHeaders[c] + std::string(width - kHeaders[c].size(), ' ');
    out[1] += row[c] + std::string(width - row[c].size(), ' ');
  }
  return out[0] + "\n" + out[1] + "\n";
}

int
run(const CommandLine& cl)
{
  cl.requirePositional(2, 2);
  const std::string est_path = cl.positional()[0], ref_path = cl.positional()[1];
  std::vector<Eigen::Isometry3d> est = posesOf(readTumPoseFile(est_path));
  std::vector<Eigen::Isometry3d> ref = posesOf(readTumPoseFile(ref_path));
  matchCounts(est, ref, est_path, ref_path, cl.has("--prefix"));
  if (est.size() < 2)
    throw InputError(est_path + " and " + ref_path + ": need at least two poses each");
  const std::vector<std::string> row = rowOf(cl.get("--name", est_path), evaluateSequence(est, ref));
  if (cl.has("--md")) {
    MarkdownTable table(kHeaders, "lrrrrrrrr");
    table.addRow(row);
    std::cout << table.str();
  }
  else
    std::cout << alignedTable(row);
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("evaluate_sequence", kUsage, run, argc, argv, {"--md", "--prefix"}, {"--name"});
}
