#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/common/detail/takes_part.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/registration/icp_align.h>

#include <pcl/common/transforms.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace pcl_semantic
{
ScanMapper::ScanMapper() { setOptions(Options()); }

Eigen::Isometry3d
ScanMapper::predictPose(const Eigen::Isometry3d* odometry_pose, Prediction& prediction) const
{
  if (records_.empty()) {
    prediction = odometry_pose ? Prediction::Odometry : Prediction::PreviousPose;
    return odometry_pose ? *odometry_pose : Eigen::Isometry3d::Identity();
  }
  const ScanRecord& previous = records_.back();
  if (odometry_pose && previous.has_odometry) {
    prediction = Prediction::Odometry;
    return previous.pose * (previous.odometry_pose.inverse() * *odometry_pose); // odometry increment
  }
  if (records_.size() < 2) {
    prediction = Prediction::PreviousPose;
    return previous.pose;
  }
  prediction = Prediction::ConstantVelocity;
  return constantVelocityPose();
}

Eigen::Isometry3d
ScanMapper::constantVelocityPose() const
{
  // pose_i = pose_{i-1} · (pose_{i-2}⁻¹ · pose_{i-1})
  const Eigen::Isometry3d& previous = records_.back().pose;
  const Eigen::Isometry3d& before = records_[records_.size() - 2].pose;
  return previous * (before.inverse() * previous);
}

const ScanMapper::ScanRecord&
ScanMapper::addScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, const Eigen::Isometry3d& odometry_pose,
                    const std::string& name)
{
  return addScan(scan, &odometry_pose, name);
}

const ScanMapper::ScanRecord&
ScanMapper::addScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, const std::string& name)
{
  return addScan(scan, nullptr, name);
}

const ScanMapper::ScanRecord&
ScanMapper::addScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, const Eigen::Isometry3d* odometry_pose,
                    const std::string& name)
{
  // Predict: where the scan starts from.
  ScanRecord record = startRecord(scan, odometry_pose, name);
  // Label: full resolution, and the matching points.
  LabelledCloud labelled;
  ScanLabeller::Counts counts;
  const LabelledCloud::Ptr reduced = labeller_.label(scan, record.name, labelled, counts);
  record.points = counts.points;
  record.reduced_points = counts.reduced_points;
  record.label_counts = counts.label_counts;
  record.classify_ms = counts.classify_ms;
  record.reduce_ms = counts.reduce_ms;
  record.median_range = ScanLabeller::medianRange(*reduced, record.sensor_origin);
  // Register: scan 0 anchors the map frame.
  if (records_.empty())
    record.pose = record.initial_pose;
  else
    registerScan(reduced, record);
  // Add: pairwise mode keeps the next scan's target and the surfaces it can see; metascan mode
  // adds the scan to the local map.
  std::vector<Eigen::Vector3f> normals;
  if (options_.metascan)
    addToMetascan(reduced, labelled, record);
  if (firstTarget() == Target::PreviousScan)
    normals = visibility_.orientedNormals(*reduced, record.sensor_origin, options_.icp.normals);
  registered_steps_.push_back(records_.empty() ? Eigen::Isometry3d::Identity()
                                               : records_.back().pose.inverse() * record.pose);
  labelled_.push_back(std::move(labelled));
  reduced_.push_back(reduced);
  normals_.push_back(std::move(normals));
  records_.push_back(record);
  return records_.back();
}

ScanMapper::ScanRecord
ScanMapper::startRecord(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, const Eigen::Isometry3d* odometry_pose,
                        const std::string& name) const
{
  ScanRecord record;
  record.index = static_cast<int>(records_.size());
  record.name = name.empty() ? "scan " + std::to_string(record.index) : name;
  record.has_odometry = odometry_pose != nullptr;
  if (odometry_pose)
    record.odometry_pose = *odometry_pose;
  record.initial_pose = predictPose(odometry_pose, record.prediction);
  if (!scan || scan->empty())
    throw InputError(record.name + ": the scan is empty");
  record.sensor_origin = scan->sensor_origin_.head<3>();
  if (!record.sensor_origin.allFinite())
    throw InputError(record.name + ": the scan's sensor origin (VIEWPOINT) is not finite");
  return record;
}

