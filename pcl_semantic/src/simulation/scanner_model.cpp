#include <pcl_semantic/simulation/scanner_model.h>
#include <pcl_semantic/common/errors.h>

#include <cmath>
#include <sstream>

namespace pcl_semantic
{
namespace
{
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
} // namespace

ScannerModel::ScannerModel() = default;

ScannerModel
ScannerModel::yawingSick() { return ScannerModel(); }

ScannerModel
ScannerModel::velodyneHdl64e()
{
  ScannerModel m;
  m.setName("velodyne-hdl64e");
  m.setNumProfiles(2000);
  m.setPointsPerProfile(64);
  m.setElevationRangeDeg(-24.8, 2.0);
  m.setRangeNoiseSigma(0.02);
  m.setMaxRange(120.0);
  return m;
}

void
ScannerModel::validate() const
{
  std::ostringstream why;
  if (num_profiles_ < 1)
    why << "number of profiles must be >= 1 (got " << num_profiles_ << ")";
  else if (points_per_profile_ < 2)
    why << "points per profile must be >= 2 (got " << points_per_profile_ << ")";
  else if (!std::isfinite(min_elevation_deg_) || !std::isfinite(max_elevation_deg_) ||
           min_elevation_deg_ < -90.0 || max_elevation_deg_ > 90.0 ||
           min_elevation_deg_ >= max_elevation_deg_)
    why << "elevation range must satisfy -90 <= min < max <= 90 degrees (got "
        << min_elevation_deg_ << ".." << max_elevation_deg_ << ")";
  else if (!std::isfinite(range_noise_sigma_) || range_noise_sigma_ < 0.0)
    why << "range noise sigma must be >= 0 m (got " << range_noise_sigma_ << ")";
  else if (!std::isfinite(max_range_) || max_range_ <= 0.0)
    why << "max range must be > 0 m (got " << max_range_ << ")";
  else
    return;
  throw InputError("scanner model '" + name_ + "': " + why.str());
}

double
ScannerModel::azimuth(int profile) const
{
  return profile * (2.0 * kPi / num_profiles_);
}

double
ScannerModel::elevation(int beam) const
{
  const double step = (max_elevation_deg_ - min_elevation_deg_) / (points_per_profile_ - 1);
  return (min_elevation_deg_ + beam * step) * kDegToRad;
}

Eigen::Vector3d
ScannerModel::rayDirection(int profile, int beam) const
{
  const double az = azimuth(profile);
  const double el = elevation(beam);
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}
} // namespace pcl_semantic
