#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>
#include <pcl_semantic/mapping/map_quality.h>
#include <pcl_semantic/registration/detail/same_label_pairing.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <utility>

namespace pcl_semantic
{
namespace
{
bool
finite(float x, float y, float z)
{
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
}

void
checkDistance(double max_distance)
{
  if (!(max_distance > 0) || !std::isfinite(max_distance))
    throw InputError("measureOverlap: the overlap distance must be finite and > 0, got " +
                     std::to_string(max_distance));
}

PairOverlap
finish(std::size_t points, std::size_t within, double sum_sq)
{
  PairOverlap o;
  o.points = points;
  o.within = within;
  o.share = points ? double(within) / points : 0.0;
  o.rms = within ? std::sqrt(sum_sq / within) : 0.0;
  return o;
}

/// Value at quantile q of sorted values, linearly interpolated.
double
quantile(const std::vector<float>& sorted, double q)
{
  if (sorted.empty())
    return 0.0;
  const double at = q * (sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(at));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (at - lo) * (sorted[hi] - sorted[lo]);
}

/// Least-squares plane through `idx` of `cloud`: unit normal pointing up, and the centroid.
/// False when the points are too few.
bool
fitPlane(const pcl::PointCloud<PointXYZSemantic>& cloud, const std::vector<int>& idx, Eigen::Vector3d& normal,
         Eigen::Vector3d& centroid, double& min_xy_sigma)
{
  if (idx.size() < 3)
    return false;
  centroid.setZero();
  for (int i : idx)
    centroid += cloud[i].getVector3fMap().cast<double>();
  centroid /= double(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : idx) {
    const Eigen::Vector3d d = cloud[i].getVector3fMap().cast<double>() - centroid;
    cov += d * d.transpose();
  }
  cov /= double(idx.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  normal = solver.eigenvectors().col(0); // smallest eigenvalue first
  if (normal.z() < 0)
    normal = -normal;
  // How far the points spread in the cell's thinner horizontal direction: a strip of points
  // (one scan line) does not determine a plane's tilt across it.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> xy(cov.topLeftCorner<2, 2>());
  min_xy_sigma = std::sqrt(std::max(0.0, xy.eigenvalues()(0)));
  return true;
}
/// Floor points by x-y cell (ordered, so the samples come out the same every run).
using FloorCells = std::map<std::pair<long long, long long>, std::vector<int>>;

/// The finite floor-labelled points of `cloud` by cell of `cell_size`; `floor_points` counts them.
FloorCells
floorCells(const pcl::PointCloud<PointXYZSemantic>& cloud, double cell_size, std::size_t& floor_points)
{
  FloorCells cells;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    if (!finite(p.x, p.y, p.z) || p.label != static_cast<std::uint32_t>(SemanticLabel::Floor))
      continue;
    ++floor_points;
    const auto key = std::make_pair(static_cast<long long>(std::floor(p.x / cell_size)),
                                    static_cast<long long>(std::floor(p.y / cell_size)));
    cells[key].push_back(static_cast<int>(i));
  }
  return cells;
}

/// One cell's floor: the points near its median height (`gated`), the robust plane through
/// them and each gated point's signed distance from it.
struct CellPlane
{
  std::vector<int> gated;
  std::vector<double> distance; ///< per gated point, along the normal
  Eigen::Vector3d normal, centroid;
  double min_xy_sigma = 0;
  bool fitted = false;
};

/// The cell's floor: the points within the gate of its median height; the plane refitted to
/// the points within 3 robust sigma (3 · 1.4826 · MAD) of it until the set is stable.
CellPlane
robustCellPlane(const pcl::PointCloud<PointXYZSemantic>& cloud, const std::vector<int>& members,
                const FloorThicknessOptions& options)
{
  CellPlane plane;
  std::vector<double> z;
  z.reserve(members.size());
  for (int i : members)
    z.push_back(cloud[i].z);
  const double mid = median(z);
  for (int i : members)
    if (std::abs(cloud[i].z - mid) <= options.gate)
      plane.gated.push_back(i);
  const std::vector<int>& gated = plane.gated;
  std::vector<int> inliers = gated;
  plane.distance.resize(gated.size());
  for (int round = 0; round < 10; ++round) {
    if (inliers.size() < options.min_points || !fitPlane(cloud, inliers, plane.normal, plane.centroid, plane.min_xy_sigma))
      break;
    plane.fitted = true;
    std::vector<double> deviation(gated.size());
    for (std::size_t k = 0; k < gated.size(); ++k) {
      plane.distance[k] = plane.normal.dot(cloud[gated[k]].getVector3fMap().cast<double>() - plane.centroid);
      deviation[k] = plane.distance[k];
    }
    const double med = median(deviation);
    for (auto& d : deviation)
      d = std::abs(d - med);
    const double limit = std::max(3.0 * 1.4826 * median(deviation), 1e-4);
    std::vector<int> next;
    for (std::size_t k = 0; k < gated.size(); ++k)
      if (std::abs(plane.distance[k]) <= limit)
        next.push_back(gated[k]);
    if (next == inliers)
      break;
    inliers.swap(next);
  }
  return plane;
}
} // namespace

PairOverlap
measureOverlap(const ApproximateKdTree<pcl::PointXYZ>& target, const pcl::PointCloud<pcl::PointXYZ>& source,
               const Eigen::Matrix4f& source_to_target, double max_distance)
{
  checkDistance(max_distance);
  const KdSearchParams params{KdSearchMode::Exact, static_cast<float>(max_distance)};
  const Eigen::Matrix3f r = source_to_target.topLeftCorner<3, 3>();
  const Eigen::Vector3f t = source_to_target.topRightCorner<3, 1>();
  std::size_t points = 0, within = 0;
  double sum_sq = 0;
#pragma omp parallel for reduction(+ : points, within, sum_sq) schedule(static)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(source.size()); ++i) {
    const auto& p = source[i];
    if (!finite(p.x, p.y, p.z))
      continue;
    ++points;
    pcl::PointXYZ q;
    q.getVector3fMap() = r * p.getVector3fMap() + t;
    int index;
    float sq;
    if (target.nearest(q, params, index, sq)) {
      ++within;
      sum_sq += sq;
    }
  }
  return finish(points, within, sum_sq);
}

