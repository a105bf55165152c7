// bench_real_pairs: the real sample pairs registered from the same guess by the semantic ICP,
// pcl::IterativeClosestPoint and pcl::NormalDistributionsTransform; prints the transforms'
// differences (there is no ground truth for these scans, so agreement is what can be shown).
// usage: bench_real_pairs [DATA_DIR]   (default: ../shared/data next to the source tree)
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <tool_support/classify_scan.h>
#include <tool_support/command_line.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/io/profile_organizer.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/io/uos_reader.h>

#include <pcl/filters/approximate_voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/ndt.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

using namespace pcl_semantic;
using Cloud = pcl::PointCloud<PointXYZSemantic>;
using Xyz = pcl::PointCloud<pcl::PointXYZ>;

namespace
{
const char* kUsage = "usage: bench_real_pairs [DATA_DIR]\n";


// The same points PCL's methods get: finite and not on the robot.
Xyz::Ptr
matchable(const Cloud& labelled)
{
  Xyz::Ptr out(new Xyz);
  for (const auto& p : labelled)
    if (std::isfinite(p.x) && p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact))
      out->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  return out;
}

// Label-blind alignment quality of a transform: the share of source points with a target
// point within 5 cm and their RMS distance (exact search), the same yardstick for every method.
struct Overlap
{
  double inliers = 0, rms = 0;
};

/// The overlap yardstick: exact nearest target point within 5 cm.
const KdSearchParams kWithin5cm{KdSearchMode::Exact, 0.05f};

Overlap
overlap(const Xyz& source, const ApproximateKdTree<pcl::PointXYZ>& target_tree, const Eigen::Matrix4f& t)
{
  Overlap o;
  double sum = 0;
  std::size_t n = 0;
  for (const auto& p : source) {
    pcl::PointXYZ q;
    q.getVector3fMap() = t.topLeftCorner<3, 3>() * p.getVector3fMap() + t.topRightCorner<3, 1>();
    int index;
    float d;
    if (target_tree.nearest(q, kWithin5cm, index, d)) {
      sum += d;
      ++n;
    }
  }
  o.inliers = source.empty() ? 0 : double(n) / source.size();
  o.rms = n ? std::sqrt(sum / n) : 0;
  return o;
}

const Xyz* g_source = nullptr;
const ApproximateKdTree<pcl::PointXYZ>* g_target_tree = nullptr;

void
row(const char* method, const Eigen::Matrix4f& t, const Eigen::Matrix4f& reference, double ms, bool converged)
{
  const Eigen::Matrix4d d = (reference.cast<double>().inverse() * t.cast<double>());
  const Overlap o = overlap(*g_source, *g_target_tree, t);
  std::printf("| %s | %.4f %.4f %.4f | %.3f | %.2f | %.3f | %.1f %% / %.2f cm | %.0f | %s |\n", method, t(0, 3), t(1, 3),
              t(2, 3), std::atan2(t(1, 0), t(0, 0)) * 180 / M_PI, d.topRightCorner<3, 1>().norm() * 100,
              rotationAngleDeg(d.topLeftCorner<3, 3>()), o.inliers * 100, o.rms * 100, ms, converged ? "yes" : "no");
}

