#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace pcl_semantic;

namespace
{
using Poses = std::vector<Eigen::Isometry3d>;

Eigen::Isometry3d
pose(double x, double y, double yaw_deg = 0.0)
{
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(x, y, 0.0);
  p.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return p;
}

/// A 1 m square driven back to its start, without turning the sensor: 4 steps, path 4 m.
Poses
square()
{
  return {pose(0, 0), pose(1, 0), pose(1, 1), pose(0, 1), pose(0, 0)};
}

/// The square with step 2 (scan 1 to scan 2) 0.2 m off in x, every other step exact: scans
/// 2..4 all lie 0.2 m off.
Poses
squareWithOneStepOff()
{
  return {pose(0, 0), pose(1, 0), pose(1.2, 1), pose(0.2, 1), pose(0.2, 0)};
}

/// The same square with the sensor turning 90 degrees left at every corner.
Poses
turningSquare()
{
  return {pose(0, 0, 0), pose(1, 0, 90), pose(1, 1, 180), pose(0, 1, 270), pose(0, 0, 360)};
}

/// The turning square with one step (2) turning 5 degrees too far, the other steps exact.
Poses
turningSquareWithOneStepTurned()
{
  const Poses ref = turningSquare();
  Poses est = {ref[0], ref[1]};
  for (std::size_t i = 2; i < ref.size(); ++i) {
    Eigen::Isometry3d step = ref[i - 1].inverse() * ref[i];
    if (i == 2)
      step = step * pose(0, 0, 5);
    est.push_back(est.back() * step);
  }
  return est;
}
} // namespace

TEST(EvaluateSequence, ExactTrajectoryHasNoError)
{
  const SequenceError e = evaluateSequence(square(), square());
  EXPECT_EQ(e.scans, 5u);
  EXPECT_NEAR(e.ate_m, 0.0, 1e-12);
  EXPECT_NEAR(e.loop_end_m, 0.0, 1e-12);
  EXPECT_NEAR(e.step_max_m, 0.0, 1e-12);
  EXPECT_EQ(e.steps_over_threshold, 0u);
  EXPECT_NEAR(e.path_length_m, 4.0, 1e-12);
  EXPECT_NEAR(e.drift_percent, 0.0, 1e-10);
}

TEST(EvaluateSequence, OneStepOffInTranslation)
{
  const SequenceError e = evaluateSequence(squareWithOneStepOff(), square());
  // Positions off by 0, 0.2, 0.2, 0.2 m (scan 0 excluded): RMSE sqrt(3 * 0.04 / 4).
  EXPECT_NEAR(e.ate_m, std::sqrt(0.03), 1e-12);
  EXPECT_NEAR(e.ate_rotation_deg, 0.0, 1e-9);
  EXPECT_NEAR(e.loop_end_m, 0.2, 1e-12);
  EXPECT_NEAR(e.loop_end_deg, 0.0, 1e-9);
  // Step errors 0, 0.2, 0, 0: median 0, the max at step 2, one above 0.10 m.
  EXPECT_NEAR(e.step_median_m, 0.0, 1e-12);
  EXPECT_NEAR(e.step_max_m, 0.2, 1e-12);
  EXPECT_EQ(e.step_max_index, 2u);
  EXPECT_EQ(e.steps_over_threshold, 1u);
  // The reference's path (4 m), not the estimate's (3 + sqrt(1.04) m).
  EXPECT_NEAR(e.path_length_m, 4.0, 1e-12);
  EXPECT_NEAR(e.drift_percent, 100.0 * 0.2 / 4.0, 1e-10);
}

TEST(EvaluateSequence, StepErrorsHaveTheirMedianAndThreshold)
{
  // Steps of 1 m along x, estimated 1.01, 1.05 and 1.03 m: errors 0.01, 0.05, 0.03 m.
  const Poses ref = {pose(0, 0), pose(1, 0), pose(2, 0), pose(3, 0)};
  const Poses est = {pose(0, 0), pose(1.01, 0), pose(2.06, 0), pose(3.09, 0)};
  const SequenceError e = evaluateSequence(est, ref, 0.02);
  EXPECT_NEAR(e.step_median_m, 0.03, 1e-12);
  EXPECT_NEAR(e.step_max_m, 0.05, 1e-12);
  EXPECT_EQ(e.step_max_index, 2u);
  EXPECT_EQ(e.steps_over_threshold, 2u); // 0.05 and 0.03 exceed 0.02
  EXPECT_NEAR(e.step_threshold_m, 0.02, 0.0);
  EXPECT_NEAR(e.loop_end_m, 0.09, 1e-12);
  EXPECT_NEAR(e.drift_percent, 3.0, 1e-10);
  EXPECT_EQ(evaluateSequence(est, ref).steps_over_threshold, 0u); // default threshold 0.10 m
}

TEST(EvaluateSequence, OneStepTurnedTooFar)
{
  const SequenceError e = evaluateSequence(turningSquareWithOneStepTurned(), turningSquare());
  // Every step's translation is right, step 2's rotation 5 degrees off.
  EXPECT_NEAR(e.step_max_m, 0.0, 1e-12);
  EXPECT_NEAR(e.step_median_deg, 0.0, 1e-6);
  EXPECT_NEAR(e.step_max_deg, 5.0, 1e-9);
  // Scans 3 and 4 swing about scan 2: (R(5°) - I) applied to the rest of the path, (-1, 0)
  // for scan 3 and (-1, -1) for scan 4; |R(a) - I| scales by 2 sin(a / 2).
  const double chord = 2.0 * std::sin(2.5 * M_PI / 180.0);
  EXPECT_NEAR(e.loop_end_m, chord * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(e.loop_end_deg, 5.0, 1e-9);
  EXPECT_NEAR(e.ate_m, std::sqrt((chord * chord + 2.0 * chord * chord) / 4.0), 1e-12);
  EXPECT_NEAR(e.ate_rotation_deg, std::sqrt(3 * 25.0 / 4.0), 1e-9);
  EXPECT_NEAR(e.drift_percent, 100.0 * chord * std::sqrt(2.0) / 4.0, 1e-10);
}

TEST(EvaluateSequence, EstimateInAnotherMapFrameIsTheSame)
{
  const Eigen::Isometry3d frame = pose(3, -2, 40);
  Poses moved = squareWithOneStepOff();
  for (auto& p : moved)
    p = frame * p;
  const SequenceError a = evaluateSequence(squareWithOneStepOff(), square());
  const SequenceError b = evaluateSequence(moved, square());
  EXPECT_NEAR(b.ate_m, a.ate_m, 1e-12);
  EXPECT_NEAR(b.loop_end_m, a.loop_end_m, 1e-12);
  EXPECT_NEAR(b.step_max_m, a.step_max_m, 1e-12);
  EXPECT_EQ(b.step_max_index, a.step_max_index);
  EXPECT_NEAR(b.drift_percent, a.drift_percent, 1e-10);
}

TEST(EvaluateSequence, RefusesDifferentLengthsAndTooFewPoses)
{
  Poses shorter = square();
  shorter.pop_back();
  EXPECT_THROW(evaluateSequence(shorter, square()), InputError);
  EXPECT_THROW(evaluateSequence({pose(0, 0)}, {pose(0, 0)}), InputError);
  EXPECT_THROW(evaluateSequence({}, {}), InputError);
}
