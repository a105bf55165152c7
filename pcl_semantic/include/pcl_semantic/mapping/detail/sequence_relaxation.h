#pragma once
/// \file sequence_relaxation.h
/// Closing the loops of a registered scan sequence and relaxing it (paper section 4's global
/// relaxation): loop candidates registered by ICP, the pose graph (Ceres) and LUM, kept only
/// if the scans are not less consistent for it.

#include <pcl_semantic/mapping/detail/adaptive_distance_schedule.h>
#include <pcl_semantic/mapping/loop_closure.h>
#include <pcl_semantic/mapping/detail/step_check.h>
#include <pcl_semantic/registration/registration_result.h>
#include <pcl_semantic/registration/icp_settings.h>
#include <pcl_semantic/registration/prepared_target.h>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include <string>
#include <vector>

namespace pcl_semantic
{
/// What ScanMapper::finish and ScanMapper::proposePoses do, and what they found (getLoops,
/// getRelaxation); the scans themselves stay the mapper's (Scans).
class SequenceRelaxation
{
public:
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  /// A loop candidate (LoopClosure::find) registered by ICP: scan `newer` against scan `older`
  /// from where the registered poses put it, d_max from the search radius (bounded by the
  /// scan's median range) down to the adaptive final d_max.
  struct Loop
  {
    LoopClosure::Candidate candidate;
    double first_max_distance = 0.0;       ///< m
    RegistrationResult registration;
    Eigen::Isometry3d newer_in_older = Eigen::Isometry3d::Identity(); ///< the ICP's answer
    double correction = 0.0;               ///< m the ICP moved it from the poses' (at the median range)
    double close_share = 0.0;              ///< pairs within 5 cm per source point
    std::vector<std::string> doubts;       ///< empty: accepted
    bool accepted() const { return doubts.empty(); }
    /// The map is open there: the ICP moved the scan more than kLoopOpen from where the
    /// registered poses put it. Only an accepted, open loop is an edge of the relaxation.
    bool open = false;
    bool closes() const { return accepted() && open; }
  };
  /// 5 cm, the consistency yardstick: a loop that agrees with the registered poses closer than
  /// this finds the map already closed, and spreading the loop ICP's own centimetre over the
  /// steps only adds it (the simulator's 32-scan loops: corrections of 0.2–1.1 cm, and three of
  /// its mapping rows 0.06–0.36 cm worse with them as edges).
  static constexpr double kLoopOpen = 0.05;

  /// Global relaxation's check (after finish()): the consistency of the scans before and after
  /// LUM, over consecutive scans and the accepted loops; LUM's poses are kept only if they are
  /// not worse.
  struct Relaxation
  {
    bool ran = false;            ///< LUM ran (enabled or a loop accepted, at least 3 scans)
    std::size_t loop_edges = 0;  ///< accepted loops among its edges
    std::size_t edges = 0;       ///< edges with enough pairs
    bool kept = false;           ///< its poses were kept (else the registered ones stay)
    double share_before = 0.0;   ///< share of points within 5 cm of a same-label partner in the previous scan
    double share_after = 0.0;
    double rms_before = 0.0;     ///< m, RMS of those pairs
    double rms_after = 0.0;
    double retained_before = 0.0; ///< Consistency::retained, the yardstick of `kept`
    double retained_after = 0.0;
    double moved = 0.0;          ///< m, mean pose change proposed
  };

  /// Consistency of the scans at `poses` (map frame): the map-quality yardstick
  /// (measureConsecutiveOverlaps, map_quality.h) on the matching points, pooled over all
  /// scans i >= 1 and the accepted loops (getLoops: the newer scan against the older): the
  /// share of the source scan's finite, non-artefact matching points with a same-label point
  /// of the target scan within `distance` (exact search; a label the target lacks counts as
  /// not within), and the RMS of those pairs. A loop pair counts as a consecutive one does (by
  /// its source scan's points):
  /// a closure spreads the loop's error over the consecutive pairs, so they alone would
  /// always call it worse.
  struct Consistency
  {
    double share = 0.0;
    double rms = 0.0;
    /// Mean over the same pairs of their share within `distance` at `poses` over their share
    /// where their own registration put them (a step: as registered; a loop: its ICP's): 1 at
    /// the registered poses before any loop is closed. What proposePoses compares: a closed
    /// loop raises its pair from near 0 to 1, while the steps lose a little each.
    double retained = 0.0;
  };

  /// The registered sequence as the mapper holds it, one entry per scan.
  struct Scans
  {
    std::vector<Eigen::Isometry3d> poses; ///< registered, map frame
    std::vector<std::string> names;
    std::vector<double> median_ranges;    ///< m, from the scanner
    const std::vector<LabelledCloud::Ptr>* reduced = nullptr;        ///< matching points, sensor frame
    const std::vector<Eigen::Isometry3d>* registered_steps = nullptr; ///< scan i in scan i−1's frame as registered
  };

  /// The mapper's settings for it (ScanMapper::Options).
  struct Options
  {
    LoopClosure::Options loop_closure;
    bool global_relaxation = false;
    int relaxation_iterations = 5;
    double pair_distance = 0.05;       ///< m, LUM pairs this close or closer
    std::size_t min_pairs = 200;       ///< LUM edges with fewer pairs are left out
    int loop_max_iterations = 150;     ///< the loop ICP's cap
    double final_max_distance = 0.25;  ///< m, the loop ICP's last d_max
  };

  /// Registers the loop candidates (getLoops) under `icp` (alignToTarget; the candidates to one
  /// older scan share its PreparedTarget), d_max from `schedules`, trusted by
  /// `check`; then, if a loop closes or global_relaxation is set, the pose graph over the steps
  /// and closing loops and LUM over the neighbours. Returns false (and leaves `relaxed`) where
  /// nothing ran.
  bool relax(const Scans& scans, const Options& options, const IcpSettings& icp, const AdaptiveDistanceSchedule& schedules,
             const StepCheck& check, std::vector<Eigen::Isometry3d>& relaxed);
  /// Whether `poses` may replace the registered ones: Consistency::retained not lower (to
  /// 0.001), or equal with no larger RMS. Fills the share, RMS and kept fields of
  /// getRelaxation(). Throws InputError for a wrong number of poses.
  bool propose(const Scans& scans, const std::vector<Eigen::Isometry3d>& poses);
  Consistency consistency(const Scans& scans, const std::vector<Eigen::Isometry3d>& poses, double distance) const;

  const Relaxation& getRelaxation() const { return relaxation_; }
  const std::vector<Loop>& getLoops() const { return loops_; }

private:
  /// One loop candidate registered (see Loop).
  Loop registerLoop(const Scans& scans, const LoopClosure::Candidate& candidate, const Options& options,
                    const IcpSettings& icp, const PreparedTarget<PointXYZSemantic>& older,
                    const AdaptiveDistanceSchedule& schedules, const StepCheck& check) const;
  /// consistency() at each of `pose_sets`, in one pass: each target's forest and each pair's
  /// share at its own registration are measured once for all of them.
  std::vector<Consistency> measure(const Scans& scans, const std::vector<const std::vector<Eigen::Isometry3d>*>& pose_sets,
                                   double distance) const;

  Relaxation relaxation_;
  std::vector<Loop> loops_;
};
} // namespace pcl_semantic
