#include <pcl_semantic/common/median.h>
#include <pcl_semantic/filters/elevation_offset.h>

#include "../common/horizontal_plane.h"

#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>

namespace pcl_semantic
{
namespace
{
/// Floor points: this far from the sensor's vertical axis (beyond a robot's own body, within
/// the range a floor is still sampled densely), at least kBelowSensor under the sensor.
constexpr double kMinRange = 1.5, kMaxRange = 15.0;
constexpr double kBelowSensor = 0.3;
/// The plane is found on the near floor, where a cone of up to 2° (3.5 cm/m) still lies within
/// the tolerance; a carried sensor tilts by up to 25°.
constexpr double kSeedRange = 5.0, kSeedTolerance = 0.1;
constexpr double kMaxTilt = 25.0 * M_PI / 180.0;
/// Inliers of the cone model: twice a lidar's range noise at 30 mm σ is too wide for 1.5 cm
/// floors; 5 cm as the self-hit learner's planes.
constexpr double kFitTolerance = 0.05;
constexpr std::size_t kMinFloorPoints = 300;
/// Cell medians (cellMedians) within 2 cm of the model take part; at least 24 cells.
constexpr double kCellTolerance = 0.02;
constexpr std::size_t kMinCells = 24;
/// A cone and a tilt are told apart by seeing the floor all around: points in 3 of 4 quadrants.
constexpr double kMinQuadrantShare = 0.05;

/// Least squares z = a·x + b·y + c + k·r over the points within `tolerance` of `model`
/// (a, b, c, k); returns the refit model, and the inliers and their count per quadrant.
Eigen::Vector4d
fitCone(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector4d& model, double tolerance,
        std::vector<Eigen::Vector3d>* inliers, std::array<std::size_t, 4>& quadrants)
{
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d atz = Eigen::Vector4d::Zero();
  std::size_t count = 0;
  quadrants = {0, 0, 0, 0};
  if (inliers)
    inliers->clear();
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector4d row(p.x(), p.y(), 1.0, std::hypot(p.x(), p.y()));
    if (std::abs(p.z() - row.dot(model)) > tolerance)
      continue;
    ata += row * row.transpose();
    atz += row * p.z();
    ++count;
    ++quadrants[(p.x() >= 0 ? 0 : 1) + (p.y() >= 0 ? 0 : 2)];
    if (inliers)
      inliers->push_back(p);
  }
  if (count < 8)
    return model;
  const Eigen::Vector4d refit = ata.ldlt().solve(atz);
  return refit.allFinite() ? refit : model;
}

/// The floor's median point per cell of 16 azimuth sectors × 1 m of range: a ramp, a curb or
/// a lawn's edge fills a few cells, not the fit (the simulated arena's 15° ramp and tilted
/// plates biased a fit of the points by 0.1°), and dense near floor counts no more than far.
std::vector<Eigen::Vector3d>
cellMedians(const std::vector<Eigen::Vector3d>& floor)
{
  constexpr int kSectors = 16;
  std::map<int, std::vector<Eigen::Vector3d>> cells;
  for (const Eigen::Vector3d& p : floor) {
    const int sector = std::min(kSectors - 1, static_cast<int>((std::atan2(p.y(), p.x()) + M_PI) / (2 * M_PI) * kSectors));
    cells[static_cast<int>(std::hypot(p.x(), p.y())) * kSectors + sector].push_back(p);
  }
  std::vector<Eigen::Vector3d> medians;
  for (auto& [key, points] : cells) {
    if (points.size() < 5)
      continue;
    auto mid = points.begin() + points.size() / 2;
    std::nth_element(points.begin(), mid, points.end(),
                     [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.z() < b.z(); });
    medians.push_back(*mid); // its x, y with its z: on the cone model's surface
  }
  return medians;
}

std::string
degrees(double radians)
{
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", radians * 180.0 / M_PI);
  return buf;
}
} // namespace

