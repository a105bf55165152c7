#pragma once
/// \file scanner_model.h
/// Geometry and noise of a simulated 360° laser scanner.
///
/// Default: the paper's yawing scan (section 1, "The 3D Laser Scanner"): a vertical 2D scanner
/// (SICK LMS) turning about the z axis of the sensor frame. 240 profiles, profile i at azimuth
/// i * 1.5°; 181 points per profile, beam j at elevation -90° + j * 1° (row 0 looks straight
/// down, rows count bottom-up); Gaussian range noise sigma 0.03 m along the ray; max range
/// 30 m. Elevations are spread uniformly from the minimum to the maximum elevation, azimuths
/// uniformly over 360°, so setNumProfiles / setPointsPerProfile change the resolution but not
/// the field of view.
///
/// Multi-beam preset (velodyneHdl64e): 64 rings spread uniformly over -24.8°..+2.0° (the real
/// HDL-64E has two laser blocks with slightly different spacing; the span is the same),
/// 2000 azimuth columns (0.18°), sigma 0.02 m, max range 120 m. Same organized layout:
/// width = columns (profiles), height = 64, row 0 = lowest ring.
///
/// Direction of (profile i, beam j) in the sensor frame:
///   d = (cos(el_j) cos(az_i), cos(el_j) sin(az_i), sin(el_j)).

#include <Eigen/Core>
#include <string>

namespace pcl_semantic
{
class ScannerModel
{
public:
  /// The paper's yawing scanner (see file comment).
  ScannerModel();

  static ScannerModel
  yawingSick();
  static ScannerModel
  velodyneHdl64e();

  void setName(const std::string& name) { name_ = name; }
  const std::string& getName() const { return name_; }

  /// Number of vertical profiles per 360° (cloud width). Must be >= 1.
  void setNumProfiles(int num_profiles) { num_profiles_ = num_profiles; }
  int getNumProfiles() const { return num_profiles_; }

  /// Points per profile (cloud height). Must be >= 2.
  void setPointsPerProfile(int points) { points_per_profile_ = points; }
  int getPointsPerProfile() const { return points_per_profile_; }

  /// Elevation of row 0 and of the top row, in degrees (-90 <= min < max <= 90).
  void setElevationRangeDeg(double min_deg, double max_deg)
  {
    min_elevation_deg_ = min_deg;
    max_elevation_deg_ = max_deg;
  }
  double getMinElevationDeg() const { return min_elevation_deg_; }
  double getMaxElevationDeg() const { return max_elevation_deg_; }

  /// Standard deviation of the Gaussian range noise along the ray, metres (>= 0).
  void setRangeNoiseSigma(double sigma) { range_noise_sigma_ = sigma; }
  double getRangeNoiseSigma() const { return range_noise_sigma_; }

  /// Returns beyond this true range (metres, > 0) are missing (NaN points).
  void setMaxRange(double max_range) { max_range_ = max_range; }
  double getMaxRange() const { return max_range_; }

  /// Throws InputError naming the bad parameter.
  void
  validate() const;

  /// Azimuth of profile i in radians: i * 2 pi / num_profiles.
  double
  azimuth(int profile) const;
  /// Elevation of beam j in radians (j = 0 lowest).
  double
  elevation(int beam) const;
  /// Unit ray direction of (profile, beam) in the sensor frame.
  Eigen::Vector3d
  rayDirection(int profile, int beam) const;

  int
  numRays() const { return num_profiles_ * points_per_profile_; }

private:
  std::string name_ = "yawing-sick";
  int num_profiles_ = 240;
  int points_per_profile_ = 181;
  double min_elevation_deg_ = -90.0;
  double max_elevation_deg_ = 90.0;
  double range_noise_sigma_ = 0.03;
  double max_range_ = 30.0;
};
} // namespace pcl_semantic
