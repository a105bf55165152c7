#pragma once
/// \file scan_mapper.h
/// 6D SLAM of a scan sequence (paper sections 3 and 4): classify, reduce, register each scan
/// against its predecessor (pairwise) or against all registered scans (metascan).

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>
#include <pcl_semantic/mapping/detail/adaptive_distance_schedule.h>
#include <pcl_semantic/mapping/loop_closure.h>
#include <pcl_semantic/mapping/detail/scan_labeller.h>
#include <pcl_semantic/mapping/detail/sequence_relaxation.h>
#include <pcl_semantic/mapping/detail/step_check.h>
#include <pcl_semantic/mapping/detail/surface_visibility.h>
#include <pcl_semantic/mapping/detail/voxel_metascan.h>
#include <pcl_semantic/registration/error_metric.h>
#include <pcl_semantic/registration/icp_settings.h>
#include <pcl_semantic/registration/prepared_target.h>
#include <pcl_semantic/registration/registration_result.h>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include <array>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Registers scans one at a time as they arrive (addScan), so it runs online on a robot, or
/// a whole sequence. Scan 0 keeps its odometry pose (or the identity) and anchors the map
/// frame. Scan i starts from a predicted pose:
/// - with odometry for scans i−1 and i: the registered pose of scan i−1 composed with the
///   odometry increment, pose_{i−1} · (odo_{i−1}⁻¹ · odo_i);
/// - without: constant velocity, pose_{i−1} · (pose_{i−2}⁻¹ · pose_{i−1}) (scan 1: pose_0).
/// d_max follows Options::schedule where odometry is given; a predicted pose gets
/// Options::adaptive: a first d_max of 3σ of the prediction errors seen so far (KISS-ICP's
/// AdaptiveThreshold), halved down to its final d_max. Every match is checked; a doubtful one
/// (not converged, too few pairs, a large residual, or too little overlap: the paper's
/// RoboCup 2004 problem) is reported in the scan's warnings, naming the scan, instead of being
/// silently accepted.
///
/// addScan is the pipeline (predict → label → register → add); its parts are
/// AdaptiveDistanceSchedule, ScanLabeller, VoxelMetascan, SurfaceVisibility and StepCheck, and
/// finish()'s SequenceRelaxation. Each registration runs the ICP's core (alignToTarget) on a
/// PreparedTarget, which a scan's retries share where their target is the same.
class ScanMapper
{
public:
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  /// d_max for a scan whose pose is predicted (AdaptiveDistanceSchedule::Options).
  using AdaptiveDistance = AdaptiveDistanceSchedule::Options;

  /// A doubtful step (StepCheck) is registered again from the other predictions, and the
  /// most consistent result is kept. If none of them converged, once more from the most
  /// consistent with Options::schedule (the narrow d_max a good start gets, named "..., narrow"):
  /// the lidar walk's scan 4 oscillated 7 cm / 1° off from every wide start and converged from
  /// there (drift 0.69 -> 0.26 %; the mapping bench's 28 rows unchanged).
  struct Retry
  {
    bool enabled = true;
    /// Retries may take this many times Options::max_iterations: a doubtful step is often
    /// one that had not finished turning (a carried lidar turns up to 40° in 0.5 s).
    int iteration_factor = 3;
    /// A pose change over this many times the start's expected error (3σ, or the first d_max
    /// of a fixed schedule), at the scan's median range, is a pose jump: doubtful.
    double jump_factor = 2.0;
    /// How much larger a share of the source points within 5 cm of their partner a retry
    /// must hold to replace the first try (the lidar walk's good retries gained 0.045–0.08).
    double margin = 0.02;
  };

  /// One registration of a scan from one start (step_check.h).
  using Attempt = StepAttempt;

  /// Metascan mode: what of the metascan a new scan is registered against (voxel_metascan.h).
  using LocalMap = VoxelMetascan::Options;
  /// Both modes: only the target surfaces the new scan can see (surface_visibility.h).
  using Visibility = SurfaceVisibility::Options;

