#pragma once
/// \file floor_band_image.h
/// A side view of a map's floor band (measureFloorThickness): how thick the floor is along
/// the map, vertically exaggerated so that a centimetre shows.

#include <pcl_semantic/mapping/map_quality.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Floor samples (FloorThicknessOptions::keep_samples) drawn as a density picture: position
/// along the floor's main horizontal axis (the principal direction of the samples in x-y)
/// to the right, signed distance to the sample's cell plane up. A thin floor is a thin dark
/// line; misregistered scans show as a thick or doubled band where they lie. Light grey lines
/// every centimetre of distance and every metre along the axis, a darker one at 0, and red
/// lines at the 5th and 95th percentile of all distances.
class FloorBandImage
{
public:
  /// Throws InputError if the floor has no samples (not measured, or without keep_samples).
  /// metres_per_pixel: along the axis (grows if the width would exceed max_pixels);
  /// distance_per_pixel: up (default 1 mm: 20× exaggeration at 2 cm per pixel); the picture
  /// spans ± half_range of distance (default the default gate, so every sample shows).
  explicit FloorBandImage(const FloorThickness& floor, double metres_per_pixel = 0.02,
                          double distance_per_pixel = 0.001, double half_range = 0.10, int max_pixels = 1600);

  /// Writes a PNG atomically (complete or absent).
  void save(const std::string& path) const;

  int width() const { return width_; }
  int height() const { return height_; }
  /// Pixels holding at least one sample.
  std::size_t countSamplePixels() const { return sample_pixels_; }
  /// The main horizontal axis (unit x, y) and the vertical exaggeration drawn.
  double axisX() const { return axis_x_; }
  double axisY() const { return axis_y_; }
  double exaggeration() const { return metres_per_pixel_ / distance_per_pixel_; }

private:
  void setPixel(int col, int row, std::uint8_t r, std::uint8_t g, std::uint8_t b);
  int rowOf(double distance) const;

  double metres_per_pixel_ = 0.02, distance_per_pixel_ = 0.001, half_range_ = 0.10;
  double axis_x_ = 1, axis_y_ = 0;
  int width_ = 0, height_ = 0;
  std::size_t sample_pixels_ = 0;
  std::vector<std::uint8_t> rgb_;
};
} // namespace pcl_semantic