void
comparePair(const std::string& title, const Cloud::Ptr& source, const Cloud::Ptr& target, const Eigen::Matrix4f& guess,
            double coarse)
{
  std::printf("\n### %s\n\n| method | translation (m) | yaw (deg) | Δt vs semantic ICP (cm) | ΔR (deg) | source points within 5 cm / their RMS | time (ms) | converged |\n|---|---|---|---|---|---|---|---|\n",
              title.c_str());
  const auto src = matchable(*source), tgt = matchable(*target);
  ApproximateKdTree<pcl::PointXYZ> target_tree;
  target_tree.setInputCloud(tgt);
  g_source = src.get();
  g_target_tree = &target_tree;

  SemanticIterativeClosestPoint<PointXYZSemantic> icp;
  icp.setMaxDistanceSchedule({{0, coarse}, {15, 0.05}});
  icp.setMaximumIterations(100);
  icp.setInputSource(source);
  icp.setInputTarget(target);
  Cloud aligned;
  Stopwatch t0;
  icp.align(aligned, guess);
  const Eigen::Matrix4f reference = icp.getFinalTransformation();
  row("semantic ICP (forest)", reference, reference, t0.elapsedMs(), icp.hasConverged());
  row("the guess alone", guess, reference, 0.0, false);

  // PCL ICP with the same d_max schedule, chained through the guess.
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> pcl_icp;
  pcl_icp.setInputSource(src);
  pcl_icp.setInputTarget(tgt);
  pcl_icp.setTransformationEpsilon(1e-8);
  pcl_icp.setEuclideanFitnessEpsilon(1e-6);
  Xyz out;
  t0.restart();
  pcl_icp.setMaxCorrespondenceDistance(coarse);
  pcl_icp.setMaximumIterations(15);
  pcl_icp.align(out, guess);
  pcl_icp.setMaxCorrespondenceDistance(0.05);
  pcl_icp.setMaximumIterations(85);
  pcl_icp.align(out, pcl_icp.getFinalTransformation());
  row("pcl::IterativeClosestPoint", pcl_icp.getFinalTransformation(), reference, t0.elapsedMs(), pcl_icp.hasConverged());

  // PCL's NDT with its tutorial's parameters.
  Xyz::Ptr filtered(new Xyz);
  pcl::ApproximateVoxelGrid<pcl::PointXYZ> grid;
  grid.setLeafSize(0.2f, 0.2f, 0.2f);
  grid.setInputCloud(src);
  grid.filter(*filtered);
  pcl::NormalDistributionsTransform<pcl::PointXYZ, pcl::PointXYZ> ndt;
  ndt.setTransformationEpsilon(0.01);
  ndt.setStepSize(0.1);
  ndt.setResolution(1.0f);
  ndt.setMaximumIterations(35);
  ndt.setInputSource(filtered);
  ndt.setInputTarget(tgt);
  t0.restart();
  ndt.align(out, guess);
  row("pcl::NormalDistributionsTransform", ndt.getFinalTransformation(), reference, t0.elapsedMs(), ndt.hasConverged());
}

int
run(const CommandLine& cl)
{
  cl.requirePositional(0, 1);
  const std::filesystem::path data = cl.positional().empty() ? std::filesystem::path(PCL_SEMANTIC_DATA_DIR)
                                                             : std::filesystem::path(cl.positional()[0]);
  // PCL's room scans, NDT tutorial guess.
  auto load_room = [&](const char* name) {
    const auto raw = loadScan((data / "pcl_room_scans" / name).string());
    return classifyScan(organizeProfiles(*raw, ProfileOrganizerOptions(), name).cloud, false);
  };
  const auto room1 = load_room("room_scan1.pcd"), room2 = load_room("room_scan2.pcd");
  Eigen::Matrix4f guess = Eigen::Matrix4f::Identity();
  guess.topLeftCorner<3, 3>() = Eigen::AngleAxisf(0.6931f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  guess.topRightCorner<3, 1>() = Eigen::Vector3f(1.79387f, 0.720047f, 0.f);
  comparePair("room_scan2 → room_scan1 (NDT tutorial guess; first d_max 0.5 m)", room2, room1, guess, 0.5);

  // 3DTK pairs, odometry as the guess.
  for (int k = 1; k <= 2; ++k) {
    char a[32], b[32], pa[32], pb[32];
    std::snprintf(a, sizeof a, "scan%03d.3d", k);
    std::snprintf(b, sizeof b, "scan%03d.3d", k - 1);
    std::snprintf(pa, sizeof pa, "scan%03d.pose", k);
    std::snprintf(pb, sizeof pb, "scan%03d.pose", k - 1);
    const auto source = classifyScan(readUosScan((data / "3dtk_dat" / a).string()).cloud, true);
    const auto target = classifyScan(readUosScan((data / "3dtk_dat" / b).string()).cloud, true);
    const Eigen::Isometry3d odo = readUosPose((data / "3dtk_dat" / pb).string()).inverse() *
                                  readUosPose((data / "3dtk_dat" / pa).string());
    comparePair(std::string("3DTK ") + a + " → " + b + " (odometry guess; first d_max 0.15 m)", source, target,
                odo.matrix().cast<float>(), 0.15);
  }
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("bench_real_pairs", kUsage, run, argc, argv, {}, {});
}
