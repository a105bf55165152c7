// pcl_semantic_classify: label an organized scan (floor / object / ceiling / artefact).
#include <tool_support/command_line.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/io/sequence_io.h>

#include <cstdio>
#include <iostream>

using namespace pcl_semantic;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
const char* kUsage =
    "usage: pcl_semantic_classify IN.pcd OUT.pcd [options]\n"
    "  IN.pcd: organized scan (width = profiles, height = points per profile, NaN = no return)\n"
    "  OUT.pcd: PointXYZSemantic, same layout, coloured as in the paper (pcl_viewer OUT.pcd)\n"
    "  --tau DEG              floor/ceiling threshold (default 20)\n"
    "  --sigma M              range noise; d_min = 2 sigma (default 0.03)\n"
    "  --mode central|paper   gradient rule (default central)\n"
    "  --profile-axis columns|rows   profiles along columns (default) or rows (3DTK pitching scans)\n"
    "  --top-down             the profile index grows downwards\n"
    "  --no-artefacts         no robot artefact cylinder\n"
    "  --artefact-radius M    artefact cylinder radius (default 0.40)\n";

int
run(const CommandLine& cl)
{
  cl.requirePositional(2, 2);
  Classifier c;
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
  c.setArtefactRegion(cl.getNumber("--artefact-radius", 0.40, 1e-3, 100.0), c.getArtefactZMin(), c.getArtefactZMax());

  const std::string in = cl.positional()[0], out = cl.positional()[1];
  const auto scan = loadScan(in);
  if (!scan->isOrganized())
    throw InputError(in + ": the cloud is unorganized (height 1); convert it first with pcl_semantic_convert");
  std::size_t finite = 0;
  for (const auto& p : *scan)
    finite += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  if (finite == 0)
    throw InputError(in + ": has no finite points (every return is NaN)");
  c.setInputCloud(scan);
  pcl::PointCloud<PointXYZSemantic> labelled;
  c.filter(labelled);
  saveLabelledScan(out, labelled);
  const auto& counts = c.getLabelCounts();
  std::printf("%s: %u x %u points -> %s\n", in.c_str(), scan->width, scan->height, out.c_str());
  for (std::uint32_t l = 0; l < kNumLabels; ++l)
    std::printf("  %-8s %zu\n", labelName(l), counts[l]);
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("pcl_semantic_classify", kUsage, run, argc, argv, {"--top-down", "--no-artefacts"},
                 {"--tau", "--sigma", "--mode", "--profile-axis", "--artefact-radius"});
}
