#pragma once

#include <pcl_semantic/common/detail/thread_budget.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/classification/scan_grid_recovery.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <cmath>
#include <string>
#include <vector>

namespace pcl_semantic
{
template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setTau(double tau)
{
  if (!(tau > 0.0 && tau < M_PI / 2.0))
    throw InputError("GradientClassifier: tau must lie in (0, 90) degrees, got " +
                     std::to_string(tau * 180.0 / M_PI));
  tau_ = tau;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setSigma(double sigma)
{
  if (!(sigma > 0.0 && sigma < 10.0))
    throw InputError("GradientClassifier: sigma must lie in (0, 10) m, got " + std::to_string(sigma));
  min_distance_ = 2.0 * sigma; // d_min = 2σ (paper, section 2)
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setMinDistance(double d_min)
{
  if (!(d_min > 0.0 && d_min < 20.0))
    throw InputError("GradientClassifier: d_min must lie in (0, 20) m, got " + std::to_string(d_min));
  min_distance_ = d_min;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setJumpEdgeThreshold(double jump_abs, double jump_rel)
{
  if (!(jump_abs >= 0.0 && std::isfinite(jump_abs)) || !(jump_rel >= 0.0 && std::isfinite(jump_rel)))
    throw InputError("GradientClassifier: jump-edge thresholds must be finite and >= 0");
  jump_abs_ = jump_abs;
  jump_rel_ = jump_rel;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setArtefactRegion(double radius, double z_min, double z_max)
{
  try {
    artefact_region_.setCylinder(radius, z_min, z_max);
  }
  catch (const InputError& e) {
    throw InputError(std::string("GradientClassifier: ") + e.what());
  }
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::setRobotBox(const Eigen::Vector3f& min, const Eigen::Vector3f& max)
{
  try {
    artefact_region_.setBox(min, max);
  }
  catch (const InputError& e) {
    throw InputError(std::string("GradientClassifier: ") + e.what());
  }
}

template <typename PointIn, typename PointOut>
double
GradientClassifier<PointIn, PointOut>::gradientAngle(double dz, double dr)
{
  double alpha = std::atan2(dz, dr); // (−π, π]
  if (alpha < -M_PI / 2.0)
    alpha += 2.0 * M_PI; // into [−π/2, 3π/2)
  return alpha;
}

template <typename PointIn, typename PointOut>
SemanticLabel
GradientClassifier<PointIn, PointOut>::labelFromGradient(double alpha, double tau)
{
  if (alpha < tau)
    return SemanticLabel::Floor; // α < τ
  if (alpha <= M_PI - tau)
    return SemanticLabel::Object; // τ ≤ α ≤ π − τ
  return SemanticLabel::Ceiling; // α > π − τ
}

template <typename PointIn, typename PointOut>
const char*
GradientClassifier<PointIn, PointOut>::methodName(Method method)
{
  switch (method) {
  case Method::Profiles: return "profiles";
  case Method::RecoveredProfiles: return "recovered profiles";
  case Method::LocalSurface: return "local surface";
  default: return "none";
  }
}

template <typename PointIn, typename PointOut>
Eigen::Vector3d
GradientClassifier<PointIn, PointOut>::profileOrigin() const
{
  if (local_.hasSensorOrigin())
    return local_.getSensorOrigin().template cast<double>();
  if (local_.getSensorOriginUnknown())
    return Eigen::Vector3d::Zero();
  return input_->sensor_origin_.template head<3>().template cast<double>();
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::filter(PointCloudOut& output)
{
  if (!input_)
    throw InputError("GradientClassifier: no input cloud set");
  if (input_->empty())
    throw InputError("GradientClassifier: the input cloud is empty");
  this->initCompute();
  const PointCloudIn& in = *input_;
  // Points outside the indices are copied with label unknown and take no part.
  std::vector<char> selected(in.size(), 0);
  for (const auto idx : *indices_) {
    if (idx < 0 || static_cast<std::size_t>(idx) >= in.size())
      throw InputError("GradientClassifier: index " + std::to_string(idx) + " outside the cloud of " +
                       std::to_string(in.size()) + " points");
    selected[idx] = 1;
  }
  output.header = in.header;
  output.width = in.width;
  output.height = in.height;
  output.is_dense = in.is_dense;
  output.sensor_origin_ = in.sensor_origin_;
  output.sensor_orientation_ = in.sensor_orientation_;
  output.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    PointOut& p = output[i];
    p.x = in[i].x;
    p.y = in[i].y;
    p.z = in[i].z;
    setSemanticLabel(p, SemanticLabel::Unknown);
  }

  if (in.isOrganized()) {
    method_ = Method::Profiles;
    classifyOrganized(selected, output);
  }
  else if (grid_recovery_ && classifyRecovered(selected, output))
    method_ = Method::RecoveredProfiles;
  else {
    method_ = Method::LocalSurface;
    classifyLocalSurface(output);
  }

  label_counts_.fill(0);
  for (std::size_t i = 0; i < output.size(); ++i)
    if (selected[i])
      ++label_counts_[output[i].label < kNumLabels ? output[i].label : 0];
  this->deinitCompute();
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::classifyOrganized(const std::vector<char>& selected, PointCloudOut& output) const
{
  const bool by_columns = profile_axis_ == ProfileAxis::Columns;
  const int num_profiles = static_cast<int>(by_columns ? input_->width : input_->height);
  const Eigen::Vector3d origin = profileOrigin();
#pragma omp parallel num_threads(threadsToUse(0))
  {
    Profile work;
#pragma omp for schedule(static)
    for (int profile = 0; profile < num_profiles; ++profile) {
      collectProfile(profile, selected, origin, work, output);
      segmentProfile(origin, work);
      // Central mode: range noise lies along each ray, the beam angles are exact, so average
      // the range over ±smoothing_ neighbours of one segment and keep each point's direction.
      if (mode_ == Mode::Central && smoothing_ > 0 && work.r.size() > 2)
        smoothProfile(work);
      labelProfile(work, output);
    }
  }
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::collectProfile(int profile, const std::vector<char>& selected,
                                                      const Eigen::Vector3d& origin, Profile& work,
                                                      PointCloudOut& output) const
{
  const PointCloudIn& in = *input_;
  const int width = static_cast<int>(in.width);
  const bool by_columns = profile_axis_ == ProfileAxis::Columns;
  const int profile_length = static_cast<int>(by_columns ? in.height : in.width);
  const Eigen::Vector3d up = local_.getUpAxis().template cast<double>();
  const bool use_region = artefact_enabled_ && !artefact_region_.empty();
  work.cloud_index.clear(); work.position.clear(); work.r.clear(); work.z.clear();
  for (int j = 0; j < profile_length; ++j) {
    const int along = index_grows_up_ ? j : profile_length - 1 - j;
    const int idx = by_columns ? along * width + profile : profile * width + along;
    const PointIn& p = in[idx];
    if (!selected[idx] || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    // Cylindrical coordinates about the scanner axis: z along it, r from it.
    const Eigen::Vector3d d(double(p.x) - origin.x(), double(p.y) - origin.y(), double(p.z) - origin.z());
    const double height = d.dot(up);
    const Eigen::Vector3d across = d - height * up;
    const double rr = std::sqrt(across.x() * across.x() + across.y() * across.y() + across.z() * across.z());
    if (use_region && artefact_region_.contains(d, up)) {
      setSemanticLabel(output[idx], SemanticLabel::Artefact);
      continue;
    }
    work.cloud_index.push_back(idx);
    work.position.push_back(j);
    work.r.push_back(rr);
    work.z.push_back(height);
  }
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::segmentProfile(const Eigen::Vector3d& origin, Profile& work) const
{
  // Jump-edge segmentation: split where consecutive points are farther apart than the
  // range-relative allowance.
  const PointCloudIn& in = *input_;
  const Eigen::Vector3f sensor = origin.template cast<float>();
  const int n = static_cast<int>(work.cloud_index.size());
  work.segment_start.assign(n, 0);
  work.segment_end.assign(n, n - 1);
  for (int m = 1; m < n; ++m) {
    const PointIn& a = in[work.cloud_index[m - 1]];
    const PointIn& b = in[work.cloud_index[m]];
    const double gap = std::sqrt(double(a.x - b.x) * (a.x - b.x) + double(a.y - b.y) * (a.y - b.y) +
                                 double(a.z - b.z) * (a.z - b.z));
    const double range = std::min((a.getVector3fMap() - sensor).norm(), (b.getVector3fMap() - sensor).norm());
    const int steps = work.position[m] - work.position[m - 1];
    const bool jump = gap > jump_abs_ + jump_rel_ * range * steps;
    work.segment_start[m] = jump ? m : work.segment_start[m - 1];
  }
  for (int m = n - 2; m >= 0; --m)
    work.segment_end[m] = (work.segment_start[m + 1] == work.segment_start[m]) ? work.segment_end[m + 1] : m;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::smoothProfile(Profile& work) const
{
  const int n = static_cast<int>(work.r.size());
  const std::vector<double>& r = work.r;
  const std::vector<double>& z = work.z;
  work.smoothed_r.resize(n);
  work.smoothed_z.resize(n);
  for (int m = 0; m < n; ++m) {
    const int lo = std::max(work.segment_start[m], m - smoothing_);
    const int hi = std::min(work.segment_end[m], m + smoothing_);
    double sum = 0.0;
    for (int q = lo; q <= hi; ++q)
      sum += std::sqrt(r[q] * r[q] + z[q] * z[q]);
    const double range = std::sqrt(r[m] * r[m] + z[m] * z[m]);
    const double scale = range > 0 ? (sum / (hi - lo + 1)) / range : 1.0;
    work.smoothed_r[m] = r[m] * scale;
    work.smoothed_z[m] = z[m] * scale;
  }
  work.r.swap(work.smoothed_r);
  work.z.swap(work.smoothed_z);
}

namespace detail
{
/// Nearest partner below / above p_m in its segment farther than sqrt(limit_sq) in (r, z).
template <typename ProfileT>
int
partnerBelow(const ProfileT& w, int m, double limit_sq)
{
  int k = m - 1;
  while (k >= w.segment_start[m] &&
         (w.r[m] - w.r[k]) * (w.r[m] - w.r[k]) + (w.z[m] - w.z[k]) * (w.z[m] - w.z[k]) <= limit_sq)
    --k;
  return k >= w.segment_start[m] ? k : -1;
}

template <typename ProfileT>
int
partnerAbove(const ProfileT& w, int m, double limit_sq)
{
  int k = m + 1;
  while (k <= w.segment_end[m] &&
         (w.r[m] - w.r[k]) * (w.r[m] - w.r[k]) + (w.z[m] - w.z[k]) * (w.z[m] - w.z[k]) <= limit_sq)
    ++k;
  return k <= w.segment_end[m] ? k : -1;
}
} // namespace detail

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::labelProfile(const Profile& work, PointCloudOut& output) const
{
  const double d_min_sq = min_distance_ * min_distance_;
  for (int m = 0; m < static_cast<int>(work.cloud_index.size()); ++m) {
    SemanticLabel label = SemanticLabel::Unknown;
    if (mode_ == Mode::Paper) {
      // k: the smallest step back with sqrt(Δr² + Δz²) > d_min; at a segment start, forward.
      // tan α = (z_upper − z_lower) / (r_upper − r_lower)
      const int below = detail::partnerBelow(work, m, d_min_sq);
      const int above = below < 0 ? detail::partnerAbove(work, m, d_min_sq) : -1;
      const int lower = below >= 0 ? below : m, upper = below >= 0 ? m : above;
      if (upper >= 0)
        label = labelFromGradient(gradientAngle(work.z[upper] - work.z[lower], work.r[upper] - work.r[lower]), tau_);
    }
    else
      label = centralLabel(work, m);
    if (label != SemanticLabel::Unknown) // no partner beyond d_min in this segment: unknown
      setSemanticLabel(output[work.cloud_index[m]], label);
  }
}

template <typename PointIn, typename PointOut>
SemanticLabel
GradientClassifier<PointIn, PointOut>::centralLabel(const Profile& work, int m) const
{
  const double d_min_sq = min_distance_ * min_distance_;
  // tan α = (z_upper − z_lower) / (r_upper − r_lower)
  auto slopeLabel = [&](int lower, int upper) {
    return labelFromGradient(gradientAngle(work.z[upper] - work.z[lower], work.r[upper] - work.r[lower]), tau_);
  };
  // Partners beyond 2·d_min on both sides (baseline ≥ 4·d_min).
  const int below = detail::partnerBelow(work, m, 4.0 * d_min_sq);
  const int above = detail::partnerAbove(work, m, 4.0 * d_min_sq);
  if (below >= 0 && above >= 0) {
    SemanticLabel label = slopeLabel(below, above);
    const SemanticLabel label_below = slopeLabel(below, m), label_above = slopeLabel(m, above);
    if (label_below != label_above) {
      // Near an edge (floor/wall, wall/ceiling) the long baseline straddles it. The point
      // lies on the side that looks the same at half the scale (d_min).
      const int near_below = detail::partnerBelow(work, m, d_min_sq);
      const int near_above = detail::partnerAbove(work, m, d_min_sq);
      const bool below_straight = near_below >= 0 && slopeLabel(near_below, m) == label_below;
      const bool above_straight = near_above >= 0 && slopeLabel(m, near_above) == label_above;
      if (below_straight && !above_straight)
        label = label_below;
      else if (above_straight && !below_straight)
        label = label_above;
    }
    return label;
  }
  if (below >= 0)
    return slopeLabel(below, m);
  if (above >= 0)
    return slopeLabel(m, above);
  // Short segment: fall back to the paper's partner beyond d_min.
  const int near_below = detail::partnerBelow(work, m, d_min_sq);
  const int near_above = detail::partnerAbove(work, m, d_min_sq);
  if (near_below >= 0 && near_above >= 0)
    return slopeLabel(near_below, near_above);
  if (near_below >= 0)
    return slopeLabel(near_below, m);
  if (near_above >= 0)
    return slopeLabel(m, near_above);
  return SemanticLabel::Unknown;
}

template <typename PointIn, typename PointOut>
bool
GradientClassifier<PointIn, PointOut>::classifyRecovered(const std::vector<char>& selected, PointCloudOut& output)
{
  // A scan's rays are discrete only as seen from its own sensor: no sensor, no grid.
  if (local_.getSensorOriginUnknown() && !local_.hasSensorOrigin())
    return false;
  const Eigen::Vector3f origin = profileOrigin().template cast<float>();
  const Eigen::Vector3d up = local_.getUpAxis().template cast<double>();
  const bool use_region = artefact_enabled_ && !artefact_region_.empty();
  pcl::PointCloud<pcl::PointXYZ> points;
  std::vector<int> source, artefacts;
  for (std::size_t i = 0; i < input_->size(); ++i) {
    const PointIn& p = (*input_)[i];
    if (selected[i] && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
      // Self-hits take no part in the grid, as NaNs; labelled once a grid is found.
      if (use_region && artefact_region_.contains((p.getVector3fMap() - origin).template cast<double>(), up)) {
        artefacts.push_back(static_cast<int>(i));
        continue;
      }
      points.push_back(pcl::PointXYZ(p.x, p.y, p.z));
      source.push_back(static_cast<int>(i));
    }
  }
  if (points.empty())
    return false;
  RecoveredScanGrid grid = recoverScanGrid(points, origin, local_.getUpAxis());
  if (!grid.found)
    return false;
  // The paper's path on the grid, which is in the sensor frame with the up axis as +z.
  using GridClassifier = GradientClassifier<pcl::PointXYZ, PointOut>;
  GridClassifier profiles;
  profiles.setTau(tau_);
  profiles.setMinDistance(min_distance_);
  profiles.setMode(mode_ == Mode::Paper ? GridClassifier::Mode::Paper : GridClassifier::Mode::Central);
  profiles.setRangeSmoothing(smoothing_);
  profiles.setJumpEdgeThreshold(jump_abs_, jump_rel_);
  profiles.setArtefactRegionEnabled(false); // marked on the original points above
  profiles.setInputCloud(grid.cloud.makeShared());
  PointCloudOut labelled;
  profiles.filter(labelled);
  pcl::PointCloud<pcl::PointXYZ>::Ptr placed(new pcl::PointCloud<pcl::PointXYZ>);
  std::vector<std::uint32_t> placed_label;
  for (std::size_t cell = 0; cell < grid.cell_source.size(); ++cell)
    if (grid.cell_source[cell] >= 0) {
      const int idx = source[grid.cell_source[cell]];
      setSemanticLabel(output[idx], getSemanticLabel(labelled[cell]));
      placed->push_back(points[grid.cell_source[cell]]);
      placed_label.push_back(labelled[cell].label);
    }
  for (const int idx : artefacts)
    setSemanticLabel(output[idx], SemanticLabel::Artefact);
  // The few points without a cell (on the axis, or sharing a cell): the label of the nearest
  // placed point.
  if (placed->empty())
    return true;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(placed);
  pcl::Indices nn(1);
  std::vector<float> dist_sq(1);
  for (const int k : grid.unplaced)
    if (tree.nearestKSearch(points[k], 1, nn, dist_sq) == 1)
      setSemanticLabel(output[source[k]], static_cast<SemanticLabel>(placed_label[nn[0]]));
  return true;
}

template <typename PointIn, typename PointOut>
void
GradientClassifier<PointIn, PointOut>::classifyLocalSurface(PointCloudOut& output)
{
  local_.setTau(tau_);
  local_.setMinDistance(min_distance_);
  local_.setArtefactRegionEnabled(artefact_enabled_);
  local_.setArtefactRegion(artefact_region_);
  local_.setInputCloud(input_);
  local_.setIndices(indices_);
  local_.filter(output);
  local_.setInputCloud(nullptr); // hold no reference to the user's cloud past filter()
}
} // namespace pcl_semantic