  /// Loop closing and global relaxation (sequence_relaxation.h).
  using Loop = SequenceRelaxation::Loop;
  static constexpr double kLoopOpen = SequenceRelaxation::kLoopOpen;
  using Relaxation = SequenceRelaxation::Relaxation;
  /// Consistency of the scans at `poses` (map frame), see SequenceRelaxation::Consistency.
  using Consistency = SequenceRelaxation::Consistency;
  Consistency consistency(const std::vector<Eigen::Isometry3d>& poses, double distance = 0.05) const;

  struct Options
  {
    /// The ICP (IcpSettings): forest or one tree, search, metric, acceleration, convergence,
    /// the iteration cap (retries and loops may take Retry::iteration_factor times it), and the
    /// d_max schedule where odometry gives the guess (the metric's, {0: 0.3, 5: 0.25} for point
    /// to plane; paper() and point to point: the paper's {0: 0.15, 15: 0.05}). IcpSettings'
    /// defaults without the source subset (defaultIcp: the mapping benches were not re-run
    /// with it). The ICP's own back-face test is always off here: what of its target a scan can
    /// see is the mapper's (Visibility), as the metascan lies in the map frame and has no one
    /// viewpoint.
    IcpSettings icp = defaultIcp();
    bool metascan = false;                      ///< register against all scans so far
    LocalMap local_map;                         ///< metascan mode: the part registered against
    Visibility visibility;                      ///< both modes: only what the new scan can see
    /// The scanner's elevation offset δ (rad; ElevationOffset::estimate), taken out of every
    /// scan before it is labelled (ElevationOffset::apply); 0: the scans as given.
    double elevation_offset = 0.0;
    double voxel_size = 0.0;                    ///< label-preserving reduction; 0 = all points
    /// The reduction's median filter of the ranges along each profile (organized scans) also
    /// with all points (voxel_size 0); with a voxel size it always runs.
    bool median_all_points = false;
    /// d_max where the guess is predicted (no odometry): see AdaptiveDistance.
    AdaptiveDistance adaptive;
    /// pcl::registration::LUM after the sequence, also where no loop was found (with an
    /// accepted loop it always runs, unless loop_closure is disabled).
    bool global_relaxation = false;
    int relaxation_iterations = 5;
    /// Revisited places (LoopClosure): registered, and where open closed on a pose graph.
    LoopClosure::Options loop_closure;
    double relaxation_pair_distance = 0.05;     ///< LUM pairs this close or closer (m)
    // Doubtful-match thresholds.
    std::size_t min_pairs = 200;
    double max_rms = 0.04;                      ///< m, of the pairs within 5 cm (RegistrationResult::close_rms)
    double min_overlap = 0.25;                  ///< pairs / source points taking part
    Retry retry;

    /// The paper's method exactly: the ICP's (IcpSettings::setPaperMethod: approximate forest
    /// (`forest`) or single tree, 0.15 m for 15 iterations then 0.05 m, no acceleration, no
    /// early drop, point to point), the whole metascan, one registration per scan, no loops.
    /// The classifier's paper rule is set apart, on classifier().
    static Options paper(bool forest = true);
    /// IcpSettings' defaults without the source subset.
    static IcpSettings defaultIcp();
    /// The metric and the defaults that follow from it, their one home in the mapper: the
    /// ICP's (IcpSettings::setMetric, still without the subset) and, for point to point, no
    /// back-face culling, no metascan median and the paper's final adaptive d_max (0.05 m;
    /// point to plane 0.25 m), as paper() has them.
    void setMetric(ErrorMetric metric);
  };

  /// Where a scan's initial pose came from (adaptive_distance_schedule.h).
  using Prediction = PosePrediction;
  static const char*
  predictionName(Prediction prediction) { return posePredictionName(prediction); }

