#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/visualization/floor_band_image.h>
#include <pcl_semantic/visualization/projection_image.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_semantic
{
FloorBandImage::FloorBandImage(const FloorThickness& floor, double metres_per_pixel, double distance_per_pixel,
                               double half_range, int max_pixels)
  : metres_per_pixel_(metres_per_pixel), distance_per_pixel_(distance_per_pixel), half_range_(half_range)
{
  if (!(metres_per_pixel > 0) || !(distance_per_pixel > 0) || !(half_range > 0) || max_pixels < 16)
    throw InputError("FloorBandImage: pixel sizes and range must be > 0 and max pixels >= 16");
  if (floor.samples.empty())
    throw InputError("FloorBandImage: no floor samples to draw" +
                     (floor.why_not.empty() ? std::string() : " (" + floor.why_not + ")"));
  // Main horizontal axis: the principal direction of the samples in x-y, pointing to +x.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& s : floor.samples)
    mean += Eigen::Vector2d(s.x, s.y);
  mean /= double(floor.samples.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& s : floor.samples) {
    const Eigen::Vector2d d = Eigen::Vector2d(s.x, s.y) - mean;
    cov += d * d.transpose();
  }
  Eigen::Vector2d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvectors().col(1);
  if (axis.x() < 0 || (axis.x() == 0 && axis.y() < 0))
    axis = -axis;
  axis_x_ = axis.x();
  axis_y_ = axis.y();
  std::vector<double> along(floor.samples.size());
  double lo = std::numeric_limits<double>::max(), hi = -lo;
  for (std::size_t i = 0; i < floor.samples.size(); ++i) {
    along[i] = axis_x_ * floor.samples[i].x + axis_y_ * floor.samples[i].y;
    lo = std::min(lo, along[i]);
    hi = std::max(hi, along[i]);
  }
  const double margin = 0.25;
  lo -= margin;
  hi += margin;
  metres_per_pixel_ = std::max(metres_per_pixel, (hi - lo) / max_pixels);
  width_ = std::max(16, static_cast<int>(std::ceil((hi - lo) / metres_per_pixel_)));
  height_ = std::max(16, std::min(max_pixels, 2 * static_cast<int>(std::ceil(half_range / distance_per_pixel)) + 1));
  rgb_.assign(static_cast<std::size_t>(width_) * height_ * 3, 255);

  // Grid: every centimetre of distance, every metre along the axis; 0 darker.
  for (int cm = -static_cast<int>(half_range * 100); cm <= static_cast<int>(half_range * 100); ++cm) {
    const int row = rowOf(cm * 0.01);
    const std::uint8_t grey = cm == 0 ? 150 : 220;
    for (int col = 0; col < width_; ++col)
      setPixel(col, row, grey, grey, grey);
  }
  for (double m = std::ceil(lo); m <= hi; m += 1.0) {
    const int col = static_cast<int>((m - lo) / metres_per_pixel_);
    for (int row = 0; row < height_; ++row)
      if (col >= 0 && col < width_)
        setPixel(col, row, 220, 220, 220);
  }
  // Density of the samples per pixel, drawn blue (the floor's label colour), darker where denser.
  std::vector<std::uint32_t> count(static_cast<std::size_t>(width_) * height_, 0);
  for (std::size_t i = 0; i < floor.samples.size(); ++i) {
    const int col = static_cast<int>((along[i] - lo) / metres_per_pixel_);
    const int row = rowOf(floor.samples[i].distance);
    if (col >= 0 && col < width_ && row >= 0 && row < height_)
      ++count[static_cast<std::size_t>(row) * width_ + col];
  }
  const std::uint32_t most = *std::max_element(count.begin(), count.end());
  for (int row = 0; row < height_; ++row)
    for (int col = 0; col < width_; ++col) {
      const std::uint32_t c = count[static_cast<std::size_t>(row) * width_ + col];
      if (c == 0)
        continue;
      ++sample_pixels_;
      // log scale: a lone sample is visible, the dense core saturates to dark blue
      const double t = most > 1 ? std::log1p(double(c)) / std::log1p(double(most)) : 1.0;
      const auto shade = static_cast<std::uint8_t>(200.0 * (1.0 - t));
      setPixel(col, row, shade, shade, static_cast<std::uint8_t>(255 - 100 * t));
    }
  for (double q : {floor.pooled_p05, floor.pooled_p95}) {
    const int row = rowOf(q);
    for (int col = 0; col < width_; col += 2) // dashed, so the band shows through
      if (row >= 0 && row < height_)
        setPixel(col, row, 255, 0, 0);
  }
}

int
FloorBandImage::rowOf(double distance) const
{
  return (height_ - 1) / 2 - static_cast<int>(std::lround(distance / distance_per_pixel_));
}

void
FloorBandImage::setPixel(int col, int row, std::uint8_t r, std::uint8_t g, std::uint8_t b)
{
  if (col < 0 || col >= width_ || row < 0 || row >= height_)
    return;
  std::uint8_t* px = &rgb_[(static_cast<std::size_t>(row) * width_ + col) * 3];
  px[0] = r;
  px[1] = g;
  px[2] = b;
}

void
FloorBandImage::save(const std::string& path) const
{
  saveRgbPng(path, rgb_, width_, height_);
}
} // namespace pcl_semantic
