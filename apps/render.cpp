// pcl_semantic_render: a PNG picture of a labelled cloud (top, side or front parallel view),
// coloured as in the paper: floor blue, object yellow, ceiling red, artefact green.
#include <tool_support/command_line.h>
#include <pcl_semantic/visualization/projection_image.h>
#include <pcl_semantic/io/sequence_io.h>

#include <cstdio>

using namespace pcl_semantic;

namespace
{
const char* kUsage =
    "usage: pcl_semantic_render IN.pcd [IN2.pcd ...] OUT.png [options]\n"
    "  IN.pcd: labelled clouds (PointXYZSemantic, e.g. from pcl_semantic_classify or _map)\n"
    "  --colour-per-file       one colour per input (1st blue, 2nd yellow, 3rd red, 4th green) instead of labels\n"
    "  --view top|side|front   projection (default top; top leaves the ceiling out)\n"
    "  --resolution M          metres per pixel (default 0.02)\n"
    "  --max-pixels N          longest image side (default 1600)\n"
    "  --with-ceiling          keep ceiling points in the top view\n";

int
run(const CommandLine& cl)
{
  cl.requirePositional(2, 1000);
  const std::string view = cl.get("--view", "top");
  ProjectionImage::View v;
  if (view == "top")
    v = ProjectionImage::View::Top;
  else if (view == "side")
    v = ProjectionImage::View::Side;
  else if (view == "front")
    v = ProjectionImage::View::Front;
  else
    throw UsageError("--view must be top, side or front, got '" + view + "'");
  const double resolution = cl.getNumber("--resolution", 0.02, 1e-4, 100.0);
  const int max_pixels = cl.getInteger("--max-pixels", 1600, 16, 20000);
  const auto& args = cl.positional();
  const std::string out = args.back();
  pcl::PointCloud<PointXYZSemantic> all;
  for (std::size_t k = 0; k + 1 < args.size(); ++k) {
    auto cloud = loadLabelledScan(args[k]);
    if (cl.has("--colour-per-file")) // the label palette doubles as a per-file palette
      for (auto& p : *cloud)
        p.label = static_cast<std::uint32_t>(k % 4 + 1);
    all += *cloud;
  }
  ProjectionImage image(all, v, resolution, max_pixels);
  image.drawLabelled(all, cl.has("--with-ceiling") || cl.has("--colour-per-file"));
  image.save(out);
  std::printf("wrote %s (%d x %d pixels, %zu drawn)\n", out.c_str(), image.width(), image.height(),
              image.countDrawn());
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("pcl_semantic_render", kUsage, run, argc, argv, {"--with-ceiling", "--colour-per-file"},
                 {"--view", "--resolution", "--max-pixels"});
}
