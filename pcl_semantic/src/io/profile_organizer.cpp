#include <pcl_semantic/io/profile_organizer.h>
#include <pcl_semantic/common/errors.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pcl_semantic
{
namespace
{
constexpr double kRadToDeg = 180.0 / M_PI;

/// A measured point: finite and not the (0,0,0) some drivers write for "no return".
bool
isReturn(const pcl::PointXYZ& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
         !(p.x == 0.f && p.y == 0.f && p.z == 0.f);
}

double
elevationDeg(const pcl::PointXYZ& p)
{
  return std::atan2(double(p.z), std::hypot(double(p.x), double(p.y))) * kRadToDeg;
}

/// Difference of two angles in degrees, wrapped to (-180, 180].
double
angleDifferenceDeg(double a, double b)
{
  double d = std::fmod(a - b, 360.0);
  if (d > 180.0)
    d -= 360.0;
  if (d <= -180.0)
    d += 360.0;
  return d;
}
} // namespace

BeamElevations
estimateBeamElevations(const pcl::PointCloud<pcl::PointXYZ>& raw, const std::string& name)
{
  double top = -std::numeric_limits<double>::infinity();
  double bottom = std::numeric_limits<double>::infinity();
  std::vector<double> decrements;
  double previous = std::numeric_limits<double>::quiet_NaN();
  std::size_t finite = 0;
  for (const auto& p : raw.points) {
    if (!isReturn(p))
      continue;
    ++finite;
    const double elevation = elevationDeg(p);
    top = std::max(top, elevation);
    bottom = std::min(bottom, elevation);
    if (previous > elevation)  // within a top-down profile; jumps back up are profile breaks
      decrements.push_back(previous - elevation);
    previous = elevation;
  }
  if (finite < 2 || decrements.empty())
    throw InputError(name + ": cannot estimate beam elevations (needs profiles of at least two points "
                            "recorded top-down)");
  // Most consecutive points are neighbouring beams; missing returns give multiples of the step.
  const auto mid = decrements.begin() + decrements.size() / 2;
  std::nth_element(decrements.begin(), mid, decrements.end());
  const double coarse_step = *mid;
  BeamElevations beams;
  beams.count = static_cast<int>(std::lround((top - bottom) / coarse_step)) + 1;
  beams.top_deg = top;
  beams.step_deg = (top - bottom) / (beams.count - 1);
  return beams;
}

OrganizedProfiles
organizeProfiles(const pcl::PointCloud<pcl::PointXYZ>& raw, const ProfileOrganizerOptions& options,
                 const std::string& name)
{
  if (raw.empty())
    throw InputError(name + ": holds no points");
  OrganizedProfiles result;
  result.beams = options.beams ? *options.beams : estimateBeamElevations(raw, name);
  const BeamElevations& beams = result.beams;
  if (beams.count < 2 || !(beams.step_deg > 0.0) || !std::isfinite(beams.top_deg))
    throw InputError(name + ": invalid beam geometry (need count >= 2 and step > 0)");

  // 1. Profile and beam index of every finite point, in file order.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<long> profile_of(raw.size(), -1), beam_of(raw.size(), -1);
  long profile = -1;
  long last_beam = std::numeric_limits<long>::max();
  double last_azimuth = nan;
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const auto& p = raw.points[k];
    if (!isReturn(p)) {
      ++result.no_return_points;
      continue;
    }
    const long beam = std::lround((beams.top_deg - elevationDeg(p)) / beams.step_deg);
    const bool azimuth_known = std::hypot(p.x, p.y) >= options.min_horizontal_range;
    const double azimuth = azimuth_known ? std::atan2(p.y, p.x) * kRadToDeg : nan;
    const bool azimuth_changed = !std::isnan(azimuth) && !std::isnan(last_azimuth) &&
                                 std::abs(angleDifferenceDeg(azimuth, last_azimuth)) > options.azimuth_break_deg;
    // Top-down profile: the beam index grows; falling back means the next profile began.
    if (profile < 0 || beam < last_beam || azimuth_changed) {
      ++profile;
      last_azimuth = nan;
    }
    profile_of[k] = profile;
    beam_of[k] = beam;
    last_beam = beam;
    if (azimuth_known)
      last_azimuth = azimuth;
  }
  if (profile < 0)
    throw InputError(name + ": holds no finite points");

  // 2. Place: column = profile, row = count - 1 - beam (row 0 = lowest beam).
  const std::size_t width = static_cast<std::size_t>(profile + 1);
  const std::size_t height = static_cast<std::size_t>(beams.count);
  // Not profile-ordered (e.g. a row-ordered or already organized cloud): the grid would be far
  // larger than the points it holds. Refuse before allocating.
  if (width * height > 16 * raw.size() + 4096 || width * height > std::numeric_limits<std::uint32_t>::max())
    throw InputError(name + ": does not look like a profile-ordered yawing scan (" + std::to_string(width) +
                     " profiles x " + std::to_string(height) + " beams for " + std::to_string(raw.size()) +
                     " points)");
  pcl::PointXYZ nan_point;
  nan_point.x = nan_point.y = nan_point.z = std::numeric_limits<float>::quiet_NaN();
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(width, height, nan_point);
  std::vector<bool> occupied(width * height, false);
  for (std::size_t k = 0; k < raw.size(); ++k) {
    if (profile_of[k] < 0)
      continue;
    if (beam_of[k] < 0 || beam_of[k] >= beams.count) {
      ++result.unplaced_points;
      continue;
    }
    const std::size_t row = height - 1 - static_cast<std::size_t>(beam_of[k]);
    const std::size_t cell = row * width + static_cast<std::size_t>(profile_of[k]);
    if (occupied[cell]) {
      ++result.unplaced_points;  // two points on one beam of one profile: keep the first
      continue;
    }
    occupied[cell] = true;
    cloud->points[cell] = raw.points[k];
    ++result.valid_points;
  }
  cloud->is_dense = result.valid_points == width * height;
  result.cloud = cloud;
  return result;
}
} // namespace pcl_semantic