void
ScanMapper::addToMetascan(const LabelledCloud::Ptr& reduced, const LabelledCloud& labelled, const ScanRecord& record)
{
  const LabelledCloud::ConstPtr into = labeller_.mapPoints(reduced, labelled, options_.local_map.median);
  LabelledCloud in_map;
  pcl::transformPointCloud(*into, in_map, record.pose.matrix().cast<float>());
  const Eigen::Matrix3f rotation = record.pose.rotation().cast<float>();
  std::vector<Eigen::Vector3f> normals_in_map =
      visibility_.orientedNormals(*into, record.sensor_origin, options_.icp.normals);
  for (auto& n : normals_in_map)
    n = rotation * n;
  metascan_.add(in_map, normals_in_map);
}
ScanMapper::Attempt
ScanMapper::registerFrom(const LabelledCloud::Ptr& reduced, const ScanRecord& record, const Eigen::Isometry3d& start,
                         const std::vector<DistanceStep>& schedule, int max_iterations, double sigma,
                         const std::string& name, Target against)
{
  Attempt attempt;
  attempt.start = name;
  attempt.first_max_distance = schedule.front().max_distance;
  attempt.max_iterations = max_iterations;
  IcpSettings settings = icpSettings();
  settings.schedule = DistanceSchedule(schedule);
  settings.max_iterations = max_iterations;
  Eigen::Matrix4f guess;
  const LabelledCloud::Ptr target = targetFor(*reduced, record, start, attempt.first_max_distance, against, guess);
  attempt.target_points = target->size();
  Eigen::Matrix4f transform;
  try {
    const Stopwatch registration_start;
    double build_ms = 0.0;
    const PreparedTarget<PointXYZSemantic>& prepared = prepare(target, settings, build_ms);
    attempt.registration = alignToTarget(*reduced, prepared, guess, settings, transform);
    attempt.registration.build_ms = build_ms;
    attempt.registration.time_ms = registration_start.elapsedMs();
  }
  catch (const InputError& e) {
    throw InputError(record.name + ": " + e.what());
  }
  Eigen::Isometry3d result(transform.cast<double>());
  // Re-orthonormalise: float round-off must not accumulate along the sequence.
  result.linear() = Eigen::Quaterniond(result.rotation()).normalized().toRotationMatrix();
  attempt.pose = against == Target::Metascan ? result : records_.back().pose * result;
  const RegistrationResult& r = attempt.registration;
  attempt.close_share = r.source_points ? double(r.close_pairs) / r.source_points : 0.0;
  attempt.doubts = step_check_.doubts(r, record.name);
  const std::string jump = step_check_.poseJump(attempt, start, sigma, record.median_range, record.name);
  if (!jump.empty())
    attempt.doubts.push_back(jump);
  return attempt;
}

IcpSettings
ScanMapper::icpSettings() const
{
  IcpSettings settings = options_.icp;
  // What of its target a scan can see is the mapper's (Visibility): the metascan lies in the
  // map frame and has no one viewpoint for the ICP's own back-face test.
  settings.point_to_plane.reject_back_faces = false;
  return settings;
}

const PreparedTarget<PointXYZSemantic>&
ScanMapper::prepare(const LabelledCloud::Ptr& target, const IcpSettings& settings, double& build_ms)
{
  build_ms = 0.0;
  // prepared_ holds its cloud: a new cloud cannot have the kept one's address.
  if (!prepared_ || prepared_->cloudPtr() != target || !prepared_->fits(settings)) {
    prepared_.reset(); // not kept beside the new one
    prepared_ = std::make_shared<const PreparedTarget<PointXYZSemantic>>(target, settings);
    build_ms = prepared_->buildMs();
  }
  return *prepared_;
}

ScanMapper::LabelledCloud::Ptr
ScanMapper::targetFor(const LabelledCloud& reduced, const ScanRecord& record, const Eigen::Isometry3d& start,
                      double first_max_distance, Target against, Eigen::Matrix4f& guess) const
{
  if (against == Target::Metascan) {
    LabelledCloud::Ptr target = metascan_.target(reduced, start, first_max_distance, visibility_);
    if (target->empty())
      throw InputError(record.name + ": nothing of the metascan lies within the scan's reach at its predicted pose");
    guess = start.matrix().cast<float>();
    return target;
  }
  const Eigen::Isometry3d relative = records_.back().pose.inverse() * start;
  guess = relative.matrix().cast<float>();
  const std::vector<Eigen::Vector3f>& normals = normals_.back();
  if (normals.empty())
    return reduced_.back();
  // The previous scan's surfaces the new sensor can see.
  return visibility_.visiblePart(*reduced_.back(), normals, relative.cast<float>() * record.sensor_origin);
}