PairOverlap
measureOverlap(const KdTreeForest<PointXYZSemantic>& target, const pcl::PointCloud<PointXYZSemantic>& source,
               const Eigen::Matrix4f& source_to_target, double max_distance)
{
  checkDistance(max_distance);
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = max_distance;
  const LabelPairs pairs = pairSameLabel(target, source, source_to_target, query);
  std::size_t points = 0;
  for (const auto& p : source)
    points += finite(p.x, p.y, p.z) && p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact) ? 1 : 0;
  double sum_sq = 0;
  for (const auto& c : pairs.pairs)
    sum_sq += c.distance; // squared, as PCL has it
  return finish(points, pairs.pairs.size(), sum_sq);
}

PairOverlap
measureOverlap(const pcl::PointCloud<PointXYZSemantic>::ConstPtr& target,
               const pcl::PointCloud<PointXYZSemantic>& source, const Eigen::Matrix4f& source_to_target,
               double max_distance)
{
  if (!target)
    throw InputError("measureOverlap: no target cloud");
  KdTreeForest<PointXYZSemantic> forest;
  forest.setExcludedLabels({static_cast<std::uint32_t>(SemanticLabel::Artefact)});
  forest.setInputCloud(target);
  return measureOverlap(forest, source, source_to_target, max_distance);
}

