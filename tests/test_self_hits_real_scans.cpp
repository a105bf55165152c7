// Self-hits on the shared real scans (no ground truth): how many points the defaults, and the
// learning with its 6-scan minimum lowered to the scans there are, mark as self-hits. The
// defaults must mark none (too few scans); the lowered learning is reported, not judged.
// Skipped where the shared data is absent.
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/classification/self_hit_region.h>
#include <pcl_semantic/io/kitti_reader.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/uos_reader.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;
using namespace pcl_semantic;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;
using Clouds = std::vector<SelfHitRegion::Cloud::ConstPtr>;

namespace
{
const fs::path kData = PCL_SEMANTIC_DATA_DIR;

/// Points labelled artefact per scan with the default classifier given `region`, and how many
/// of them lie within 1 m of the sensor.
void
report(const std::string& name, const Clouds& scans, const SelfHitRegion& region, const char* how)
{
  for (std::size_t k = 0; k < scans.size(); ++k) {
    Classifier c;
    c.setArtefactRegion(region);
    c.setInputCloud(scans[k]);
    pcl::PointCloud<PointXYZSemantic> out;
    c.filter(out);
    std::size_t finite = 0, near = 0;
    for (const auto& p : out) {
      finite += std::isfinite(p.x);
      near += p.label == 4 && p.getVector3fMap().norm() < 1.0f;
    }
    std::printf("| %s | scan %zu | %s | %zu | %zu | %zu |\n", name.c_str(), k, how, finite, c.getLabelCounts()[4], near);
  }
}

void
measure(const std::string& name, const Clouds& scans)
{
  SelfHitRegion defaults;
  EXPECT_FALSE(defaults.learn(scans)) << name; // fewer than 6 scans: nothing learned
  report(name, scans, defaults, "default");
  SelfHitRegion lowered;
  lowered.setMinScans(2);
  lowered.learn(scans);
  std::printf("%s, minimum lowered to %zu scans: %s\n", name.c_str(), scans.size(), lowered.getLearnMessage().c_str());
  report(name, scans, lowered, "learned, minimum 2 scans");
}
} // namespace

TEST(SelfHitsOnRealScans, CountsOnTheSharedScans)
{
  REQUIRE_SAMPLE_DATA((kData / "pcl_room_scans").string());
  std::printf("| data | scan | self-hit handling | finite points | marked artefact | of them within 1 m |\n");
  std::printf("|---|---|---|---|---|---|\n");
  measure("pcl_room_scans", {loadScan((kData / "pcl_room_scans" / "room_scan1.pcd").string()),
                             loadScan((kData / "pcl_room_scans" / "room_scan2.pcd").string())});
  Clouds uos;
  for (const char* f : {"scan000.3d", "scan001.3d", "scan002.3d"})
    uos.push_back(readUosScan((kData / "3dtk_dat" / f).string()).cloud);
  measure("3dtk_dat", uos);
  Clouds kitti;
  for (const char* f : {"000094.bin", "000095.bin"}) {
    const auto sweep = readKittiBin((kData / "kitti00_frames_94_95" / "velodyne" / f).string());
    kitti.push_back(organizeVelodyne(*sweep).cloud);
  }
  measure("kitti00_frames_94_95", kitti);
}