std::vector<ScanMapper::Start>
ScanMapper::retryStarts(const ScanRecord& record) const
{
  std::vector<Start> starts{{std::string(predictionName(record.prediction)) + ", wide", record.initial_pose}};
  const ScanRecord& previous = records_.back();
  if (record.prediction != Prediction::PreviousPose)
    starts.push_back({predictionName(Prediction::PreviousPose), previous.pose});
  if (records_.size() >= 2 && record.prediction != Prediction::ConstantVelocity)
    starts.push_back({predictionName(Prediction::ConstantVelocity), constantVelocityPose()});
  return starts;
}

void
ScanMapper::retry(const LabelledCloud::Ptr& reduced, ScanRecord& record)
{
  // Wide: d_max from at least withoutGuess's first (1 m), bounded by the scan's range.
  const double sigma = std::max(record.predicted_sigma, DistanceSchedule::kWithoutGuessFirst / 3);
  const std::vector<DistanceStep> wide =
      schedules_.coarseToFine(sigma, record.median_range, options_.adaptive.final_max_distance);
  const int cap = options_.icp.max_iterations * options_.retry.iteration_factor;
  for (const Start& start : retryStarts(record)) {
    // Every start, not the first trusted one: a wide d_max can also converge trusted to a wrong
    // turn (a carried lidar's step 7: 36° off from constant velocity, right from the previous pose).
    record.attempts.push_back(registerFrom(reduced, record, start.pose, wide, cap, sigma, start.name, firstTarget()));
  }
  // None converged (a wide d_max keeps far pairs that pull to and fro: the lidar walk's scan 4
  // oscillated 7 cm / 1° off from every start): once more from the most consistent of them,
  // with the schedule a good start gets (Options::schedule). See Retry.
  const auto& all = record.attempts;
  if (std::none_of(all.begin(), all.end(), [](const Attempt& a) { return a.registration.converged; })) {
    const Attempt& closest = *std::max_element(all.begin(), all.end(), [](const Attempt& a, const Attempt& b) {
      return a.close_share < b.close_share;
    });
    const Attempt narrow = registerFrom(reduced, record, closest.pose, options_.icp.schedule.steps(), cap,
                                        options_.icp.schedule.maxDistance(0) / 3, closest.start + ", narrow",
                                        firstTarget());
    record.attempts.push_back(narrow);
  }
}

void
ScanMapper::registerScan(const LabelledCloud::Ptr& reduced, ScanRecord& record)
{
  const std::vector<DistanceStep> schedule =
      schedules_.scheduleFor(record.prediction, record.median_range, record.predicted_sigma);
  record.attempts.push_back(registerFrom(reduced, record, record.initial_pose, schedule, options_.icp.max_iterations,
                                         record.predicted_sigma, predictionName(record.prediction), firstTarget()));
  if (options_.retry.enabled && !record.attempts.front().doubts.empty())
    retry(reduced, record);
  const std::size_t tries = record.attempts.size();
  const std::size_t registered = step_check_.kept(record.attempts);
  std::size_t kept = registered;
  std::vector<std::string> notes;
  if (options_.metascan && firstTarget() == Target::PreviousScan)
    kept = registerOnMetascan(reduced, record, schedule, registered, notes);
  prepared_.reset(); // the next scan has another target
  const Attempt& final = record.attempts[kept];
  record.attempts[kept].kept = true;
  record.pose = final.pose;
  record.registration = final.registration;
  record.target_points = final.target_points;
  record.warnings = final.doubts;
  if (tries > 1 && kept == registered) // a metascan pose kept is trusted on its own
    record.warnings.push_back(record.name + ": doubtful from its prediction; retried " + std::to_string(tries - 1) +
                              " time(s), kept '" + record.attempts[registered].start + "'");
  record.warnings.insert(record.warnings.end(), notes.begin(), notes.end());
  // What the prediction missed (KISS-ICP's model deviation), at the scan's typical range;
  // a result still in doubt teaches nothing (a wrong match would inflate σ for good).
  if (final.doubts.empty())
    schedules_.addDeviation(record.prediction, record.initial_pose.inverse() * record.pose, record.median_range);
}

ScanMapper::Target
ScanMapper::firstTarget() const
{
  return options_.metascan && !options_.local_map.pairwise_anchor ? Target::Metascan : Target::PreviousScan;
}