  struct ScanRecord
  {
    int index = 0;
    std::string name;
    Eigen::Isometry3d initial_pose = Eigen::Isometry3d::Identity(); ///< predicted: where the ICP started
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();         ///< registered
    bool has_odometry = false;                                       ///< odometry_pose given
    Eigen::Isometry3d odometry_pose = Eigen::Isometry3d::Identity(); ///< as given
    Prediction prediction = Prediction::Odometry;                    ///< how initial_pose came about
    /// σ of AdaptiveThreshold (m) the first d_max came from; 0 where Options::schedule was used.
    double predicted_sigma = 0.0;
    /// The scanner's position in the scan's frame (the input's sensor_origin_, PCD VIEWPOINT).
    Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();
    double median_range = 0.0;       ///< m, from the scanner: the lever of a rotation error
    /// Every registration tried, the first from the prediction; one is kept (a doubtful
    /// first one is retried, see Options::retry).
    std::vector<Attempt> attempts;
    std::size_t target_points = 0;   ///< points registered against (metascan: the cropped map)
    std::size_t points = 0;          ///< valid points of the scan
    std::size_t reduced_points = 0;  ///< points used for matching
    std::array<std::size_t, kNumLabels> label_counts{};
    double classify_ms = 0.0, reduce_ms = 0.0;
    RegistrationResult registration; ///< empty for scan 0
    std::vector<std::string> warnings;
  };

  ScanMapper();

  void setOptions(const Options& options);
  const Options& getOptions() const { return options_; }
  /// The classifier used on every scan (configure tau, sigma, profile axis, ...).
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic>& classifier() { return labeller_.classifier(); }

  /// Classifies, reduces and registers one scan (sensor frame) given its odometry pose (map
  /// frame). Returns its record. Throws InputError for an empty scan or one without finite
  /// points.
  const ScanRecord& addScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan,
                            const Eigen::Isometry3d& odometry_pose, const std::string& name = "");
  /// The same without odometry: the pose is predicted (constant velocity) and d_max adapted.
  const ScanRecord& addScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, const std::string& name = "");
  /// The pose the next scan would start from, with its odometry pose or without (nullptr),
  /// and how it is predicted.
  Eigen::Isometry3d predictPose(const Eigen::Isometry3d* odometry_pose, Prediction& prediction) const;
  /// σ of the prediction errors so far (m), see AdaptiveThreshold.
  double getPredictionSigma() const { return schedules_.sigma(); }
  /// Closes loops and relaxes: the loop candidates (Options::loop_closure) registered by ICP
  /// (getLoops), then, if a loop was accepted or global_relaxation is set, GlobalRelaxation
  /// (LUM) over the neighbours within loop_closure.min_scans_apart and the accepted loops.
  /// LUM's poses are kept only if consistency() (share within 5 cm, then RMS, loops
  /// counted) is not worse than before; getRelaxation() says what happened.
  /// Returns the mean pose change it made (m), 0 when not run or not kept.
  double finish();
  const Relaxation& getRelaxation() const { return relaxation_.getRelaxation(); }
  const std::vector<Loop>& getLoops() const { return relaxation_.getLoops(); }
  /// Replaces the poses by `poses` (one per scan, e.g. from a relaxation) only if the
  /// consistency of the scans is not worse: Consistency::retained not lower (to 0.001), or
  /// equal with no larger RMS. Fills the share and RMS fields of getRelaxation();
  /// returns whether they were kept. Throws InputError for a wrong number of poses.
  bool proposePoses(const std::vector<Eigen::Isometry3d>& poses);

  std::size_t size() const { return records_.size(); }
  const std::vector<ScanRecord>& getRecords() const { return records_; }
  std::vector<Eigen::Isometry3d> getPoses() const;
  /// The labelled scan (full resolution, sensor frame) of scan i.
  const LabelledCloud& getLabelledScan(std::size_t i) const { return labelled_[i]; }
  /// All scans at full resolution in the map frame, labelled and coloured.
  LabelledCloud::Ptr buildMap() const;
  /// Total registration time over all scans (ms), and iterations.
  double getTotalRegistrationMs() const;
  int getTotalIterations() const;

