#include <pcl_semantic/io/detail/atomic_file.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/visualization/projection_image.h>

#include <pcl/io/png_io.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

namespace pcl_semantic
{
namespace
{
constexpr std::uint8_t kBackground = 255;

bool
finite(const PointXYZSemantic& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

constexpr double kFramedShare = 0.001; ///< of the points left out at each side of the frame

/// The value with kFramedShare of `values` below it (the minimum for fewer than 1000 values).
double
robustLow(std::vector<double>& values)
{
  const auto k = static_cast<std::ptrdiff_t>(kFramedShare * values.size());
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

/// The value with kFramedShare of `values` above it (the maximum for fewer than 1000 values).
double
robustHigh(std::vector<double>& values)
{
  const auto k = static_cast<std::ptrdiff_t>(values.size()) - 1 - static_cast<std::ptrdiff_t>(kFramedShare * values.size());
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}
} // namespace

ProjectionImage::ProjectionImage(const pcl::PointCloud<PointXYZSemantic>& cloud, View view,
                                 double metres_per_pixel, int max_pixels)
  : view_(view)
{
  if (!(metres_per_pixel > 0) || max_pixels < 16)
    throw InputError("ProjectionImage: metres per pixel must be > 0 and max pixels >= 16");
  std::vector<double> us, vs;
  us.reserve(cloud.size());
  vs.reserve(cloud.size());
  for (const auto& p : cloud) {
    if (!finite(p))
      continue;
    double u, v, depth;
    project(p, u, v, depth);
    us.push_back(u);
    vs.push_back(v);
  }
  if (us.empty())
    throw InputError("ProjectionImage: the cloud has no finite points to draw");
  // Framed on the data: the 0.1-99.9 % extent, so a few stray far returns (a lidar's specks
  // tens of metres out) do not shrink the map into a corner; points outside are not drawn.
  double min_u = robustLow(us), max_u = robustHigh(us), min_v = robustLow(vs), max_v = robustHigh(vs);
  const double margin = 0.5 + 0.02 * std::max(max_u - min_u, max_v - min_v);
  min_u -= margin; min_v -= margin; max_u += margin; max_v += margin;
  const double longer = std::max(max_u - min_u, max_v - min_v);
  metres_per_pixel_ = std::max(metres_per_pixel, longer / max_pixels);
  min_u_ = min_u;
  max_v_ = max_v;
  width_ = std::max(1, static_cast<int>(std::ceil((max_u - min_u) / metres_per_pixel_)));
  height_ = std::max(1, static_cast<int>(std::ceil((max_v - min_v) / metres_per_pixel_)));
  rgb_.assign(static_cast<std::size_t>(width_) * height_ * 3, kBackground);
}

void
ProjectionImage::project(const PointXYZSemantic& p, double& u, double& v, double& depth) const
{
  switch (view_) {
  case View::Top: u = p.x; v = p.y; depth = p.z; break;
  case View::Side: u = p.x; v = p.z; depth = -p.y; break;
  case View::Front: u = -p.y; v = p.z; depth = p.x; break;
  }
}

bool
ProjectionImage::toPixel(double u, double v, int& col, int& row) const
{
  // floor, not truncation: a point just left of the frame is outside, not in column 0
  col = static_cast<int>(std::floor((u - min_u_) / metres_per_pixel_));
  row = static_cast<int>(std::floor((max_v_ - v) / metres_per_pixel_)); // image rows grow downwards
  return col >= 0 && col < width_ && row >= 0 && row < height_;
}

void
ProjectionImage::setPixel(int col, int row, LabelColor c)
{
  std::uint8_t* px = &rgb_[(static_cast<std::size_t>(row) * width_ + col) * 3];
  px[0] = c.r; px[1] = c.g; px[2] = c.b;
}

void
ProjectionImage::drawLabelled(const pcl::PointCloud<PointXYZSemantic>& cloud, bool keep_ceiling)
{
  std::vector<std::pair<double, std::size_t>> order;
  order.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!finite(cloud[i]))
      continue;
    if (view_ == View::Top && !keep_ceiling && cloud[i].label == static_cast<std::uint32_t>(SemanticLabel::Ceiling))
      continue;
    double u, v, depth;
    project(cloud[i], u, v, depth);
    order.emplace_back(depth, i);
  }
  std::sort(order.begin(), order.end()); // farthest first: the nearest surface is painted last
  for (const auto& entry : order) {
    double u, v, depth;
    project(cloud[entry.second], u, v, depth);
    int col, row;
    if (toPixel(u, v, col, row))
      setPixel(col, row, labelColor(cloud[entry.second].label));
  }
}

void
ProjectionImage::drawFloorPlan(const pcl::PointCloud<PointXYZSemantic>& cloud, double floor_z,
                               double height, double band)
{
  const double low = floor_z + height - band, high = floor_z + height + band;
  for (const auto& p : cloud) {
    if (!finite(p) || p.z < low || p.z > high)
      continue;
    double u, v, depth;
    project(p, u, v, depth);
    int col, row;
    if (toPixel(u, v, col, row))
      setPixel(col, row, {0, 0, 0});
  }
}

void
ProjectionImage::drawMarkers(const std::vector<std::pair<double, double>>& xy, LabelColor colour)
{
  if (view_ != View::Top)
    return;
  for (const auto& [x, y] : xy) {
    int col, row;
    if (!toPixel(x, y, col, row))
      continue;
    for (int d = -6; d <= 6; ++d) {
      if (col + d >= 0 && col + d < width_)
        setPixel(col + d, row, colour);
      if (row + d >= 0 && row + d < height_)
        setPixel(col, row + d, colour);
    }
  }
}

std::size_t
ProjectionImage::countDrawn() const
{
  std::size_t n = 0;
  for (std::size_t i = 0; i < rgb_.size(); i += 3)
    n += (rgb_[i] != kBackground || rgb_[i + 1] != kBackground || rgb_[i + 2] != kBackground);
  return n;
}

void
saveRgbPng(const std::string& path, const std::vector<std::uint8_t>& rgb, int width, int height)
{
  if (width <= 0 || height <= 0 || rgb.size() != static_cast<std::size_t>(width) * height * 3)
    throw InputError("saveRgbPng: the raster does not match its size");
  writeFileAtomically(path, [&](const std::string& tmp) {
    const std::string png_tmp = tmp + ".png";
    pcl::io::saveRgbPNGFile(png_tmp, rgb.data(), width, height);
    std::error_code ec;
    std::filesystem::rename(png_tmp, tmp, ec);
    return !ec;
  });
}

void
ProjectionImage::save(const std::string& path) const
{
  saveRgbPng(path, rgb_, width_, height_);
}

double
ProjectionImage::floorHeight(const pcl::PointCloud<PointXYZSemantic>& cloud)
{
  std::vector<float> z;
  for (const auto& p : cloud)
    if (finite(p) && p.label == static_cast<std::uint32_t>(SemanticLabel::Floor))
      z.push_back(p.z);
  if (z.empty())
    throw InputError("ProjectionImage: the map has no floor points to find the floor height");
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  return z[z.size() / 2];
}
} // namespace pcl_semantic