std::size_t
ScanMapper::registerOnMetascan(const LabelledCloud::Ptr& reduced, ScanRecord& record,
                               const std::vector<DistanceStep>& schedule, std::size_t pairwise,
                               std::vector<std::string>& notes)
{
  // The pairwise pose is the anchor: a metascan result is kept only if trusted and within the
  // guess schedule's first d_max of it (at the scan's median range), see LocalMap::pairwise_anchor.
  const Eigen::Isometry3d anchor = record.attempts[pairwise].pose;
  const double reach = options_.icp.schedule.maxDistance(0);
  auto check = [&](Attempt& attempt, const std::string& what) {
    const double moved = AdaptiveThreshold::modelError(anchor.inverse() * attempt.pose, record.median_range);
    if (attempt.doubts.empty() && moved > reach)
      attempt.doubts.push_back(record.name + ": " + what + " is " + StepCheck::fixed(moved, 2) +
                               " m (at its median range) from the pairwise pose, beyond " +
                               StepCheck::fixed(reach, 2) + " m");
    record.attempts.push_back(attempt);
    return attempt.doubts.empty();
  };
  // First as the paper's metascan: the prediction registered against it.
  Attempt direct = registerFrom(reduced, record, record.initial_pose, schedule, options_.icp.max_iterations,
                                record.predicted_sigma, "metascan from the prediction", Target::Metascan);
  if (check(direct, "the metascan's pose"))
    return record.attempts.size() - 1;
  // Else refined from the pairwise pose, with the guess schedule and a retry's cap (point to
  // point creeps along a corridor).
  Attempt refined = registerFrom(reduced, record, anchor, options_.icp.schedule.steps(),
                                 options_.icp.max_iterations * options_.retry.iteration_factor, reach / 3,
                                 "metascan from the pairwise pose", Target::Metascan);
  if (check(refined, "the refined pose"))
    return record.attempts.size() - 1;
  notes.push_back(record.name + ": the metascan's poses not kept, the pairwise pose stays (" +
                  direct.doubts.front() + "; " + record.attempts.back().doubts.front() + ")");
  return pairwise;
}

SequenceRelaxation::Scans
ScanMapper::registeredScans() const
{
  SequenceRelaxation::Scans scans;
  for (const ScanRecord& r : records_) {
    scans.poses.push_back(r.pose);
    scans.names.push_back(r.name);
    scans.median_ranges.push_back(r.median_range);
  }
  scans.reduced = &reduced_;
  scans.registered_steps = &registered_steps_;
  return scans;
}

double
ScanMapper::finish()
{
  SequenceRelaxation::Options relax;
  relax.loop_closure = options_.loop_closure;
  relax.global_relaxation = options_.global_relaxation;
  relax.relaxation_iterations = options_.relaxation_iterations;
  relax.pair_distance = options_.relaxation_pair_distance;
  relax.min_pairs = options_.min_pairs;
  relax.loop_max_iterations = options_.icp.max_iterations * options_.retry.iteration_factor;
  relax.final_max_distance = options_.adaptive.final_max_distance;
  std::vector<Eigen::Isometry3d> relaxed;
  if (!relaxation_.relax(registeredScans(), relax, icpSettings(), schedules_, step_check_, relaxed))
    return 0.0;
  return proposePoses(relaxed) ? relaxation_.getRelaxation().moved : 0.0;
}

bool
ScanMapper::proposePoses(const std::vector<Eigen::Isometry3d>& poses)
{
  if (!relaxation_.propose(registeredScans(), poses))
    return false;
  for (std::size_t i = 0; i < records_.size(); ++i)
    records_[i].pose = poses[i];
  return true;
}

ScanMapper::Consistency
ScanMapper::consistency(const std::vector<Eigen::Isometry3d>& poses, double distance) const
{
  return relaxation_.consistency(registeredScans(), poses, distance);
}

std::vector<Eigen::Isometry3d>
ScanMapper::getPoses() const
{
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& r : records_)
    poses.push_back(r.pose);
  return poses;
}

ScanMapper::LabelledCloud::Ptr
ScanMapper::buildMap() const
{
  LabelledCloud::Ptr map(new LabelledCloud);
  for (std::size_t i = 0; i < labelled_.size(); ++i) {
    LabelledCloud valid;
    valid.reserve(labelled_[i].size());
    for (const auto& p : labelled_[i])
      if (takesPart(p, p.label, false))
        valid.push_back(p); // the robot's own body is not part of the map
    LabelledCloud moved;
    pcl::transformPointCloud(valid, moved, records_[i].pose.matrix().cast<float>());
    *map += moved;
  }
  map->width = static_cast<std::uint32_t>(map->size());
  map->height = 1;
  map->is_dense = true;
  return map;
}

double
ScanMapper::getTotalRegistrationMs() const
{
  double total = 0;
  for (const auto& r : records_)
    total += r.registration.time_ms;
  return total;
}

int
ScanMapper::getTotalIterations() const
{
  int total = 0;
  for (const auto& r : records_)
    total += r.registration.iterations;
  return total;
}
} // namespace pcl_semantic
