#pragma once
/// \file scan_mapper.h
/// 6D SLAM of a scan sequence (paper sections 3 and 4): classify, reduce, register each scan
/// against its predecessor (pairwise) or against all registered scans (metascan).

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>
#include <pcl_semantic/mapping/adaptive_threshold.h>
#include <pcl_semantic/mapping/loop_closure.h>
#include <pcl_semantic/registration/error_metric.h>
#include <pcl_semantic/registration/registration_result.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include <cstdint>
#include <string>
#include <unordered_map>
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
class ScanMapper
{
public:
  using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  /// d_max for a scan whose pose is predicted, not measured: coarse to fine
  /// (DistanceSchedule::coarseToFine) from 3σ of AdaptiveThreshold to final_max_distance.
  struct AdaptiveDistance
  {
    bool enabled = true;              ///< false: Options::schedule for every scan
    /// Prior σ before any prediction error was seen (m). 3σ = 1 m: the first prediction
    /// knows no velocity yet, and a car at 10 m/s moves 1 m per 10 Hz sweep.
    double initial_sigma = 1.0 / 3.0;
    double min_motion = 0.1;          ///< m: smaller prediction errors are not counted (KISS-ICP's)
    /// m, the last step, as DistanceSchedule::withoutGuess for the default point-to-plane
    /// metric (measured there); Options::paper() and point to point: kWithoutGuessFinal.
    double final_max_distance = DistanceSchedule::kPlaneFinal;
    /// Before halving d_max (earlier when a step converges).
    int iterations_per_step = DistanceSchedule::kWithoutGuessIterationsPerStep;
    /// What the scans support: the first d_max is at most this share of the scan's median
    /// range (0: unbounded). A partner further off than the typical range is as likely another
    /// surface as the same one, so a larger d_max adds wrong pairs, not reach (a swaying
    /// sensor's 3σ grew to 5.2 m and its scan ended 1.79 m off). Not half the range: the
    /// simulated corridor's median range is 1.3 m, its stop-and-go steps about 1 m, and 0.5
    /// took it from 74 cm to 181 cm off without odometry.
    double max_share_of_range = 1.0;
    /// Odometry's own σ (m), learnt from its prediction errors the same way: while 3σ stays
    /// within twice the first d_max of Options::schedule (and within 0.6 m, twice the plane
    /// metric's, for any metric) that schedule is used; beyond it d_max starts at 3σ (bounded
    /// as above) and ends at the schedule's last d_max. Poor wheel odometry (Hannover1: steps up to 1 m off) is
    /// otherwise out of the ICP's reach at every step.
    bool odometry = true;
  };

  /// A doubtful step (checkMatch) is registered again from the other predictions, and the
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

  /// One registration of a scan from one start: what checkMatch thought of it.
  struct Attempt
  {
    std::string start;                  ///< predictionName of the start, or "wide" variants
    double first_max_distance = 0.0;    ///< m
    int max_iterations = 0;
    std::size_t target_points = 0;      ///< registered against (metascan: the cropped map)
    RegistrationResult registration;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity(); ///< map frame
    std::vector<std::string> doubts;    ///< checkMatch's findings (empty: trusted)
    double close_share = 0.0;           ///< pairs within 5 cm per source point: the consistency kept by
    bool kept = false;
  };

  /// Metascan mode: what of the metascan a new scan is registered against.
  struct LocalMap
  {
    /// Only the metascan within the new scan's reach: the bounding box of its matching points
    /// at the predicted pose, grown by the first d_max and `margin`. Bounds the target (and
    /// its trees) by what one scan can see, not by the length of the sequence. false: the
    /// whole metascan (the paper's).
    bool crop = true;
    double margin = 0.5; ///< m beyond the first d_max: the ICP's own motion at the box's edge
    /// Voxel map (m): the metascan holds, per voxel and label, the centroid of all the points
    /// registered into it, instead of every point. A scan area seen by k scans otherwise holds
    /// k noisy copies of each surface, and a nearest partner within that thick, dense slab
    /// pulls a point hardly at all: the all-points metascan's drift (see README). 0: every
    /// point kept (the paper's metascan).
    double voxel_size = 0.05;
    /// The metascan takes each scan's points with the reduction's median filter of the ranges
    /// along each profile (organized scans) even where the scan is matched with its raw
    /// points (Options::voxel_size 0 without median_all_points): the map is what every later
    /// scan pairs with, and 3 cm of range noise in it biased those pairs. Corridor, 32 scans,
    /// all points, kernel_ratio 1/3: 1.13 -> 0.61 cm (see README). false: the matching points (the paper's;
    /// the map tool's --metric point-to-point too: the 9-scan corridor's metascan measured
    /// 1.19 -> 1.62 cm with it, one iteration cap).
    bool median = true;
  };

