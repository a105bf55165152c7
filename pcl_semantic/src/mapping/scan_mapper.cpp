#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/registration/same_label_pairing.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/registration/lum.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <utility>

namespace pcl_semantic
{
namespace
{

/// Median distance of the finite points from the sensor (m): the lever of a rotation error.
double
medianRange(const pcl::PointCloud<PointXYZSemantic>& cloud)
{
  std::vector<double> ranges;
  ranges.reserve(cloud.size());
  for (const auto& p : cloud)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      ranges.push_back(p.getVector3fMap().norm());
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
  options.advance_on_convergence = false;
  const auto schedule = paperDistanceSchedule();
  options.schedule.assign(schedule.begin(), schedule.end());
  options.adaptive.enabled = false; // the paper's schedule for every scan, predicted or not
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
  if (options.adaptive.enabled) {
    // Validates the adaptive settings now, not at the first scan without odometry.
    DistanceSchedule::coarseToFine(3 * options.adaptive.initial_sigma, options.adaptive.final_max_distance,
                                   options.adaptive.iterations_per_step);
  }
  // New options start the learnt prediction error afresh from its prior.
  threshold_ = AdaptiveThreshold(options.adaptive.initial_sigma, options.adaptive.min_motion);
  options_ = options;
  icp_.setSemantic(options.semantic);
  icp_.setSearchMode(options.search_mode);
  icp_.setExactRefinement(options.exact_refinement);
  icp_.setAcceleration(options.acceleration);
  icp_.setAdvanceOnConvergence(options.advance_on_convergence);
  icp_.setMaximumIterations(options.max_iterations);
  icp_.setMaxDistanceSchedule(options.schedule);
  reduction_.setVoxelSize(options.voxel_size);
  // Without a voxel size the paper's "all points" rows: no median either, just usable points.
  reduction_.setMedianFilter(options.voxel_size > 0);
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
  // Constant velocity: pose_i = pose_{i-1} · (pose_{i-2}⁻¹ · pose_{i-1}).
  const ScanRecord& before = records_[records_.size() - 2];
  prediction = Prediction::ConstantVelocity;
  return previous.pose * (before.pose.inverse() * previous.pose);
}

std::vector<ScanMapper::Icp::DistanceStep>
ScanMapper::scheduleFor(Prediction prediction, double& sigma) const
{
  sigma = 0.0;
  if (prediction == Prediction::Odometry || !options_.adaptive.enabled)
    return options_.schedule;
  sigma = threshold_.sigma();
  const AdaptiveDistance& adaptive = options_.adaptive;
  return DistanceSchedule::coarseToFine(3 * sigma, adaptive.final_max_distance, adaptive.iterations_per_step).steps();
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

  LabelledCloud labelled;
  const LabelledCloud::Ptr reduced = classifyAndReduce(scan, labelled, record);
  if (records_.empty())
    record.pose = record.initial_pose; // scan 0 anchors the map frame
  else {
    registerScan(reduced, record);
    checkMatch(record);
  }
  if (options_.metascan) {
    if (!metascan_)
      metascan_.reset(new LabelledCloud);
    LabelledCloud in_map;
    pcl::transformPointCloud(*reduced, in_map, record.pose.matrix().cast<float>());
    *metascan_ += in_map;
  }
  labelled_.push_back(std::move(labelled));
  reduced_.push_back(reduced);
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

void
ScanMapper::registerScan(const LabelledCloud::Ptr& reduced, ScanRecord& record)
{
  const ScanRecord& previous = records_.back();
  const Eigen::Isometry3d& guess_pose = record.initial_pose;
  icp_.setMaxDistanceSchedule(scheduleFor(record.prediction, record.predicted_sigma));
  icp_.setInputSource(reduced);
  Eigen::Matrix4f guess;
  if (options_.metascan) {
    icp_.setInputTarget(metascan_);
    guess = guess_pose.matrix().cast<float>();
  }
  else {
    icp_.setInputTarget(reduced_.back());
    guess = (previous.pose.inverse() * guess_pose).matrix().cast<float>();
  }
  LabelledCloud aligned;
  try {
    icp_.align(aligned, guess);
  }
  catch (const InputError& e) {
    throw InputError(record.name + ": " + e.what());
  }
  record.registration = icp_.getResult();
  Eigen::Isometry3d result(icp_.getFinalTransformation().cast<double>());
  // Re-orthonormalise: float round-off must not accumulate along the sequence.
  result.linear() = Eigen::Quaterniond(result.rotation()).normalized().toRotationMatrix();
  record.pose = options_.metascan ? result : previous.pose * result;
  // What the prediction missed (KISS-ICP's model deviation), at the scan's typical range.
  if (record.prediction != Prediction::Odometry)
    threshold_.addDeviation(record.initial_pose.inverse() * record.pose, medianRange(*reduced));
}

void
ScanMapper::checkMatch(ScanRecord& record) const
{
  const RegistrationResult& r = record.registration;
  const double overlap = r.source_points ? double(r.pairs) / r.source_points : 0.0;
  if (!r.converged)
    record.warnings.push_back(record.name + ": registration did not converge (" + r.stop_reason + ")");
  if (r.pairs < options_.min_pairs)
    record.warnings.push_back(record.name + ": only " + std::to_string(r.pairs) + " point pairs");
  if (r.rms > options_.max_rms)
    record.warnings.push_back(record.name + ": large residual, RMS " + fixed(r.rms * 100, 1) + " cm");
  if (overlap < options_.min_overlap)
    record.warnings.push_back(record.name + ": overlap too small (" + fixed(overlap * 100, 0) +
                              " % of the points paired)");
}

double
ScanMapper::finish()
{
  if (!options_.global_relaxation || records_.size() < 3)
    return 0.0;
  using Lum = pcl::registration::LUM<pcl::PointXYZ>;
  // LUM warns that vertex 0's pose is taken as the reference: we rely on exactly that.
  const auto verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  Lum lum;
  lum.setMaxIterations(options_.relaxation_iterations);
  lum.setConvergenceThreshold(1e-6f);
  // One forest per scan, in the map frame (artefacts in no tree): edges pair same labels,
  // like the matching.
  std::vector<std::unique_ptr<KdTreeForest<PointXYZSemantic>>> forests(records_.size());
  std::vector<LabelledCloud::Ptr> in_map(records_.size());
  const Eigen::Isometry3d anchor = records_.front().pose;
  const Eigen::Isometry3d anchor_inverse = anchor.inverse();
  for (std::size_t i = 0; i < records_.size(); ++i) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
    pcl::copyPointCloud(*reduced_[i], *xyz);
    // LUM fixes vertex 0 at the origin: work relative to scan 0, map back afterwards.
    const Eigen::Affine3f pose((anchor_inverse * records_[i].pose).matrix().cast<float>());
    float x, y, z, roll, pitch, yaw;
    pcl::getTranslationAndEulerAngles(pose, x, y, z, roll, pitch, yaw);
    Eigen::Vector6f vertex_pose;
    vertex_pose << x, y, z, roll, pitch, yaw;
    lum.addPointCloud(xyz, vertex_pose);
    in_map[i].reset(new LabelledCloud);
    pcl::transformPointCloud(*reduced_[i], *in_map[i], pose.matrix());
    forests[i].reset(new KdTreeForest<PointXYZSemantic>());
    forests[i]->setExcludedLabels({static_cast<std::uint32_t>(SemanticLabel::Artefact)});
    forests[i]->setInputCloud(in_map[i]);
  }
  // Edges between every pair of scans that overlap: each point's nearest point of its own
  // label in the other scan, within the pair distance.
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = options_.relaxation_pair_distance;
  for (std::size_t i = 1; i < records_.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      pcl::CorrespondencesPtr pairs(new pcl::Correspondences(
          pairSameLabel(*forests[j], *in_map[i], Eigen::Matrix4f::Identity(), query).pairs));
      if (pairs->size() >= options_.min_pairs)
        lum.setCorrespondences(static_cast<Lum::Vertex>(i), static_cast<Lum::Vertex>(j), pairs);
    }
  lum.compute();
  pcl::console::setVerbosityLevel(verbosity);
  double moved = 0.0;
  for (std::size_t i = 1; i < records_.size(); ++i) {
    Eigen::Isometry3d pose(lum.getTransformation(static_cast<Lum::Vertex>(i)).matrix().cast<double>());
    pose = anchor * pose;
    pose.linear() = Eigen::Quaterniond(pose.rotation()).normalized().toRotationMatrix();
    moved += (pose.translation() - records_[i].pose.translation()).norm();
    records_[i].pose = pose;
  }
  return moved / (records_.size() - 1);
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
