#include <pcl_semantic/classification/scan_grid_recovery.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

namespace pcl_semantic
{
namespace
{
constexpr double kTwoPi = 2.0 * M_PI;

/// Clusters of angles: consecutive sorted values closer than the tolerance.
struct AngleClusters
{
  std::vector<int> of_point;       ///< per input point: its cluster, or -1 (not a member)
  std::vector<double> lo, hi;      ///< extent of each cluster (lo may be < −π after a wrap)
  std::vector<int> count;
};

AngleClusters
clusterAngles(const std::vector<double>& angle, const std::vector<int>& members, double tolerance, bool circular)
{
  AngleClusters c;
  c.of_point.assign(angle.size(), -1);
  // (angle, point) pairs sorted in place, not indices compared through `angle`: the sort is
  // most of a failed recovery's time (every unorganized lidar_walk scan fails here), and equal
  // angles fall into one cluster in either order.
  std::vector<std::pair<double, int>> order;
  order.reserve(members.size());
  for (const int i : members)
    order.emplace_back(angle[i], i);
  std::sort(order.begin(), order.end());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const double a = order[k].first;
    if (k == 0 || a - order[k - 1].first > tolerance) {
      c.lo.push_back(a);
      c.hi.push_back(a);
      c.count.push_back(0);
    }
    c.hi.back() = a;
    ++c.count.back();
    c.of_point[order[k].second] = static_cast<int>(c.lo.size()) - 1;
  }
  // Round the circle: the last cluster continues the first across ±π.
  const int n = static_cast<int>(c.lo.size());
  if (circular && n >= 2 && c.lo[0] + kTwoPi - c.hi[n - 1] <= tolerance) {
    for (auto& id : c.of_point)
      if (id == n - 1)
        id = 0;
    c.lo[0] = c.lo[n - 1] - kTwoPi;
    c.count[0] += c.count[n - 1];
    c.lo.pop_back();
    c.hi.pop_back();
    c.count.pop_back();
  }
  return c;
}

/// Empty if the clusters look like the beams (or profiles) of one scanner, else the reason.
std::string
patternProblem(const AngleClusters& c, int min_points, bool circular, const char* what)
{
  const int n = static_cast<int>(c.lo.size());
  if (n < 2)
    return std::string("fewer than 2 ") + what;
  std::vector<int> counts(c.count);
  std::nth_element(counts.begin(), counts.begin() + n / 2, counts.end());
  if (counts[n / 2] < min_points)
    return std::string("a median of ") + std::to_string(counts[n / 2]) + " points per " + what;
  for (int i = 0; i < n; ++i) {
    const double inf = std::numeric_limits<double>::infinity();
    double gap_before = i > 0 ? c.lo[i] - c.hi[i - 1] : (circular ? c.lo[0] + kTwoPi - c.hi[n - 1] : inf);
    double gap_after = i + 1 < n ? c.lo[i + 1] - c.hi[i] : (circular ? c.lo[0] + kTwoPi - c.hi[n - 1] : inf);
    // Discrete directions: each cluster much narrower than the space around it.
    if (c.hi[i] - c.lo[i] > 0.25 * std::min(gap_before, gap_after))
      return std::string(what) + " blur into each other";
  }
  return "";
}

/// Equal azimuth bins when the rings fire at their own azimuths: M from the median step.
int
azimuthBinCount(const std::vector<double>& azimuth, const AngleClusters& rings)
{
  std::vector<std::vector<double>> per_ring(rings.lo.size());
  for (std::size_t i = 0; i < azimuth.size(); ++i)
    if (rings.of_point[i] >= 0)
      per_ring[rings.of_point[i]].push_back(azimuth[i]);
  std::vector<double> steps;
  for (auto& ring : per_ring) {
    std::sort(ring.begin(), ring.end());
    for (std::size_t k = 1; k < ring.size(); ++k)
      if (ring[k] > ring[k - 1])
        steps.push_back(ring[k] - ring[k - 1]);
  }
  if (steps.empty())
    return 0;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  return static_cast<int>(std::lround(std::min(1e6, kTwoPi / steps[steps.size() / 2])));
}
/// The points as seen from the sensor, with the up axis as +z.
struct Directions
{
  std::vector<Eigen::Vector3f> local;
  std::vector<double> elevation, azimuth;
  std::vector<int> members;        ///< off the axis: elevation and azimuth known
  std::vector<int> nadir, zenith;  ///< on the axis below / above the sensor
  std::vector<int> unplaced;       ///< no direction worth the tolerance
};

Directions
measureDirections(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector3f& origin,
                  const Eigen::Vector3f& up, double tolerance)
{
  const Eigen::Matrix3f rotation = Eigen::Quaternionf::FromTwoVectors(up.normalized(), Eigen::Vector3f::UnitZ())
                                       .toRotationMatrix();
  const int n = static_cast<int>(points.size());
  const double eps = std::numeric_limits<float>::epsilon();
  Directions d;
  d.local.resize(n);
  d.elevation.assign(n, 0.0);
  d.azimuth.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    d.local[i] = rotation * (points[i].getVector3fMap() - origin);
    const double r = std::hypot(double(d.local[i].x()), double(d.local[i].y()));
    const double range = d.local[i].norm();
    // A direction is only known to float rounding of the coordinates over the range: points
    // (almost) at the sensor have none worth a quarter of the tolerance.
    const double rounding = 4.0 * eps * (points[i].getVector3fMap().norm() + origin.norm() + range);
    if (!(range * 0.25 * tolerance > rounding))
      d.unplaced.push_back(i);
    else if (!(r > tolerance * range)) // on the axis (a yawing scanner's nadir and zenith): no azimuth
      (d.local[i].z() < 0 ? d.nadir : d.zenith).push_back(i);
    else {
      d.elevation[i] = std::atan2(double(d.local[i].z()), r);
      d.azimuth[i] = std::atan2(double(d.local[i].y()), double(d.local[i].x()));
      d.members.push_back(i);
    }
  }
  return d;
}

