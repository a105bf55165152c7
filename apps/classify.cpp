// pcl_semantic_classify: label a scan or any point cloud (floor / object / ceiling / artefact).
#include <tool_support/classify_scan.h>
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/io/sequence_io.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <vector>

using namespace pcl_semantic;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
const char* kUsage =
    "usage: pcl_semantic_classify IN.pcd OUT.pcd [options]\n"
    "  IN.pcd: a scan or any cloud. Organized (width = profiles, height = points per profile,\n"
    "          NaN = no return): the paper's profile gradient. Unorganized: the scan grid is\n"
    "          recovered from the point directions where it can be (a single scan, shuffled or\n"
    "          with NaNs dropped), else the slope of the local surface is used (filtered,\n"
    "          merged, sub-sampled clouds). The method used is printed.\n"
    "  OUT.pcd: PointXYZSemantic, same points and layout, coloured as in the paper (pcl_viewer OUT.pcd)\n"
    "  --tau DEG              floor/ceiling threshold (default 20)\n"
    "  --sigma M              range noise; d_min = 2 sigma (default 0.03)\n"
    "  --mode central|paper   profile gradient rule (default central)\n"
    "  --profile-axis columns|rows   profiles along columns (default) or rows (3DTK pitching scans)\n"
    "  --top-down             the profile index grows downwards\n"
    "  Self-hits (label artefact): none by default, since one scan has nothing to learn from\n"
    "  and a region fixed for one robot removes real floor on another:\n"
    "  --robot-box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX   the robot's box in the sensor frame (m)\n"
    "  --learn-from A.pcd[,B.pcd...]   learn the self-hit region from these scans of the same\n"
    "                         robot and IN.pcd (6 or more in all): what stays fixed in the\n"
    "                         sensor frame while the robot moves (floor and ceiling excepted)\n"
    "  --artefact-radius M    a cylinder of radius M about the scanner axis, -1.0..0.2 m about\n"
    "                         the sensor (the former fixed Kurt3D region)\n"
    "  --no-artefacts         no self-hit handling at all\n"
    "  --up x|y|z|-x|-y|-z|X,Y,Z   up axis of the cloud's frame (default z)\n"
    "  --sensor X,Y,Z|unknown sensor position (default: the file's VIEWPOINT if plausible, i.e.\n"
    "                         above the floor and below the ceiling it sees; else unknown).\n"
    "                         Unknown: horizontal surfaces nearer the lowest dominant level\n"
    "                         are floor, nearer the highest are ceiling\n"
    "  --k N                  local surface: neighbours for the adaptive radius (default 20);\n"
    "                         the radius is max(distance to the N-th neighbour, 4 sigma)\n"
    "  --radius M             local surface: fixed neighbourhood radius instead\n"
    "  --no-grid              unorganized clouds: do not try to recover the scan grid\n";

/// Three comma-separated finite numbers; UsageError naming the flag otherwise.
Eigen::Vector3f
parseVector(const std::string& flag, const std::string& text, const char* expected)
{
  const auto v = parseVector3(flag, text, expected);
  return Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
}

Eigen::Vector3f
parseUpAxis(const std::string& text)
{
  const std::string axes[] = {"x", "y", "z", "-x", "-y", "-z"};
  for (int k = 0; k < 6; ++k)
    if (text == axes[k])
      return (k < 3 ? 1.0f : -1.0f) * Eigen::Vector3f::Unit(k % 3);
  const Eigen::Vector3f v = parseVector("--up", text, "x, y, z, -x, -y, -z or X,Y,Z");
  if (!(v.norm() > 1e-6f))
    throw UsageError("--up must not be the zero vector, got '" + text + "'");
  return v;
}