std::vector<PairOverlap>
measureConsecutiveOverlaps(const std::vector<const pcl::PointCloud<PointXYZSemantic>*>& scans,
                           const std::vector<Eigen::Isometry3d>& poses, double max_distance)
{
  if (scans.size() != poses.size())
    throw InputError("measureConsecutiveOverlaps: " + std::to_string(scans.size()) + " scans but " +
                     std::to_string(poses.size()) + " poses");
  std::vector<PairOverlap> out;
  for (std::size_t i = 0; i < scans.size(); ++i)
    if (!scans[i])
      throw InputError("measureConsecutiveOverlaps: scan " + std::to_string(i) + " is null");
  for (std::size_t i = 1; i < scans.size(); ++i) {
    // The forest keeps a shared pointer only for the call: the caller's cloud, not owned.
    const pcl::PointCloud<PointXYZSemantic>::ConstPtr target(scans[i - 1], [](const void*) {});
    const Eigen::Matrix4f relative = (poses[i - 1].inverse() * poses[i]).matrix().cast<float>();
    out.push_back(measureOverlap(target, *scans[i], relative, max_distance));
  }
  return out;
}

FloorThickness
measureFloorThickness(const pcl::PointCloud<PointXYZSemantic>& cloud, const FloorThicknessOptions& options)
{
  if (!(options.cell_size > 0) || !std::isfinite(options.cell_size) || !(options.gate > 0) ||
      !std::isfinite(options.gate) || options.min_points < 3 || !(options.max_tilt_deg >= 0) ||
      !(options.max_tilt_deg <= 90))
    throw InputError("measureFloorThickness: cell size and gate must be finite and > 0, min points >= 3, "
                     "max tilt 0..90 degrees");
  FloorThickness result;
  result.cell_size = options.cell_size;
  const FloorCells cells = floorCells(cloud, options.cell_size, result.floor_points);
  if (result.floor_points == 0) {
    result.why_not = "no floor-labelled points";
    return result;
  }
  const double min_normal_z = std::cos(options.max_tilt_deg * M_PI / 180.0);
  std::vector<double> cell_rms, cell_band;
  std::vector<float> pooled;
  double pooled_sq = 0;
  for (const auto& [key, members] : cells) {
    if (members.size() < options.min_points) {
      ++result.cells_skipped;
      continue;
    }
    const CellPlane plane = robustCellPlane(cloud, members, options);
    if (!plane.fitted || plane.normal.z() < min_normal_z || plane.min_xy_sigma < 0.05 * options.cell_size) {
      ++result.cells_skipped;
      continue;
    }
    std::vector<float> d(plane.gated.size());
    double sq = 0;
    for (std::size_t k = 0; k < plane.gated.size(); ++k) {
      d[k] = static_cast<float>(plane.distance[k]);
      sq += plane.distance[k] * plane.distance[k];
      if (options.keep_samples) {
        const auto& p = cloud[plane.gated[k]];
        result.samples.push_back({p.x, p.y, p.z, d[k]});
      }
    }
    pooled.insert(pooled.end(), d.begin(), d.end());
    pooled_sq += sq;
    std::sort(d.begin(), d.end());
    cell_rms.push_back(std::sqrt(sq / d.size()));
    cell_band.push_back(quantile(d, 0.95) - quantile(d, 0.05));
    ++result.cells;
    result.points += plane.gated.size();
  }
  if (result.cells == 0) {
    std::ostringstream size;
    size << options.cell_size;
    result.why_not = "no " + size.str() + " m cell has " + std::to_string(options.min_points) +
                     " floor points spread over it on a near-horizontal plane (" +
                     std::to_string(result.floor_points) + " floor points)";
    return result;
  }
  result.median_cell_rms = median(cell_rms);
  result.median_cell_band = median(cell_band);
  result.pooled_rms = std::sqrt(pooled_sq / pooled.size());
  std::sort(pooled.begin(), pooled.end());
  result.pooled_p05 = quantile(pooled, 0.05);
  result.pooled_p95 = quantile(pooled, 0.95);
  return result;
}
} // namespace pcl_semantic