  /// What of a target (the previous scan, or the metascan) a new scan is registered against:
  /// only the surfaces it can see from its predicted pose.
  struct Visibility
  {
    /// Leave out the target points whose surface faces away from the new scan's predicted
    /// sensor position: each registered scan's matching points get their surface normal
    /// (LabelAwareNormals, as the ICP's, turned towards the sensor that saw them; in the
    /// voxel map the sum over the voxel's points), and a point is left out when the new
    /// sensor lies more than `tolerance` behind that surface's plane. A scan that has just
    /// passed through a door sees the lab side of the 10 cm thick wall, and without this pairs
    /// it with the corridor side the map holds, 10 cm away and well within the plane metric's
    /// 0.25 m: the scan slid 2.5–3 cm back towards the corridor at every door passage of the
    /// 32-scan corridor (see README). false: every target point (the paper's, and
    /// Options::paper()'s). Meant for the plane metric: with point to point, whose last d_max
    /// (5 cm) does not reach the other face, it measured mixed on that corridor (metascan
    /// 3.63 cm / 0.59° against 4.60 cm / 0.20° without) and cost the 9-scan corridor two
    /// iteration caps, so the map tool turns it off with --metric point-to-point.
    bool cull_back_faces = true;
    double tolerance = 0.1; ///< m: a sensor this close to a surface's plane still sees it
  };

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
  Consistency consistency(const std::vector<Eigen::Isometry3d>& poses, double distance = 0.05) const;

  struct Options
  {
    bool semantic = true;                       ///< forest of trees (false: one tree)
    Icp::SearchMode search_mode = Icp::SearchMode::Cached; ///< approximate answers, leaf cache
    bool exact_refinement = false;              ///< exact search after approximate convergence
    bool acceleration = true;                   ///< Besl–McKay acceleration (not the paper's)
    /// The ICP's source subset first (SemanticIterativeClosestPoint::setSourceSubset, on by
    /// default there). Off here: the mapping benches were not re-run with it.
    bool source_subset = false;
    /// Drop to the next d_max when a stage converges early (not the paper's, which keeps
    /// d_max 0.15 m for all of the first 15 iterations).
    bool advance_on_convergence = true;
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
    int max_iterations = 50;
    /// The ICP's error metric (SemanticIterativeClosestPoint::setErrorMetric).
    ErrorMetric metric = ErrorMetric::PointToPlane;
    /// d_max where odometry gives the guess: DistanceSchedule::withGuess(metric), {0: 0.3, 5: 0.25}
    /// for point to plane; Options::paper() and point to point: the paper's {0: 0.15, 15: 0.05}.
    std::vector<Icp::DistanceStep> schedule = DistanceSchedule::withGuess(ErrorMetric::PointToPlane).steps();
    /// d_max where the guess is predicted (no odometry): see AdaptiveDistance.
    AdaptiveDistance adaptive;
    /// pcl::registration::LUM after the sequence, also where no loop was found (with an
    /// accepted loop it always runs, unless loop_closure is disabled).
    bool global_relaxation = false;
    int relaxation_iterations = 5;
    /// Revisited places (LoopClosure): registered, and their edges relaxed with LUM.
    LoopClosure::Options loop_closure;
    /// LUM's iterations where a loop is closed: metres of loop error take more than the few
    /// iterations that polish a consistent sequence.
    int loop_relaxation_iterations = 20;
    double relaxation_pair_distance = 0.05;     ///< LUM pairs this close or closer (m)
    // Doubtful-match thresholds.
    std::size_t min_pairs = 200;
    double max_rms = 0.04;                      ///< m, of the pairs within 5 cm (RegistrationResult::close_rms)
    double min_overlap = 0.25;                  ///< pairs / source points taking part
    Retry retry;

    /// The paper's method exactly (as setPaperPreset for the ICP): approximate forest
    /// (`forest`) or single tree by plain descent, 0.15 m for 15 iterations then 0.05 m, no
    /// acceleration, no early drop, no refinement. The classifier's paper rule is set apart,
    /// on classifier().
    static Options paper(bool forest = true);
  };