void
configure(const CommandLine& cl, Classifier& c)
{
  c.setTau(cl.getNumber("--tau", 20.0, 0.001, 89.999) * M_PI / 180.0);
  c.setSigma(cl.getNumber("--sigma", 0.03, 1e-6, 10.0));
  const std::string mode = cl.get("--mode", "central");
  if (mode != "central" && mode != "paper")
    throw UsageError("--mode must be central or paper, got '" + mode + "'");
  c.setMode(mode == "paper" ? Classifier::Mode::Paper : Classifier::Mode::Central);
  const std::string axis = cl.get("--profile-axis", "columns");
  if (axis != "columns" && axis != "rows")
    throw UsageError("--profile-axis must be columns or rows, got '" + axis + "'");
  c.setProfileAxis(axis == "rows" ? Classifier::ProfileAxis::Rows : Classifier::ProfileAxis::Columns);
  c.setProfileIndexGrowsUp(!cl.has("--top-down"));
  c.setArtefactRegionEnabled(!cl.has("--no-artefacts"));
  if (cl.has("--up"))
    c.setUpAxis(parseUpAxis(cl.get("--up", "z")));
  if (cl.has("--sensor")) {
    const std::string sensor = cl.get("--sensor", "");
    if (sensor == "unknown")
      c.setSensorOriginUnknown(true);
    else
      c.setSensorOrigin(parseVector("--sensor", sensor, "X,Y,Z or unknown"));
  }
  c.setKSearch(cl.getInteger("--k", 20, 3, 10000));
  if (cl.has("--radius"))
    c.setRadiusSearch(cl.getNumber("--radius", 0.0, 1e-4, 99.0));
  c.setScanGridRecovery(!cl.has("--no-grid"));
}

/// One line on how the labels were made.
void
printMethod(const Classifier& c)
{
  std::printf("  method: %s", Classifier::methodName(c.getMethod()));
  if (c.getMethod() == Classifier::Method::LocalSurface) {
    using Source = LocalSurfaceClassifier<pcl::PointXYZ, PointXYZSemantic>::SensorSource;
    const auto& local = c.getLocalSurfaceClassifier();
    const Eigen::Vector3f& o = local.getSensorOriginUsed();
    if (local.getSensorSource() == Source::Unknown)
      std::printf(", sensor unknown: height rule");
    else
      std::printf(", sensor %s at %.3g,%.3g,%.3g", local.getSensorSource() == Source::Given ? "given" : "from VIEWPOINT",
                  o.x(), o.y(), o.z());
    std::printf(" (floor level %.2f m, ceiling level ", local.getFloorLevel());
    if (std::isnan(local.getCeilingLevel()))
      std::printf("none)");
    else
      std::printf("%.2f m)", local.getCeilingLevel());
  }
  std::printf("\n");
}

int
run(const CommandLine& cl)
{
  cl.requirePositional(2, 2);
  Classifier c;
  configure(cl, c);
  const std::string in = cl.positional()[0], out = cl.positional()[1];
  const auto scan = loadScan(in);
  std::size_t finite = 0;
  for (const auto& p : *scan)
    finite += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  if (finite == 0)
    throw InputError(in + ": has no finite points (every return is NaN)");
  // Self-hits: the box, plus what IN and the --learn-from scans teach.
  std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr> learn_from{scan};
  if (cl.has("--learn-from")) {
    const std::string list = cl.get("--learn-from", "");
    for (std::size_t start = 0; start <= list.size();) {
      const std::size_t end = std::min(list.find(',', start), list.size());
      if (end == start)
        throw UsageError("--learn-from expects A.pcd[,B.pcd...], got '" + list + "'");
      learn_from.push_back(loadScan(list.substr(start, end - start)));
      start = end + 1;
    }
  }
  std::string self_hit_note;
  SelfHitRegion region = selfHitRegion(cl, learn_from, self_hit_note);
  if (cl.has("--artefact-radius") && !cl.has("--no-artefacts")) {
    region.setCylinder(cl.getNumber("--artefact-radius", 0.40, 1e-3, 100.0), -1.0, 0.20);
    self_hit_note = "cylinder of radius " + cl.get("--artefact-radius", "") + " m, -1.0..0.2 m";
  }
  c.setArtefactRegion(region);
  c.setInputCloud(scan);
  pcl::PointCloud<PointXYZSemantic> labelled;
  c.filter(labelled);
  saveLabelledScan(out, labelled);
  const auto& counts = c.getLabelCounts();
  std::printf("%s: %u x %u points -> %s\n", in.c_str(), scan->width, scan->height, out.c_str());
  printMethod(c);
  std::printf("  self-hits: %s\n", self_hit_note.c_str());
  for (std::uint32_t l = 0; l < kNumLabels; ++l)
    std::printf("  %-8s %zu\n", labelName(l), counts[l]);
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("pcl_semantic_classify", kUsage, run, argc, argv, {"--top-down", "--no-artefacts", "--no-grid", "--no-learn-self-hits"},
                 {"--tau", "--sigma", "--mode", "--profile-axis", "--artefact-radius", "--up", "--sensor", "--k",
                  "--radius", "--robot-box", "--learn-from"});
}
