#pragma once
/// \file step_check.h
/// Whether a registered step can be trusted (the paper's RoboCup 2004 problem), and which of a
/// step's registrations is kept.

#include <pcl_semantic/registration/registration_result.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// One registration of a scan from one start: what StepCheck thought of it.
struct StepAttempt
{
  std::string start;                  ///< predictionName of the start, or "wide" variants
  double first_max_distance = 0.0;    ///< m
  int max_iterations = 0;
  std::size_t target_points = 0;      ///< registered against (metascan: the cropped map)
  RegistrationResult registration;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity(); ///< map frame
  std::vector<std::string> doubts;    ///< StepCheck's findings (empty: trusted)
  double close_share = 0.0;           ///< pairs within 5 cm per source point: the consistency kept by
  bool kept = false;
};

/// Pure functions of a registration and the mapper's doubtful-match thresholds
/// (ScanMapper::Options::min_pairs, max_rms, min_overlap and Retry).
class StepCheck
{
public:
  struct Limits
  {
    std::size_t min_pairs = 200;
    double max_rms = 0.04;     ///< m, of the pairs within 5 cm (RegistrationResult::close_rms)
    double min_overlap = 0.25; ///< pairs / source points taking part
    double jump_factor = 2.0;  ///< ScanMapper::Retry::jump_factor
    double margin = 0.02;      ///< ScanMapper::Retry::margin
  };

  StepCheck() = default;
  explicit StepCheck(const Limits& limits) : limits_(limits) {}

  /// The doubts about one registration of scan `name` (the paper's RoboCup 2004 problem): not
  /// converged, too few pairs, a large residual, too little overlap.
  std::vector<std::string> doubts(const RegistrationResult& registration, const std::string& name) const;
  /// A pose jump, judged from the attempt's own start (map frame): the ICP moved the scan
  /// further than Limits::jump_factor times what its start was expected to be off (3σ, or the
  /// first d_max where no σ applies). Empty: no jump.
  std::string poseJump(const StepAttempt& attempt, const Eigen::Isometry3d& start, double sigma,
                       double median_range, const std::string& name) const;
  /// The attempt to keep: the largest share within 5 cm, the first one given Limits::margin.
  std::size_t kept(const std::vector<StepAttempt>& attempts) const;

  /// `v` with `digits` decimals, for the doubts' texts.
  static std::string fixed(double v, int digits);

private:
  Limits limits_;
};
} // namespace pcl_semantic
