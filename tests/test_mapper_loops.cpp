#include <pcl_semantic/filters/elevation_offset.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl_semantic;

namespace
{
struct MappedLoop
{
  SequenceError error;
  std::vector<ScanMapper::Loop> loops;
  ScanMapper::Relaxation relaxation;
};

/// The simulated arena's 32-scan loop from odometry, each scan as a scanner whose elevations
/// read `offset` (rad) high would give it and left uncorrected: a drift that opens the loop.
MappedLoop
mapArenaLoop(double offset, bool loop_closing)
{
  const auto scans = ScanSimulator(Scene::byName("arena"), ScannerModel()).simulateSequence(32, 1);
  ScanMapper mapper;
  ScanMapper::Options options;
  options.loop_closure.enabled = loop_closing;
  mapper.setOptions(options);
  std::vector<Eigen::Isometry3d> truth;
  for (const auto& s : scans) {
    ElevationOffset::Cloud::Ptr distorted(new ElevationOffset::Cloud);
    ElevationOffset::apply(*s.cloud, -offset, *distorted);
    mapper.addScan(distorted, s.odometry_pose);
    truth.push_back(s.groundtruth_pose);
  }
  mapper.finish();
  return {evaluateSequence(mapper.getPoses(), truth), mapper.getLoops(), mapper.getRelaxation()};
}
} // namespace

TEST(ScanMapperLoops, AnOpenLoopIsClosedAndAClosedOneLeftAlone)
{
  // True scans: the arena's loop agrees with the chain within a centimetre, so its loop is
  // registered and accepted but not open: nothing is relaxed (docs/bench/mapping.md unchanged).
  const MappedLoop closed = mapArenaLoop(0.0, true);
  ASSERT_FALSE(closed.loops.empty());
  for (const auto& loop : closed.loops)
    EXPECT_FALSE(loop.closes()) << loop.correction;
  EXPECT_FALSE(closed.relaxation.ran);

  // Elevations 1.5° off: every step pitches, the loop's end opens (measured 9.8 cm); closing it
  // must bring the end (measured 1.3 cm)
  // back and not make the trajectory worse.
  const double offset = 1.5 * M_PI / 180;
  const MappedLoop open = mapArenaLoop(offset, false);
  const MappedLoop relaxed = mapArenaLoop(offset, true);
  RecordProperty("open_loop_end_cm", std::to_string(open.error.loop_end_m * 100));
  RecordProperty("closed_loop_end_cm", std::to_string(relaxed.error.loop_end_m * 100));
  std::size_t closing = 0;
  for (const auto& loop : relaxed.loops)
    closing += loop.closes();
  ASSERT_GT(closing, 0u) << "open loop end " << open.error.loop_end_m << " m";
  EXPECT_TRUE(relaxed.relaxation.ran);
  EXPECT_TRUE(relaxed.relaxation.kept);
  EXPECT_GT(relaxed.relaxation.retained_after, relaxed.relaxation.retained_before);
  EXPECT_LT(relaxed.error.loop_end_m, 0.5 * open.error.loop_end_m);
  EXPECT_LT(relaxed.error.ate_m, open.error.ate_m);
}
