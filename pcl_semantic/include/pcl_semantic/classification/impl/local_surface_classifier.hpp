#pragma once

#include <pcl_semantic/common/detail/thread_budget.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/local_surface_classifier.h>

#include <pcl_semantic/classification/detail/surface_neighbour_tree.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <unordered_map>
#include <random>
#include <string>
#include <vector>

namespace pcl_semantic
{
template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::setTau(double tau)
{
  if (!(tau > 0.0 && tau < M_PI / 2.0))
    throw InputError("LocalSurfaceClassifier: tau must lie in (0, 90) degrees, got " +
                     std::to_string(tau * 180.0 / M_PI));
  tau_ = tau;
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::setMinDistance(double d_min)
{
  if (!(d_min > 0.0 && d_min < 20.0))
    throw InputError("LocalSurfaceClassifier: d_min must lie in (0, 20) m, got " + std::to_string(d_min));
  min_distance_ = d_min;
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::setUpAxis(const Eigen::Vector3f& up)
{
  const float norm = up.norm();
  if (!(norm > 1e-6f) || !up.allFinite())
    throw InputError("LocalSurfaceClassifier: the up axis must be a finite non-zero vector");
  up_ = up / norm;
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::setSensorOrigin(const Eigen::Vector3f& origin)
{
  if (!origin.allFinite())
    throw InputError("LocalSurfaceClassifier: the sensor origin must be finite");
  origin_ = origin;
  origin_given_ = true;
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::setKSearch(int k)
{
  if (k < 3 || k > 10000)
    throw InputError("LocalSurfaceClassifier: k must lie in [3, 10000], got " + std::to_string(k));
  k_ = k;
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::setRadiusSearch(double radius)
{
  if (!(radius >= 0.0 && radius < 100.0))
    throw InputError("LocalSurfaceClassifier: the radius must lie in [0, 100) m, got " + std::to_string(radius));
  radius_ = radius;
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::setArtefactRegion(double radius, double z_min, double z_max)
{
  try {
    artefact_region_.setCylinder(radius, z_min, z_max);
  }
  catch (const InputError& e) {
    throw InputError(std::string("LocalSurfaceClassifier: ") + e.what());
  }
}

template <typename PointIn, typename PointOut>
SemanticLabel
LocalSurfaceClassifier<PointIn, PointOut>::labelFromNormal(const Eigen::Vector3f& n, const Eigen::Vector3f& up,
                                                           double tau, float facing)
{
  const double c = n.dot(up); // cos of the slope β of the surface against the horizontal
  if (std::abs(c) <= std::cos(tau))
    return SemanticLabel::Object; // β ≥ τ (paper: τ ≤ α ≤ π − τ)
  return c * facing > 0 ? SemanticLabel::Floor      // facing up: α < τ
                        : SemanticLabel::Ceiling;   // facing down: α > π − τ
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::collectPoints(PointCloudOut& output, const Eigen::Vector3f* origin,
                                                         pcl::PointCloud<pcl::PointXYZ>& cloud,
                                                         std::vector<int>& source) const
{
  cloud.clear();
  source.clear();
  const bool use_region = origin && artefact_enabled_ && !artefact_region_.empty();
  for (const auto idx : *indices_) {
    const PointIn& p = (*input_)[idx];
    setSemanticLabel(output[idx], SemanticLabel::Unknown);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    // The self-hit region about the sensor, as on the organized path.
    if (use_region &&
        artefact_region_.contains((p.getVector3fMap() - *origin).template cast<double>(), up_.cast<double>())) {
      setSemanticLabel(output[idx], SemanticLabel::Artefact);
      continue;
    }
    cloud.push_back(pcl::PointXYZ(p.x, p.y, p.z));
    source.push_back(static_cast<int>(idx));
  }
}

namespace detail
{
/// Centroids of the points in each cubic cell of edge `leaf`, in the order the cells are
/// first met (deterministic).
inline pcl::PointCloud<pcl::PointXYZ>::Ptr
cellCentroids(const pcl::PointCloud<pcl::PointXYZ>& cloud, double leaf)
{
  struct Key
  {
    std::int64_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash
  {
    std::size_t operator()(const Key& k) const
    {
      return std::hash<std::int64_t>()(k.x * 73856093 ^ k.y * 19349663 ^ k.z * 83492791);
    }
  };
  std::unordered_map<Key, std::size_t, Hash> cell_of;
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count;
  for (const auto& p : cloud) {
    const Key key{static_cast<std::int64_t>(std::floor(p.x / leaf)), static_cast<std::int64_t>(std::floor(p.y / leaf)),
                  static_cast<std::int64_t>(std::floor(p.z / leaf))};
    const auto it = cell_of.emplace(key, sum.size()).first;
    if (it->second == sum.size()) {
      sum.push_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    sum[it->second] += p.getVector3fMap().cast<double>();
    ++count[it->second];
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr centroids(new pcl::PointCloud<pcl::PointXYZ>);
  centroids->resize(sum.size());
  for (std::size_t c = 0; c < sum.size(); ++c)
    (*centroids)[c].getVector3fMap() = (sum[c] / count[c]).cast<float>();
  return centroids;
}
} // namespace detail

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::computeNormals(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                                          std::vector<Eigen::Vector3f>& normals) const
{
  const float nan = std::numeric_limits<float>::quiet_NaN();
  normals.assign(cloud.size(), Eigen::Vector3f::Constant(nan));
  if (cloud.size() < 3)
    return;
  // Neighbours come from the centroids of cells of d_min/2 = σ: points closer than the noise
  // add nothing to a plane fit, and near the sensor (where a scan is densest) thousands would
  // fall within 2·d_min.
  const auto support = detail::cellCentroids(cloud, 0.5 * min_distance_);
  if (support->size() < 3)
    return;
  SurfaceNeighbourTree tree;
  tree.build(*support);
  const int k = std::min<int>(k_, static_cast<int>(support->size()));
  const double r_min = 2.0 * min_distance_; // the central mode's half-baseline 2·d_min
  // As pcl::KdTreeFLANN was given them: float squared radii.
  const float r_min_sq = static_cast<float>(r_min * r_min);
  const float radius_sq = static_cast<float>(radius_ * radius_);
#pragma omp parallel num_threads(threadsToUse(0))
  {
    // Per thread, reused: no allocation per point once they have grown.
    std::vector<SurfaceNeighbourTree::Neighbour> found;
    Neighbourhood nn, inliers;
#pragma omp for schedule(dynamic, 256)
    for (int i = 0; i < static_cast<int>(cloud.size()); ++i) {
      // R = max(r_k, 2·d_min): the k nearest, widened to the minimum radius where dense.
      if (radius_ > 0.0)
        tree.radius(cloud[i], radius_sq, found);
      else
        tree.neighbours(cloud[i], k, r_min_sq, found);
      if (found.size() < 3)
        continue; // no plane through fewer than 3 points: unknown
      nn.clear();
      for (const auto& f : found)
        nn.push_back((*support)[f.second].getVector3fMap().template cast<double>());
      Eigen::Vector3d normal, centroid;
      fitPlane(nn, normal, centroid);
      // Within ±d_min (2σ) of a plane lie 95 % of its noisy points. Where the fitted plane
      // holds fewer than 90 % of the neighbours, they lie on more than one surface (an edge,
      // a corner): the point's plane is then the one through it that holds the most.
      const std::size_t held = countNear(nn, normal, centroid);
      if (held < 0.9 * nn.size())
        normal = robustPlane(nn, cloud[i].getVector3fMap().template cast<double>(), static_cast<std::uint32_t>(i),
                             normal, held, inliers);
      normals[i] = normal.template cast<float>();
    }
  }
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::fitPlane(const Neighbourhood& nn, Eigen::Vector3d& normal,
                                                    Eigen::Vector3d& centroid)
{
  // Two passes in double about the centroid: exact for clouds far from their origin.
  centroid.setZero();
  for (const auto& q : nn)
    centroid += q;
  centroid /= static_cast<double>(nn.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : nn) {
    const Eigen::Vector3d d = q - centroid;
    cov.noalias() += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov);
  normal = solver.eigenvectors().col(0); // smallest eigenvalue
}

template <typename PointIn, typename PointOut>
std::size_t
LocalSurfaceClassifier<PointIn, PointOut>::countNear(const Neighbourhood& nn, const Eigen::Vector3d& normal,
                                                     const Eigen::Vector3d& point) const
{
  std::size_t count = 0;
  for (const auto& q : nn)
    count += std::abs(normal.dot(q - point)) <= min_distance_;
  return count;
}

template <typename PointIn, typename PointOut>
Eigen::Vector3d
LocalSurfaceClassifier<PointIn, PointOut>::robustPlane(const Neighbourhood& nn, const Eigen::Vector3d& p,
                                                       std::uint32_t seed, const Eigen::Vector3d& fitted,
                                                       std::size_t held, Neighbourhood& inliers) const
{
  // Planes through three neighbours (a fixed pseudo-random sequence per point, so results do
  // not depend on threads), kept if the point itself lies within d_min of them; the one
  // holding the most neighbours within d_min wins if it holds more than the fitted plane,
  // and is refitted to them.
  std::minstd_rand rng(seed + 1u);
  std::uniform_int_distribution<std::size_t> pick(0, nn.size() - 1);
  std::size_t best_count = held;
  Eigen::Vector3d best_normal = fitted, best_point = p;
  bool found = false;
  for (int trial = 0; trial < kRobustTrials; ++trial) {
    const Eigen::Vector3d a = nn[pick(rng)];
    const Eigen::Vector3d b = nn[pick(rng)];
    const Eigen::Vector3d c = nn[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double area = n.norm();
    if (!(area > 1e-3 * (b - a).squaredNorm() + 1e-12)) // (nearly) collinear
      continue;
    n /= area;
    if (std::abs(n.dot(p - a)) > min_distance_)
      continue;
    const std::size_t count = countNear(nn, n, a);
    if (count > best_count) {
      best_count = count;
      best_normal = n;
      best_point = a;
      found = true;
    }
  }
  if (!found)
    return fitted;
  inliers.clear();
  for (const auto& q : nn)
    if (std::abs(best_normal.dot(q - best_point)) <= min_distance_)
      inliers.push_back(q);
  Eigen::Vector3d normal, centroid;
  fitPlane(inliers, normal, centroid);
  return normal;
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::findLevels(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                                      const std::vector<Eigen::Vector3f>& normals)
{
  floor_level_ = ceiling_level_ = std::nan("");
  const double cos_tau = std::cos(tau_);
  std::vector<double> heights;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (normals[i].allFinite() && std::abs(normals[i].dot(up_)) > cos_tau) // horizontal: β < τ
      heights.push_back(cloud[i].getVector3fMap().dot(up_));
  if (heights.empty())
    return;
  const double lowest = *std::min_element(heights.begin(), heights.end());
  const double highest = *std::max_element(heights.begin(), heights.end());
  const int bins = static_cast<int>((highest - lowest) / kLevelBin) + 1;
  std::vector<double> count(bins, 0.0), sum(bins, 0.0);
  for (const double h : heights) {
    const int b = std::min(bins - 1, static_cast<int>((h - lowest) / kLevelBin));
    count[b] += 1.0;
    sum[b] += h;
  }
  // Each bin with its two neighbours, so a level split over a bin border counts once.
  std::vector<double> smoothed(bins, 0.0);
  for (int b = 0; b < bins; ++b)
    for (int q = std::max(0, b - 1); q <= std::min(bins - 1, b + 1); ++q)
      smoothed[b] += count[q];
  const double dominant = kDominantFraction * *std::max_element(smoothed.begin(), smoothed.end());
  // A level = a run of dominant bins; its height = the mean height of the points in the run.
  auto level_of_run = [&](int b, int step) {
    double n = 0.0, s = 0.0;
    for (; b >= 0 && b < bins && smoothed[b] >= dominant; b += step) {
      n += count[b];
      s += sum[b];
    }
    return s / n;
  };
  int first = 0, last = bins - 1;
  while (smoothed[first] < dominant)
    ++first;
  while (smoothed[last] < dominant)
    --last;
  floor_level_ = level_of_run(first, +1);
  const double top = level_of_run(last, -1);
  if (top - floor_level_ >= kMinRoomHeight) // room for a sensor between floor and ceiling
    ceiling_level_ = top;
}

template <typename PointIn, typename PointOut>
bool
LocalSurfaceClassifier<PointIn, PointOut>::isPlausibleOrigin(const Eigen::Vector3f& origin) const
{
  if (std::isnan(floor_level_))
    return true; // no horizontal surface contradicts it
  const double h = origin.dot(up_);
  // A sensor stands above its floor and below its ceiling.
  return h > floor_level_ + kLevelBin && (std::isnan(ceiling_level_) || h < ceiling_level_ - kLevelBin);
}

template <typename PointIn, typename PointOut>
void
LocalSurfaceClassifier<PointIn, PointOut>::filter(PointCloudOut& output)
{
  if (!input_)
    throw InputError("LocalSurfaceClassifier: no input cloud set");
  if (input_->empty())
    throw InputError("LocalSurfaceClassifier: the input cloud is empty");
  this->initCompute();
  for (const auto idx : *indices_)
    if (idx < 0 || static_cast<std::size_t>(idx) >= input_->size())
      throw InputError("LocalSurfaceClassifier: index " + std::to_string(idx) + " outside the cloud of " +
                       std::to_string(input_->size()) + " points");
  const PointCloudIn& in = *input_;
  output.header = in.header;
  output.width = in.width;
  output.height = in.height;
  output.is_dense = in.is_dense;
  output.sensor_origin_ = in.sensor_origin_;
  output.sensor_orientation_ = in.sensor_orientation_;
  output.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    output[i].x = in[i].x;
    output[i].y = in[i].y;
    output[i].z = in[i].z;
    setSemanticLabel(output[i], SemanticLabel::Unknown);
  }

  // The sensor: given, else the cloud's if plausible (checked on the levels), else unknown.
  Eigen::Vector3f origin = origin_given_ ? origin_ : in.sensor_origin_.template head<3>();
  bool use_origin = origin_given_ || !origin_unknown_;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  std::vector<int> source;
  std::vector<Eigen::Vector3f> normals;
  collectPoints(output, use_origin ? &origin : nullptr, cloud, source);
  computeNormals(cloud, normals);
  findLevels(cloud, normals);
  if (use_origin && !origin_given_ && !isPlausibleOrigin(origin)) {
    use_origin = false; // again without the artefact region placed about that origin
    collectPoints(output, nullptr, cloud, source);
    computeNormals(cloud, normals);
    findLevels(cloud, normals);
  }
  sensor_source_ = !use_origin ? SensorSource::Unknown : origin_given_ ? SensorSource::Given : SensorSource::Cloud;
  origin_used_ = use_origin ? origin : Eigen::Vector3f::Zero();

  // Height rule: nearer to the floor level than to the ceiling level → floor.
  const double split = std::isnan(ceiling_level_) ? std::numeric_limits<double>::infinity()
                                                  : 0.5 * (floor_level_ + ceiling_level_);
#pragma omp parallel for schedule(static) num_threads(threadsToUse(0))
  for (int i = 0; i < static_cast<int>(cloud.size()); ++i) {
    const Eigen::Vector3f& n = normals[i];
    if (!n.allFinite())
      continue;
    const Eigen::Vector3f p = cloud[i].getVector3fMap();
    float facing;
    if (use_origin)
      facing = n.dot(origin - p) >= 0.0f ? 1.0f : -1.0f; // turns n towards the sensor
    else
      facing = (p.dot(up_) < split) == (n.dot(up_) > 0.0f) ? 1.0f : -1.0f; // turns n up below the split
    setSemanticLabel(output[source[i]], labelFromNormal(n, up_, tau_, facing));
  }

  label_counts_.fill(0);
  for (const auto idx : *indices_)
    ++label_counts_[output[idx].label < kNumLabels ? output[idx].label : 0];
  this->deinitCompute();
}
} // namespace pcl_semantic
