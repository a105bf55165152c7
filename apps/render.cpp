// pcl_semantic_render: a PNG picture of a labelled cloud (top, side or front parallel view),
// coloured as in the paper: floor blue, object yellow, ceiling red, artefact green.
#include <pcl_semantic/command_line.h>
#include <pcl_semantic/projection_image.h>
#include <pcl_semantic/sequence_io.h>

#include <cstdio>

using namespace pcl_semantic;

namespace
{
const char* kUsage =
    "usage: pcl_semantic_render IN.pcd OUT.png [options]\n"
    "  IN.pcd: a labelled cloud (PointXYZSemantic, e.g. from pcl_semantic_classify or _map)\n"
    "  --view top|side|front   projection (default top; top leaves the ceiling out)\n"
    "  --resolution M          metres per pixel (default 0.02)\n"
    "  --max-pixels N          longest image side (default 1600)\n"
    "  --with-ceiling          keep ceiling points in the top view\n";

int
run(const CommandLine& cl)
{
  cl.requirePositional(2, 2);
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
  const auto cloud = loadLabelledScan(cl.positional()[0]);
  ProjectionImage image(*cloud, v, resolution, max_pixels);
  image.drawLabelled(*cloud, cl.has("--with-ceiling"));
  image.save(cl.positional()[1]);
  std::printf("wrote %s (%d x %d pixels, %zu drawn)\n", cl.positional()[1].c_str(), image.width(), image.height(),
              image.countDrawn());
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("pcl_semantic_render", kUsage, run, argc, argv, {"--with-ceiling"},
                 {"--view", "--resolution", "--max-pixels"});
}