/// Puts point i into the cell, unless taken; false if taken.
bool
placePoint(RecoveredScanGrid& grid, const Directions& d, int i, int cell)
{
  if (grid.cell_source[cell] >= 0)
    return false;
  grid.cell_source[cell] = i;
  grid.cloud[cell] = pcl::PointXYZ(d.local[i].x(), d.local[i].y(), d.local[i].z());
  return true;
}

/// Places the off-axis points in (beam row_offset + ring, profile) cells; returns how many
/// found their cell taken.
std::size_t
placeMembers(RecoveredScanGrid& grid, const Directions& d, const AngleClusters& rings,
             const AngleClusters& profiles, int row_offset)
{
  const int num_profiles = grid.profiles;
  std::size_t shared = 0;
  for (const int i : d.members) {
    const int row = row_offset + rings.of_point[i];
    int column = profiles.of_point[i], spare = -1;
    if (!grid.discrete_profiles) {
      const double bin = (d.azimuth[i] + M_PI) / kTwoPi * num_profiles;
      column = std::min(num_profiles - 1, static_cast<int>(bin));
      spare = (bin - column < 0.5 ? column - 1 + num_profiles : column + 1) % num_profiles;
    }
    if (grid.cell_source[row * num_profiles + column] >= 0 && spare >= 0)
      column = spare; // the neighbour bin the azimuth is nearer to
    if (!placePoint(grid, d, i, row * num_profiles + column)) {
      grid.unplaced.push_back(i);
      ++shared;
    }
  }
  return shared;
}

/// The nadir or zenith points in a row of their own, one per profile in the order met: they
/// end every profile of a yawing scanner at one spot, so any order is the right one.
void
placeAxisRow(RecoveredScanGrid& grid, const Directions& d, const std::vector<int>& axis, int row)
{
  for (std::size_t k = 0; k < axis.size(); ++k)
    placePoint(grid, d, axis[k], row * grid.profiles + static_cast<int>(k));
}
} // namespace

RecoveredScanGrid
recoverScanGrid(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector3f& origin,
                const Eigen::Vector3f& up, const ScanGridOptions& options)
{
  RecoveredScanGrid grid;
  Directions d = measureDirections(points, origin, up, options.angular_tolerance);
  grid.unplaced = d.unplaced;
  const AngleClusters rings = clusterAngles(d.elevation, d.members, options.angular_tolerance, false);
  grid.reason = patternProblem(rings, options.min_points_per_beam, false, "beams");
  if (!grid.reason.empty())
    return grid;
  const AngleClusters profiles = clusterAngles(d.azimuth, d.members, options.angular_tolerance, true);
  grid.discrete_profiles = patternProblem(profiles, options.min_points_per_beam, true, "profiles").empty();
  const int num_profiles = grid.discrete_profiles ? static_cast<int>(profiles.lo.size())
                                                  : azimuthBinCount(d.azimuth, rings);
  const int num_rings = static_cast<int>(rings.lo.size());
  if (num_profiles < 2 || double(num_rings) * num_profiles > 16.0 * points.size() + 1e6) {
    grid.reason = "no profile structure";
    return grid;
  }
  // Axis points get a row below / above the rings if there are no more than profiles.
  const bool nadir_row = !d.nadir.empty() && d.nadir.size() <= static_cast<std::size_t>(num_profiles);
  const bool zenith_row = !d.zenith.empty() && d.zenith.size() <= static_cast<std::size_t>(num_profiles);
  for (const auto* axis : {&d.nadir, &d.zenith})
    if (axis->size() > static_cast<std::size_t>(num_profiles))
      grid.unplaced.insert(grid.unplaced.end(), axis->begin(), axis->end());
  grid.profiles = num_profiles;
  grid.beams = num_rings + nadir_row + zenith_row;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  grid.cloud = pcl::PointCloud<pcl::PointXYZ>(num_profiles, grid.beams, pcl::PointXYZ(nan, nan, nan));
  grid.cloud.is_dense = false;
  grid.cell_source.assign(grid.cloud.size(), -1);
  if (nadir_row)
    placeAxisRow(grid, d, d.nadir, 0);
  if (zenith_row)
    placeAxisRow(grid, d, d.zenith, grid.beams - 1);
  const std::size_t shared = placeMembers(grid, d, rings, profiles, nadir_row ? 1 : 0);
  // Points at the sensor have no direction to place them by; only the others must find a cell.
  if (shared > (1.0 - options.min_placed_fraction) * d.members.size()) {
    grid.reason = std::to_string(shared) + " of " + std::to_string(d.members.size()) +
                  " points share a cell with another";
    return grid;
  }
  grid.found = true;
  return grid;
}
} // namespace pcl_semantic
