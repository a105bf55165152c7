#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/filters/elevation_offset.h>
#include <pcl_semantic/mapping/global_relaxation.h>
#include <pcl_semantic/mapping/map_quality.h>
#include <pcl_semantic/mapping/pose_graph.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/registration/back_face.h>
#include <pcl_semantic/registration/label_aware_normals.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/registration/same_label_pairing.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <unordered_map>
#include <utility>

namespace pcl_semantic
{
namespace
{

/// Median distance of the finite points from the sensor (m): the lever of a rotation error.
double
medianRange(const pcl::PointCloud<PointXYZSemantic>& cloud, const Eigen::Vector3f& sensor)
{
  std::vector<double> ranges;
  ranges.reserve(cloud.size());
  for (const auto& p : cloud)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      ranges.push_back((p.getVector3fMap() - sensor).norm());
  return median(std::move(ranges)); // 0 for no points
}

std::string
fixed(double v, int digits)
{
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}
} // namespace

ScanMapper::ScanMapper() { setOptions(Options()); }

ScanMapper::Options
ScanMapper::Options::paper(bool forest)
{
  Options options;
  options.semantic = forest;
  options.search_mode = Icp::SearchMode::Approximate;
  options.exact_refinement = false;
  options.acceleration = false;
  options.source_subset = false;
  options.advance_on_convergence = false;
  const auto schedule = paperDistanceSchedule();
  options.schedule.assign(schedule.begin(), schedule.end());
  options.metric = ErrorMetric::PointToPoint;
  options.adaptive.enabled = false; // the paper's schedule for every scan, predicted or not
  options.retry.enabled = false;    // one registration per scan, as the paper's
  options.loop_closure.enabled = false; // the paper's mapping has no loop search
  options.adaptive.final_max_distance = DistanceSchedule::kWithoutGuessFinal;
  options.local_map.crop = false;     // the paper's metascan: all of it, every point
  options.local_map.voxel_size = 0.0;
  options.local_map.median = false;           // the matching points
  options.visibility.cull_back_faces = false; // every target point
  return options;
}

const char*
ScanMapper::predictionName(Prediction prediction)
{
  switch (prediction) {
  case Prediction::Odometry:
    return "odometry";
  case Prediction::ConstantVelocity:
    return "constant velocity";
  case Prediction::PreviousPose:
    return "previous pose";
  }
  return "?";
}

void
ScanMapper::setOptions(const Options& options)
{
  if (options.voxel_size < 0 || !std::isfinite(options.voxel_size))
    throw InputError("ScanMapper: the reduction voxel size must be >= 0");
  if (options.max_iterations < 1)
    throw InputError("ScanMapper: max_iterations must be >= 1");
  if (!(options.local_map.margin >= 0) || !std::isfinite(options.local_map.margin))
    throw InputError("ScanMapper: the local map margin must be >= 0");
  if (!(options.local_map.voxel_size >= 0) || !std::isfinite(options.local_map.voxel_size) ||
      (options.local_map.voxel_size > 0 && options.local_map.voxel_size < 1e-3))
    throw InputError("ScanMapper: the metascan voxel size must be 0 or >= 0.001 m");
  if (!records_.empty() && options.local_map.voxel_size != options_.local_map.voxel_size)
    throw InputError("ScanMapper: the metascan voxel size cannot change once scans are mapped");
  if (!(options.visibility.tolerance >= 0) || !std::isfinite(options.visibility.tolerance))
    throw InputError("ScanMapper: the visibility tolerance must be >= 0");
  if (!records_.empty() && options.visibility.cull_back_faces && !options_.visibility.cull_back_faces)
    throw InputError("ScanMapper: back-face culling cannot be switched on once scans are mapped");
  if (options.adaptive.enabled) {
    // Validates the adaptive settings now, not at the first scan without odometry.
    DistanceSchedule::coarseToFine(3 * options.adaptive.initial_sigma, options.adaptive.final_max_distance,
                                   options.adaptive.iterations_per_step);
  }
  if (!(options.adaptive.max_share_of_range >= 0) || !std::isfinite(options.adaptive.max_share_of_range))
    throw InputError("ScanMapper: the adaptive d_max's share of the range must be >= 0 (0: unbounded)");
  if (options.retry.iteration_factor < 1 || !(options.retry.jump_factor > 0) ||
      !(options.retry.margin >= 0) || !std::isfinite(options.retry.margin))
    throw InputError("ScanMapper: the retry iteration factor must be >= 1, the jump factor > 0 and the margin "
                     ">= 0");
  if (options.schedule.empty())
    throw InputError("ScanMapper: the d_max schedule is empty");
  // New options start the learnt prediction errors afresh from their priors; odometry's prior
  // is what its schedule's first d_max assumes (3σ).
  threshold_ = AdaptiveThreshold(options.adaptive.initial_sigma, options.adaptive.min_motion);
  odometry_threshold_ = AdaptiveThreshold(options.schedule.front().max_distance / 3, options.adaptive.min_motion);
  options_ = options;
  icp_.setSemantic(options.semantic);
  icp_.setSearchMode(options.search_mode);
  icp_.setExactRefinement(options.exact_refinement);
  icp_.setAcceleration(options.acceleration);
  icp_.setSourceSubset(options.source_subset ? SourceSubset() : SourceSubset{1, 1.0});
  icp_.setAdvanceOnConvergence(options.advance_on_convergence);
  icp_.setMaximumIterations(options.max_iterations);
  icp_.setErrorMetric(options.metric); // before the schedule, which it may validate
  // What of its target a scan can see is the mapper's (Visibility): the metascan lies in the
  // map frame and has no one viewpoint for the ICP's own back-face test.
  auto plane = icp_.getPointToPlaneOptions();
  plane.reject_back_faces = false;
  icp_.setPointToPlaneOptions(plane);
  icp_.setMaxDistanceSchedule(options.schedule);
  reduction_.setVoxelSize(options.voxel_size);
  // Without a voxel size the paper's "all points" rows: no median either, just usable points.
  reduction_.setMedianFilter(options.voxel_size > 0 || options.median_all_points);
  map_reduction_.setVoxelSize(0.0);
  map_reduction_.setMedianFilter(true);
}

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

std::vector<DistanceStep>
ScanMapper::adaptiveSchedule(double sigma, double median_range, double final_max_distance) const
{
  const AdaptiveDistance& adaptive = options_.adaptive;
  double first = 3 * sigma;
  if (adaptive.max_share_of_range > 0 && median_range > 0)
    first = std::min(first, adaptive.max_share_of_range * median_range); // what the scan supports
  return DistanceSchedule::coarseToFine(first, final_max_distance, adaptive.iterations_per_step).steps();
}

std::vector<ScanMapper::Icp::DistanceStep>
ScanMapper::scheduleFor(Prediction prediction, double median_range, double& sigma) const
{
  sigma = 0.0;
  if (!options_.adaptive.enabled)
    return options_.schedule;
  if (prediction == Prediction::Odometry) {
    const double odometry_sigma = odometry_threshold_.sigma();
    // Odometry within twice what its schedule assumes keeps it, and within 0.6 m whatever the
    // metric: a wider d_max let the simulated corridor, which repeats along its axis, slide
    // (13 cm at 0.38 m with the plane metric; the paper's 0.15 m schedule 4.6 -> 7.0 cm at 0.32 m).
    const double keep_within = 2 * std::max(options_.schedule.front().max_distance, DistanceSchedule::kPlaneGuessFirst);
    if (!options_.adaptive.odometry || 3 * odometry_sigma <= keep_within)
      return options_.schedule;
    sigma = odometry_sigma;
    // Down to the schedule's own last d_max (the metric's), not the adaptive one's.
    return adaptiveSchedule(sigma, median_range, options_.schedule.back().max_distance);
  }
  sigma = threshold_.sigma();
  return adaptiveSchedule(sigma, median_range, options_.adaptive.final_max_distance);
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

  pcl::PointCloud<pcl::PointXYZ>::ConstPtr input = scan;
  if (options_.elevation_offset != 0.0) { // the scanner's floor cone out, before the labels see it
    pcl::PointCloud<pcl::PointXYZ>::Ptr corrected(new pcl::PointCloud<pcl::PointXYZ>);
    ElevationOffset::apply(*scan, options_.elevation_offset, *corrected);
    input = corrected;
  }
  LabelledCloud labelled;
  const LabelledCloud::Ptr reduced = classifyAndReduce(input, labelled, record);
  record.median_range = medianRange(*reduced, record.sensor_origin);
  if (records_.empty())
    record.pose = record.initial_pose; // scan 0 anchors the map frame
  else
    registerScan(reduced, record);
  // Pairwise mode: the next scan's target and the surfaces it can see.
  std::vector<Eigen::Vector3f> normals =
      options_.metascan ? std::vector<Eigen::Vector3f>() : orientedNormals(*reduced, record.sensor_origin);
  if (options_.metascan) {
    LabelledCloud::ConstPtr into = reduced;
    if (options_.local_map.median && !reduction_.getMedianFilter()) { // raw points matched: a filtered map
      LabelledCloud::Ptr filtered(new LabelledCloud);
      map_reduction_.reduce(labelled, *filtered);
      into = filtered;
    }
    LabelledCloud in_map;
    pcl::transformPointCloud(*into, in_map, record.pose.matrix().cast<float>());
    const Eigen::Matrix3f rotation = record.pose.rotation().cast<float>();
    std::vector<Eigen::Vector3f> normals_in_map = orientedNormals(*into, record.sensor_origin);
    for (auto& n : normals_in_map)
      n = rotation * n;
    addToMetascan(in_map, normals_in_map);
  }
  registered_steps_.push_back(records_.empty() ? Eigen::Isometry3d::Identity()
                                               : records_.back().pose.inverse() * record.pose);
  labelled_.push_back(std::move(labelled));
  reduced_.push_back(reduced);
  normals_.push_back(std::move(normals));
  records_.push_back(record);
  return records_.back();
}

ScanMapper::LabelledCloud::Ptr
ScanMapper::classifyAndReduce(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, LabelledCloud& labelled,
                              ScanRecord& record)
{
  Stopwatch stopwatch;
  classifier_.setInputCloud(scan);
  try {
    classifier_.filter(labelled);
  }
  catch (const InputError& e) {
    throw InputError(record.name + ": " + e.what());
  }
  record.classify_ms = stopwatch.elapsedMs();
  record.label_counts = classifier_.getLabelCounts();
  for (const auto& p : labelled)
    record.points += std::isfinite(p.x) ? 1 : 0;
  if (record.points == 0)
    throw InputError(record.name + ": the scan has no valid (finite) points");

  stopwatch.restart();
  LabelledCloud::Ptr reduced(new LabelledCloud);
  reduction_.reduce(labelled, *reduced);
  record.reduce_ms = stopwatch.elapsedMs();
  record.reduced_points = reduced->size();
  return reduced;
}

ScanMapper::Attempt
ScanMapper::registerFrom(const LabelledCloud::Ptr& reduced, const ScanRecord& record, const Eigen::Isometry3d& start,
                         const std::vector<DistanceStep>& schedule, int max_iterations, double sigma,
                         const std::string& name)
{
  const ScanRecord& previous = records_.back();
  Attempt attempt;
  attempt.start = name;
  attempt.first_max_distance = schedule.front().max_distance;
  attempt.max_iterations = max_iterations;
  icp_.setMaxDistanceSchedule(schedule);
  icp_.setMaximumIterations(max_iterations);
  icp_.setInputSource(reduced);
  Eigen::Matrix4f guess;
  if (options_.metascan) {
    const LabelledCloud::Ptr target = metascanTarget(*reduced, start, attempt.first_max_distance);
    if (target->empty())
      throw InputError(record.name + ": nothing of the metascan lies within the scan's reach at its predicted pose");
    attempt.target_points = target->size();
    icp_.setInputTarget(target);
    guess = start.matrix().cast<float>();
  }
  else {
    const Eigen::Isometry3d relative = previous.pose.inverse() * start;
    LabelledCloud::Ptr target = reduced_.back();
    const std::vector<Eigen::Vector3f>& normals = normals_.back();
    if (!normals.empty()) { // the previous scan's surfaces the new sensor can see
      const Eigen::Vector3f sensor = relative.cast<float>() * record.sensor_origin;
      target.reset(new LabelledCloud);
      target->reserve(reduced_.back()->size());
      for (std::size_t i = 0; i < reduced_.back()->size(); ++i) {
        const PointXYZSemantic& p = (*reduced_.back())[i];
        if (visible(p.getVector3fMap(), normals[i], sensor))
          target->push_back(p);
      }
      target->width = static_cast<std::uint32_t>(target->size());
      target->height = 1;
      target->is_dense = reduced_.back()->is_dense;
    }
    attempt.target_points = target->size();
    icp_.setInputTarget(target);
    guess = relative.matrix().cast<float>();
  }
  LabelledCloud aligned;
  try {
    icp_.align(aligned, guess);
  }
  catch (const InputError& e) {
    throw InputError(record.name + ": " + e.what());
  }
  attempt.registration = icp_.getResult();
  Eigen::Isometry3d result(icp_.getFinalTransformation().cast<double>());
  // Re-orthonormalise: float round-off must not accumulate along the sequence.
  result.linear() = Eigen::Quaterniond(result.rotation()).normalized().toRotationMatrix();
  attempt.pose = options_.metascan ? result : previous.pose * result;
  const RegistrationResult& r = attempt.registration;
  attempt.close_share = r.source_points ? double(r.close_pairs) / r.source_points : 0.0;
  attempt.doubts = checkMatch(attempt, record);
  // A pose jump, judged from this attempt's own start: the ICP moved the scan further than
  // twice what its start was expected to be off (3σ, or the schedule's first d_max where no σ
  // applies). Not the first d_max itself: a turn moves the far points beyond it while the
  // near ones pair.
  const double plausible = std::max(attempt.first_max_distance, 3 * sigma);
  const double moved = AdaptiveThreshold::modelError(start.inverse() * attempt.pose, record.median_range);
  if (moved > options_.retry.jump_factor * plausible)
    attempt.doubts.push_back(record.name + ": pose jump: the registration moved the scan " + fixed(moved, 2) +
                             " m (at its median range) from its start, over " + fixed(options_.retry.jump_factor, 0) +
                             "x the " + fixed(plausible, 2) + " m its start was expected to be off");
  return attempt;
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
ScanMapper::registerScan(const LabelledCloud::Ptr& reduced, ScanRecord& record)
{
  const std::vector<DistanceStep> schedule = scheduleFor(record.prediction, record.median_range, record.predicted_sigma);
  record.attempts.push_back(registerFrom(reduced, record, record.initial_pose, schedule, options_.max_iterations,
                                         record.predicted_sigma, predictionName(record.prediction)));
  if (options_.retry.enabled && !record.attempts.front().doubts.empty()) {
    // Wide: d_max from at least withoutGuess's first (1 m), bounded by the scan's range.
    const double sigma = std::max(record.predicted_sigma, DistanceSchedule::kWithoutGuessFirst / 3);
    const std::vector<DistanceStep> wide =
        adaptiveSchedule(sigma, record.median_range, options_.adaptive.final_max_distance);
    const int cap = options_.max_iterations * options_.retry.iteration_factor;
    for (const Start& start : retryStarts(record)) {
      // Every start, not the first trusted one: a wide d_max can also converge trusted to a wrong
      // turn (a carried lidar's step 7: 36° off from constant velocity, right from the previous pose).
      record.attempts.push_back(registerFrom(reduced, record, start.pose, wide, cap, sigma, start.name));
    }
    // None converged (a wide d_max keeps far pairs that pull to and fro: the lidar walk's scan 4
    // oscillated 7 cm / 1° off from every start): once more from the most consistent of them,
    // with the schedule a good start gets (Options::schedule). See Retry.
    bool converged = false;
    std::size_t closest = 0;
    for (std::size_t i = 0; i < record.attempts.size(); ++i) {
      converged = converged || record.attempts[i].registration.converged;
      if (record.attempts[i].close_share > record.attempts[closest].close_share)
        closest = i;
    }
    if (!converged) {
      const Eigen::Isometry3d from = record.attempts[closest].pose;
      record.attempts.push_back(registerFrom(reduced, record, from, options_.schedule, cap,
                                             options_.schedule.front().max_distance / 3,
                                             record.attempts[closest].start + ", narrow"));
    }
  }
  // Keep the most consistent: the largest share within 5 cm, trusted before doubtful at equal
  // shares. Not trusted first: in the simulated corridor, which repeats along its axis, a wide
  // retry can converge after sliding along it. So a retry must beat the first try by
  // Retry::margin: shares a point in a thousand higher were such slides there.
  const auto score = [&](std::size_t i) {
    return record.attempts[i].close_share + (i == 0 ? options_.retry.margin : 0.0);
  };
  std::size_t best = 0;
  for (std::size_t i = 1; i < record.attempts.size(); ++i) {
    const bool trusted_tie = score(i) == score(best) && record.attempts[i].doubts.empty();
    if (score(i) > score(best) || trusted_tie)
      best = i;
  }
  Attempt& kept = record.attempts[best];
  kept.kept = true;
  record.pose = kept.pose;
  record.registration = kept.registration;
  record.target_points = kept.target_points;
  record.warnings = kept.doubts;
  if (record.attempts.size() > 1)
    record.warnings.push_back(record.name + ": doubtful from its prediction; retried " +
                              std::to_string(record.attempts.size() - 1) + " time(s), kept '" + kept.start + "'");
  // What the prediction missed (KISS-ICP's model deviation), at the scan's typical range;
  // a result still in doubt teaches nothing (a wrong match would inflate σ for good).
  if (kept.doubts.empty()) {
    AdaptiveThreshold& threshold = record.prediction == Prediction::Odometry ? odometry_threshold_ : threshold_;
    threshold.addDeviation(record.initial_pose.inverse() * record.pose, record.median_range);
  }
}

namespace
{
std::int64_t
cell(float v, double size)
{
  return static_cast<std::int64_t>(std::floor(v / size));
}

/// Three cells of 21 bits (two's complement, wrapped) and 1 spare bit; `label` (4 bits) in
/// the top: unique within ±2^20 cells of the origin (±52 km at 5 cm).
std::uint64_t
packKey(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t label = 0)
{
  constexpr std::uint64_t mask = (std::uint64_t(1) << 20) - 1;
  return (std::uint64_t(x) & mask) | ((std::uint64_t(y) & mask) << 20) | ((std::uint64_t(z) & mask) << 40) |
         (std::uint64_t(label & 0xF) << 60);
}
} // namespace

std::vector<Eigen::Vector3f>
ScanMapper::orientedNormals(const LabelledCloud& reduced, const Eigen::Vector3f& sensor) const
{
  std::vector<Eigen::Vector3f> oriented;
  if (!options_.visibility.cull_back_faces)
    return oriented;
  LabelAwareNormals<PointXYZSemantic> estimator(icp_.getNormalOptions()); // the ICP's surfaces
  const std::vector<SurfaceNormal> normals = estimator.compute(reduced);
  oriented.assign(reduced.size(), Eigen::Vector3f::Zero());
  for (std::size_t i = 0; i < reduced.size(); ++i) {
    const Eigen::Vector3f p = reduced[i].getVector3fMap();
    if (!(normals[i].weight > 0) || !p.allFinite())
      continue;
    // The side the sensor saw faces it.
    const Eigen::Vector3f n =
        normals[i].normal.dot(p - sensor) > 0 ? Eigen::Vector3f(-normals[i].normal) : normals[i].normal;
    oriented[i] = normals[i].weight * n;
  }
  return oriented;
}

bool
ScanMapper::visible(const Eigen::Vector3f& point, const Eigen::Vector3f& normal, const Eigen::Vector3f& sensor) const
{
  const float length = normal.norm();
  if (!options_.visibility.cull_back_faces || !(length > 0))
    return true;
  const Eigen::Vector3f towards_seen_from = normal / length; // turned towards the sensor that saw it
  return seesSameFace<float>(point, towards_seen_from, point + towards_seen_from, sensor,
                             static_cast<float>(options_.visibility.tolerance));
}

void
ScanMapper::addToMetascan(const LabelledCloud& in_map, const std::vector<Eigen::Vector3f>& normals)
{
  const double voxel = options_.local_map.voxel_size;
  const bool with_normals = normals.size() == in_map.size();
  if (voxel <= 0) {
    Chunk chunk;
    chunk.points.reset(new LabelledCloud);
    chunk.points->reserve(in_map.size());
    for (std::size_t i = 0; i < in_map.size(); ++i) {
      const auto& p = in_map[i];
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
        chunk.points->push_back(p);
        if (with_normals)
          chunk.normals.push_back(normals[i]);
        chunk.box.extend(p.getVector3fMap());
      }
    }
    if (!chunk.points->empty())
      chunks_.push_back(std::move(chunk));
    return;
  }
  for (std::size_t i = 0; i < in_map.size(); ++i) {
    const auto& p = in_map[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    const std::uint64_t key = packKey(cell(p.x, voxel), cell(p.y, voxel), cell(p.z, voxel), p.label);
    auto [it, inserted] = voxel_index_.try_emplace(key, static_cast<std::uint32_t>(voxels_.size()));
    if (inserted) {
      voxels_.emplace_back();
      voxels_.back().label = p.label;
      blocks_[packKey(cell(p.x, kBlockSize), cell(p.y, kBlockSize), cell(p.z, kBlockSize))].push_back(it->second);
    }
    Voxel& v = voxels_[it->second];
    v.x += p.x;
    v.y += p.y;
    v.z += p.z;
    if (with_normals) {
      v.nx += normals[i].x();
      v.ny += normals[i].y();
      v.nz += normals[i].z();
    }
    ++v.count;
  }
}

ScanMapper::LabelledCloud::Ptr
ScanMapper::metascanTarget(const LabelledCloud& reduced, const Eigen::Isometry3d& pose,
                           double first_max_distance) const
{
  const LocalMap& local = options_.local_map;
  Eigen::AlignedBox3f box; // empty: contains nothing
  if (local.crop) {
    const Eigen::Affine3f to_map(pose.matrix().cast<float>());
    for (const auto& p : reduced)
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
        box.extend(to_map * p.getVector3fMap());
    const float grow = static_cast<float>(first_max_distance + local.margin);
    if (!box.isEmpty()) {
      box.min().array() -= grow;
      box.max().array() += grow;
    }
  }
  const auto inside = [&](const Eigen::Vector3f& p) { return !local.crop || box.contains(p); };
  const Eigen::Vector3f sensor = pose.translation().cast<float>();
  LabelledCloud::Ptr target(new LabelledCloud);
  if (local.voxel_size <= 0) {
    for (const auto& chunk : chunks_) {
      if (local.crop && !box.intersects(chunk.box))
        continue;
      const bool with_normals = chunk.normals.size() == chunk.points->size();
      for (std::size_t i = 0; i < chunk.points->size(); ++i) {
        const auto& p = (*chunk.points)[i];
        if (inside(p.getVector3fMap()) && (!with_normals || visible(p.getVector3fMap(), chunk.normals[i], sensor)))
          target->push_back(p);
      }
    }
  }
  else {
    const auto add = [&](std::uint32_t index) {
      const Voxel& v = voxels_[index];
      const Eigen::Vector3f c(float(v.x / v.count), float(v.y / v.count), float(v.z / v.count));
      if (inside(c) && visible(c, Eigen::Vector3f(v.nx, v.ny, v.nz), sensor))
        target->push_back(PointXYZSemantic(c.x(), c.y(), c.z(), v.label));
    };
    if (!local.crop)
      for (std::uint32_t i = 0; i < voxels_.size(); ++i)
        add(i);
    else if (!box.isEmpty()) {
      // The blocks the box touches (a centroid lies in its voxel's block).
      // Widened by a voxel: a voxel's block is its first point's, within a voxel of the centroid.
      const Eigen::Vector3f lo = box.min().array() - float(local.voxel_size);
      const Eigen::Vector3f hi = box.max().array() + float(local.voxel_size);
      for (std::int64_t bx = cell(lo.x(), kBlockSize); bx <= cell(hi.x(), kBlockSize); ++bx)
        for (std::int64_t by = cell(lo.y(), kBlockSize); by <= cell(hi.y(), kBlockSize); ++by)
          for (std::int64_t bz = cell(lo.z(), kBlockSize); bz <= cell(hi.z(), kBlockSize); ++bz) {
            const auto block = blocks_.find(packKey(bx, by, bz));
            if (block != blocks_.end())
              for (const std::uint32_t index : block->second)
                add(index);
          }
    }
  }
  target->width = static_cast<std::uint32_t>(target->size());
  target->height = 1;
  target->is_dense = true;
  return target;
}

std::vector<std::string>
ScanMapper::checkMatch(const Attempt& attempt, const ScanRecord& record) const
{
  std::vector<std::string> doubts;
  const RegistrationResult& r = attempt.registration;
  const double overlap = r.source_points ? double(r.pairs) / r.source_points : 0.0;
  if (!r.converged)
    doubts.push_back(record.name + ": registration did not converge (" + r.stop_reason + ")");
  if (r.pairs < options_.min_pairs)
    doubts.push_back(record.name + ": only " + std::to_string(r.pairs) + " point pairs");
  // The pairs within 5 cm: comparable whatever the final d_max (0.25 m for the plane metric
  // takes in pairs up to 25 cm apart, whose RMS is larger for a good match).
  if (r.close_rms > options_.max_rms)
    doubts.push_back(record.name + ": large residual, RMS " + fixed(r.close_rms * 100, 1) + " cm (pairs within 5 cm)");
  if (overlap < options_.min_overlap)
    doubts.push_back(record.name + ": overlap too small (" + fixed(overlap * 100, 0) + " % of the points paired)");
  return doubts;
}

ScanMapper::Loop
ScanMapper::registerLoop(const LoopClosure::Candidate& candidate)
{
  const ScanRecord& older = records_[candidate.older];
  const ScanRecord& newer = records_[candidate.newer];
  Loop loop;
  loop.candidate = candidate;
  const Eigen::Isometry3d start = older.pose.inverse() * newer.pose;
  // Off by up to the search radius: its 3σ, bounded by the range, halved to the final d_max.
  const std::vector<DistanceStep> schedule =
      adaptiveSchedule(candidate.radius / 3, newer.median_range, options_.adaptive.final_max_distance);
  loop.first_max_distance = schedule.front().max_distance;
  icp_.setMaxDistanceSchedule(schedule);
  icp_.setMaximumIterations(options_.max_iterations * options_.retry.iteration_factor);
  icp_.setInputSource(reduced_[candidate.newer]);
  icp_.setInputTarget(reduced_[candidate.older]);
  LabelledCloud aligned;
  icp_.align(aligned, start.matrix().cast<float>());
  loop.registration = icp_.getResult();
  Eigen::Isometry3d result(icp_.getFinalTransformation().cast<double>());
  result.linear() = Eigen::Quaterniond(result.rotation()).normalized().toRotationMatrix();
  loop.newer_in_older = result;
  loop.correction = AdaptiveThreshold::modelError(start.inverse() * result, newer.median_range);
  loop.open = loop.correction > kLoopOpen;
  const RegistrationResult& r = loop.registration;
  loop.close_share = r.source_points ? double(r.close_pairs) / r.source_points : 0.0;
  // Trusted as a step is (checkMatch: converged, enough pairs, small residual, overlap), and
  // moved no further than the drift the search allowed: beyond it, it found another place.
  // Not by its share within 5 cm: two views of a place from metres apart share few points
  // that close (Hannover1's loop, 7 m: 2-3 % against the steps' 21 %), right as the match is.
  Attempt as_step;
  as_step.registration = r;
  for (const std::string& doubt : checkMatch(as_step, newer))
    loop.doubts.push_back("loop to " + older.name + ": " + doubt);
  if (loop.correction > candidate.radius)
    loop.doubts.push_back("loop to " + older.name + ": " + newer.name + " moved " + fixed(loop.correction, 2) +
                          " m (at its median range), beyond the " + fixed(candidate.radius, 2) + " m searched");
  return loop;
}

double
ScanMapper::finish()
{
  relaxation_ = Relaxation();
  loops_.clear();
  const std::vector<Eigen::Isometry3d> registered = getPoses();
  if (records_.size() < 3)
    return 0.0;
  // Loops: each candidate registered; the accepted ones and the registered steps make a pose
  // graph, each edge weighed at the scans' median range.
  std::vector<PoseGraph::Edge> graph;
  for (std::size_t i = 1; i < records_.size(); ++i)
    graph.push_back({i - 1, i, registered[i - 1].inverse() * registered[i],
                     std::max(0.5 * (records_[i - 1].median_range + records_[i].median_range), 1.0)});
  for (const LoopClosure::Candidate& candidate : LoopClosure::find(registered, options_.loop_closure)) {
    loops_.push_back(registerLoop(candidate));
    if (loops_.back().closes()) {
      graph.push_back({candidate.older, candidate.newer, loops_.back().newer_in_older,
                       std::max(0.5 * (records_[candidate.older].median_range + records_[candidate.newer].median_range), 1.0)});
      ++relaxation_.loop_edges;
    }
  }
  if (!options_.global_relaxation && relaxation_.loop_edges == 0)
    return 0.0;
  std::vector<Eigen::Isometry3d> relaxed = registered;
  if (relaxation_.loop_edges > 0)
    relaxed = PoseGraph::relax(registered, graph);
  if (options_.global_relaxation) { // LUM on the scans' own pairs, from where the loops put them
    GlobalRelaxation::Options relax;
    relax.iterations = options_.relaxation_iterations;
    relax.pair_distance = options_.relaxation_pair_distance;
    relax.min_pairs = options_.min_pairs;
    const auto edges = GlobalRelaxation::neighbourEdges(
        relaxed, static_cast<std::size_t>(std::max(1, options_.loop_closure.min_scans_apart)));
    relaxed = GlobalRelaxation::relax(reduced_, relaxed, edges, relax, &relaxation_.edges);
  }
  double moved = 0.0;
  for (std::size_t i = 1; i < records_.size(); ++i)
    moved += (relaxed[i].translation() - registered[i].translation()).norm();
  moved /= (records_.size() - 1);
  relaxation_.moved = moved;
  relaxation_.ran = true;
  return proposePoses(relaxed) ? moved : 0.0;
}

bool
ScanMapper::proposePoses(const std::vector<Eigen::Isometry3d>& relaxed)
{
  const Consistency before = consistency(getPoses());
  const Consistency after = consistency(relaxed);
  relaxation_.share_before = before.share;
  relaxation_.rms_before = before.rms;
  relaxation_.share_after = after.share;
  relaxation_.rms_after = after.rms;
  relaxation_.retained_before = before.retained;
  relaxation_.retained_after = after.retained;
  // Not worse: at least as much of each edge's own overlap retained on average (to a
  // thousandth: round-off and noise), and no larger RMS where it is the same.
  const double tolerance = 1e-3;
  relaxation_.kept = after.retained > before.retained + tolerance ||
                     (after.retained >= before.retained - tolerance && after.rms <= before.rms);
  if (relaxation_.kept)
    for (std::size_t i = 0; i < records_.size(); ++i)
      records_[i].pose = relaxed[i];
  return relaxation_.kept;
}

ScanMapper::Consistency
ScanMapper::consistency(const std::vector<Eigen::Isometry3d>& poses, double distance) const
{
  if (poses.size() != records_.size())
    throw InputError("ScanMapper::consistency: one pose per scan expected");
  // The edges at `poses`, and where each one's own registration put it.
  struct Edge
  {
    std::size_t older, newer;
    Eigen::Isometry3d at_poses, registered;
  };
  std::vector<Edge> edges;
  for (std::size_t i = 1; i < records_.size(); ++i)
    edges.push_back({i - 1, i, poses[i - 1].inverse() * poses[i], registered_steps_[i]});
  for (const Loop& loop : loops_)
    if (loop.closes()) {
      const std::size_t older = loop.candidate.older, newer = loop.candidate.newer;
      edges.push_back({older, newer, poses[older].inverse() * poses[newer], loop.newer_in_older});
    }
  // The map-quality yardstick (measureOverlap, as measureConsecutiveOverlaps) on the matching
  // points: one forest per target scan, artefacts excluded.
  std::unordered_map<std::size_t, std::unique_ptr<KdTreeForest<PointXYZSemantic>>> forests;
  std::size_t points = 0, within = 0, compared = 0;
  double sum_sq = 0.0, retained = 0.0;
  for (const Edge& e : edges) {
    auto& forest = forests[e.older];
    if (!forest) {
      forest.reset(new KdTreeForest<PointXYZSemantic>());
      forest->setExcludedLabels({static_cast<std::uint32_t>(SemanticLabel::Artefact)});
      forest->setInputCloud(reduced_[e.older]);
    }
    const PairOverlap now = measureOverlap(*forest, *reduced_[e.newer], e.at_poses.matrix().cast<float>(), distance);
    points += now.points;
    within += now.within;
    sum_sq += now.rms * now.rms * double(now.within);
    const PairOverlap best = measureOverlap(*forest, *reduced_[e.newer], e.registered.matrix().cast<float>(), distance);
    if (best.share > 0) {
      retained += now.share / best.share;
      ++compared;
    }
  }
  Consistency c;
  c.share = points ? double(within) / points : 0.0;
  c.rms = within ? std::sqrt(sum_sq / within) : 0.0;
  c.retained = compared ? retained / compared : 0.0;
  return c;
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
      if (std::isfinite(p.x) && p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact))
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