private:
  const ScanRecord& addScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan,
                            const Eigen::Isometry3d* odometry_pose, const std::string& name);
  /// A new record: its name, odometry, predicted start and sensor origin.
  ScanRecord startRecord(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan,
                         const Eigen::Isometry3d* odometry_pose, const std::string& name) const;
  /// Registers the reduced scan against its predecessor or the metascan from the record's
  /// initial pose, and again from the other starts if that is doubtful; sets the record's
  /// pose, registration result, warnings and attempts.
  void registerScan(const LabelledCloud::Ptr& reduced, ScanRecord& record);
  /// What a scan is registered against.
  enum class Target
  {
    PreviousScan, ///< its predecessor's visible part (pairwise)
    Metascan      ///< the metascan's part within its reach
  };
  /// What a step is registered against first: the metascan only with
  /// LocalMap::pairwise_anchor off; otherwise the previous scan, the metascan after it
  /// (registerOnMetascan).
  Target firstTarget() const;
  /// The ICP's settings of every registration: Options::icp with the ICP's own back-face test off.
  IcpSettings icpSettings() const;
  /// `target` prepared under `settings`: the kept one if it is that cloud's and fits, else a
  /// new one, kept (`build_ms` its time, else 0).
  const PreparedTarget<PointXYZSemantic>& prepare(const LabelledCloud::Ptr& target, const IcpSettings& settings,
                                                  double& build_ms);
  /// One registration from `start` (map frame) with `schedule` and `max_iterations`.
  Attempt registerFrom(const LabelledCloud::Ptr& reduced, const ScanRecord& record, const Eigen::Isometry3d& start,
                       const std::vector<DistanceStep>& schedule, int max_iterations, double sigma,
                       const std::string& name, Target against);
  /// What a scan at `start` is registered against: the previous scan's visible part (in its
  /// frame; `guess` the start there) or the metascan's (map frame).
  LabelledCloud::Ptr targetFor(const LabelledCloud& reduced, const ScanRecord& record, const Eigen::Isometry3d& start,
                               double first_max_distance, Target against, Eigen::Matrix4f& guess) const;
  /// Metascan mode (LocalMap::pairwise_anchor): the prediction registered against the
  /// metascan with `schedule` ("metascan from the prediction"), else attempt `pairwise`'s pose
  /// refined on it ("metascan from the pairwise pose"); returns the attempt to keep: the first
  /// of them that is trusted and within the guess schedule's first d_max of attempt
  /// `pairwise`'s pose, else `pairwise` (with a note).
  std::size_t registerOnMetascan(const LabelledCloud::Ptr& reduced, ScanRecord& record,
                                 const std::vector<DistanceStep>& schedule, std::size_t pairwise,
                                 std::vector<std::string>& notes);
  /// Where a doubtful step is registered again from (map frame).
  struct Start
  {
    std::string name;
    Eigen::Isometry3d pose;
  };
  /// The prediction again with a wide d_max, then the other predictions.
  std::vector<Start> retryStarts(const ScanRecord& record) const;
  /// The retries of a doubtful first attempt (Options::retry), added to the record's attempts.
  void retry(const LabelledCloud::Ptr& reduced, ScanRecord& record);
  /// pose_{i−1} · (pose_{i−2}⁻¹ · pose_{i−1}); needs two registered scans.
  Eigen::Isometry3d constantVelocityPose() const;
  /// Metascan mode: adds a registered scan's points (the matching ones, or the median-filtered
  /// `labelled`, LocalMap::median) at its pose.
  void addToMetascan(const LabelledCloud::Ptr& reduced, const LabelledCloud& labelled, const ScanRecord& record);
  /// The registered sequence, for the relaxation.
  SequenceRelaxation::Scans registeredScans() const;

  Options options_;
  AdaptiveDistanceSchedule schedules_;   ///< d_max per prediction, learnt prediction errors
  StepCheck step_check_;                 ///< Options' doubtful-match thresholds
  ScanLabeller labeller_;                ///< the label stage: labels, matching points
  PreparedTarget<PointXYZSemantic>::ConstPtr prepared_; ///< the last target, for a scan's retries
  SurfaceVisibility visibility_;
  VoxelMetascan metascan_;               ///< metascan mode: the registered scans, map frame
  std::vector<ScanRecord> records_;
  std::vector<LabelledCloud> labelled_;  ///< full resolution, sensor frame
  std::vector<LabelledCloud::Ptr> reduced_; ///< matching points, sensor frame
  std::vector<Eigen::Isometry3d> registered_steps_; ///< scan i in scan i−1's frame as registered (0: identity)
  std::vector<std::vector<Eigen::Vector3f>> normals_; ///< their orientedNormals, sensor frame (pairwise mode)
  SequenceRelaxation relaxation_;        ///< loops and relaxation (finish, proposePoses)
};
} // namespace pcl_semantic
