// What the README's set-up commands promise beyond the build itself.
#include <gtest/gtest.h>

#include <cstdlib>

TEST(Setup, PclViewerIsInstalledForTheDemosHint)
{
  // run_demo.sh ends with "Map: pcl_viewer .../map.pcd": the set-up installs pcl-tools for it.
  EXPECT_EQ(std::system("command -v pcl_viewer >/dev/null 2>&1"), 0)
      << "pcl_viewer is not on PATH: scripts/setup.sh should have installed pcl-tools";
}