ElevationOffset::FloorFit
ElevationOffset::fitFloor(const Cloud& scan)
{
  const Eigen::Vector3d sensor = scan.sensor_origin_.head<3>().cast<double>();
  std::vector<Eigen::Vector3d> below, seed;
  for (const auto& p : scan.points) {
    const Eigen::Vector3d d = p.getVector3fMap().cast<double>() - sensor;
    const double range = std::hypot(d.x(), d.y());
    if (!d.allFinite() || range < kMinRange || range > kMaxRange || d.z() > -kBelowSensor)
      continue;
    below.push_back(d);
    if (range <= kSeedRange)
      seed.push_back(d);
  }
  FloorFit fit;
  const detail::HorizontalPlane plane = detail::fitHorizontalPlane(seed, kSeedTolerance, kMaxTilt, kMinFloorPoints);
  if (!plane.found)
    return fit;
  Eigen::Vector4d model(plane.a, plane.b, plane.c, 0.0);
  std::array<std::size_t, 4> quadrants{};
  std::vector<Eigen::Vector3d> floor;
  model = fitCone(below, model, kSeedTolerance, nullptr, quadrants);
  model = fitCone(below, model, kFitTolerance, &floor, quadrants);
  const std::vector<Eigen::Vector3d> cells = cellMedians(floor);
  for (int round = 0; round < 2; ++round)
    model = fitCone(cells, model, kCellTolerance, nullptr, quadrants);
  std::size_t used = 0;
  for (std::size_t q : quadrants)
    used += q;
  int seen = 0;
  for (std::size_t q : quadrants)
    seen += q >= kMinQuadrantShare * static_cast<double>(used);
  fit.points = floor.size();
  fit.found = floor.size() >= kMinFloorPoints && used >= kMinCells && seen >= 3;
  fit.cone = model[3];
  return fit;
}

ElevationOffset::Estimate
ElevationOffset::estimate(const std::vector<Cloud::ConstPtr>& scans)
{
  Estimate e;
  e.scans = scans.size();
  std::vector<double> cones;
  for (const auto& scan : scans)
    if (scan) {
      const FloorFit fit = fitFloor(*scan);
      if (fit.found)
        cones.push_back(fit.cone);
    }
  e.fitted = cones.size();
  if (cones.empty()) {
    e.note = "not estimated: no floor seen all around the sensor in " + std::to_string(e.scans) + " sample scan(s)";
    return e;
  }
  e.median_cone = median(cones);
  std::size_t agree = 0;
  for (double k : cones)
    agree += std::abs(k) >= kMinCone && (k > 0) == (e.median_cone > 0);
  e.agreement = static_cast<double>(agree) / static_cast<double>(cones.size());
  e.applied = cones.size() >= 2 && std::abs(e.median_cone) >= kMinCone && e.agreement >= kMinAgreement;
  const double delta = std::atan(e.median_cone); // tan δ = k: the floor's rise per metre of range
  char buf[160];
  std::snprintf(buf, sizeof(buf), "the floor rises %.2f cm per m of range (%s deg) in %.0f %% of %zu scan(s) with a floor",
                e.median_cone * 100.0, degrees(delta).c_str(), e.agreement * 100.0, e.fitted);
  e.note = buf;
  if (e.applied) {
    e.offset = delta;
    e.note += ": corrected (every point turned about the sensor by " + degrees(-delta) + " deg)";
  }
  else
    e.note += ": not corrected (under " + degrees(std::atan(kMinCone)) + " deg, or in under " +
              std::to_string(static_cast<int>(kMinAgreement * 100)) + " % of them)";
  return e;
}

void
ElevationOffset::apply(const Cloud& scan, double offset, Cloud& out)
{
  if (&out != &scan)
    out = scan;
  if (offset == 0.0)
    return;
  const Eigen::Vector3f sensor = scan.sensor_origin_.head<3>();
  const float c = static_cast<float>(std::cos(offset)), s = static_cast<float>(std::sin(offset));
  for (auto& p : out.points) {
    const Eigen::Vector3f d = p.getVector3fMap() - sensor;
    const float range = std::hypot(d.x(), d.y());
    if (!d.allFinite() || range == 0.0f)
      continue;
    // Measured elevation = true elevation + δ: turn (range, height) back by −δ.
    const float true_range = c * range + s * d.z();
    const float true_height = -s * range + c * d.z();
    p.x = sensor.x() + d.x() * (true_range / range);
    p.y = sensor.y() + d.y() * (true_range / range);
    p.z = sensor.z() + true_height;
  }
}
} // namespace pcl_semantic