  /// Where a scan's initial pose came from.
  enum class Prediction
  {
    Odometry,         ///< the odometry increment (or, for scan 0, its odometry pose)
    ConstantVelocity, ///< the last registered increment repeated
    PreviousPose,     ///< no motion known yet (scan 1 without odometry), or scan 0 at the identity
  };
  static const char*
  predictionName(Prediction prediction);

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
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic>& classifier() { return classifier_; }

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
  double getPredictionSigma() const { return threshold_.sigma(); }
  /// Closes loops and relaxes: the loop candidates (Options::loop_closure) registered by ICP
  /// (getLoops), then, if a loop was accepted or global_relaxation is set, GlobalRelaxation
  /// (LUM) over the neighbours within loop_closure.min_scans_apart and the accepted loops.
  /// LUM's poses are kept only if consistency() (share within 5 cm, then RMS, loops
  /// counted) is not worse than before; getRelaxation() says what happened.
  /// Returns the mean pose change it made (m), 0 when not run or not kept.
  double finish();
  const Relaxation& getRelaxation() const { return relaxation_; }
  const std::vector<Loop>& getLoops() const { return loops_; }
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
  /// The d_max schedule for a scan predicted by `prediction`, and the σ it came from (0: none).
  std::vector<Icp::DistanceStep> scheduleFor(Prediction prediction, double median_range, double& sigma) const;
  /// Labels `scan` into `labelled` and reduces it; fills the record's counts and times.
  LabelledCloud::Ptr classifyAndReduce(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, LabelledCloud& labelled,
                                       ScanRecord& record);
  /// Registers the reduced scan against its predecessor or the metascan from the record's
  /// initial pose, and again from the other starts if that is doubtful; sets the record's
  /// pose, registration result, warnings and attempts.
  void registerScan(const LabelledCloud::Ptr& reduced, ScanRecord& record);
  /// One registration from `start` (map frame) with `schedule` and `max_iterations`.
  Attempt registerFrom(const LabelledCloud::Ptr& reduced, const ScanRecord& record, const Eigen::Isometry3d& start,
                       const std::vector<DistanceStep>& schedule, int max_iterations, double sigma,
                       const std::string& name);
  /// Where a doubtful step is registered again from (map frame).
  struct Start
  {
    std::string name;
    Eigen::Isometry3d pose;
  };
  /// The prediction again with a wide d_max, then the other predictions.
  std::vector<Start> retryStarts(const ScanRecord& record) const;
  /// d_max for a start of `sigma` (m) on a scan of `median_range`: 3σ bounded by the range,
  /// halved down to `final_max_distance`.
  std::vector<DistanceStep> adaptiveSchedule(double sigma, double median_range, double final_max_distance) const;
  /// pose_{i−1} · (pose_{i−2}⁻¹ · pose_{i−1}); needs two registered scans.
  Eigen::Isometry3d constantVelocityPose() const;
  /// One loop candidate registered (see Loop).
  Loop registerLoop(const LoopClosure::Candidate& candidate);
  /// Metascan mode: the target for a scan (the cropped map, or all of it).
  LabelledCloud::Ptr metascanTarget(const LabelledCloud& reduced, const Eigen::Isometry3d& pose,
                                    double first_max_distance) const;
  /// Metascan mode: adds a registered scan's matching points (map frame) and their oriented
  /// normals (map frame, weighted; zero: none).
  void addToMetascan(const LabelledCloud& in_map, const std::vector<Eigen::Vector3f>& normals);
  /// The matching points' surface normals (sensor frame), turned towards the sensor and
  /// scaled by their weight (zero: no surface); empty without Visibility::cull_back_faces.
  std::vector<Eigen::Vector3f> orientedNormals(const LabelledCloud& reduced, const Eigen::Vector3f& sensor) const;
  /// Whether a sensor at `sensor` can see the surface through `point` with the oriented
  /// normal `normal` (zero: unknown, seen).
  bool visible(const Eigen::Vector3f& point, const Eigen::Vector3f& normal, const Eigen::Vector3f& sensor) const;
  /// The doubts about one registration (the paper's RoboCup 2004 problem): not converged,
  /// too few pairs, a large residual, too little overlap, or a pose change beyond the first
  /// d_max (what the prediction's error was thought to be at most).
  std::vector<std::string> checkMatch(const Attempt& attempt, const ScanRecord& record) const;

  Options options_;
  AdaptiveThreshold threshold_;          ///< of constant-velocity and previous-pose predictions
  AdaptiveThreshold odometry_threshold_; ///< of odometry predictions
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> classifier_;
  LabelPreservingReduction reduction_;
  LabelPreservingReduction map_reduction_; ///< LocalMap::median: all points, median-filtered
  Icp icp_;
  std::vector<ScanRecord> records_;
  std::vector<LabelledCloud> labelled_;  ///< full resolution, sensor frame
  std::vector<LabelledCloud::Ptr> reduced_; ///< matching points, sensor frame
  std::vector<Eigen::Isometry3d> registered_steps_; ///< scan i in scan i−1's frame as registered (0: identity)
  std::vector<std::vector<Eigen::Vector3f>> normals_; ///< their orientedNormals, sensor frame (pairwise mode)
  // The metascan, map frame. Without a map voxel size: each scan's matching points and
  // their box. With one: voxel centroids per label, indexed by blocks of kBlockSize.
  struct Chunk
  {
    LabelledCloud::Ptr points;
    std::vector<Eigen::Vector3f> normals; ///< oriented, map frame (empty: none)
    Eigen::AlignedBox3f box;
  };
  struct Voxel
  {
    double x = 0, y = 0, z = 0; ///< sums
    float nx = 0, ny = 0, nz = 0; ///< sum of the points' oriented, weighted normals
    std::uint32_t count = 0, label = 0;
  };
  static constexpr double kBlockSize = 2.0; ///< m
  std::vector<Chunk> chunks_;
  std::vector<Voxel> voxels_;
  std::unordered_map<std::uint64_t, std::uint32_t> voxel_index_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> blocks_;
  Relaxation relaxation_;
  std::vector<Loop> loops_;
};
} // namespace pcl_semantic
