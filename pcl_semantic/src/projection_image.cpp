#include <pcl_semantic/atomic_file.h>
#include <pcl_semantic/errors.h>
#include <pcl_semantic/top_view_image.h>

#include <pcl/io/png_io.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <numeric>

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
} // namespace

TopViewImage::TopViewImage(const pcl::PointCloud<PointXYZSemantic>& cloud, double metres_per_pixel,
                           int max_pixels)
{
  if (!(metres_per_pixel > 0) || max_pixels < 16)
    throw InputError("TopViewImage: metres per pixel must be > 0 and max pixels >= 16");
  double min_x = std::numeric_limits<double>::max(), min_y = min_x;
  double max_x = -min_x, max_y = -min_x;
  for (const auto& p : cloud) {
    if (!finite(p))
      continue;
    min_x = std::min<double>(min_x, p.x); max_x = std::max<double>(max_x, p.x);
    min_y = std::min<double>(min_y, p.y); max_y = std::max<double>(max_y, p.y);
  }
  if (min_x > max_x)
    throw InputError("TopViewImage: the cloud has no finite points to draw");
  const double margin = 0.5;
  min_x -= margin; min_y -= margin; max_x += margin; max_y += margin;
  const double longer = std::max(max_x - min_x, max_y - min_y);
  metres_per_pixel_ = std::max(metres_per_pixel, longer / max_pixels);
  min_x_ = min_x;
  max_y_ = max_y;
  width_ = std::max(1, static_cast<int>(std::ceil((max_x - min_x) / metres_per_pixel_)));
  height_ = std::max(1, static_cast<int>(std::ceil((max_y - min_y) / metres_per_pixel_)));
  rgb_.assign(static_cast<std::size_t>(width_) * height_ * 3, kBackground);
}

bool
TopViewImage::toPixel(float x, float y, int& col, int& row) const
{
  col = static_cast<int>((x - min_x_) / metres_per_pixel_);
  row = static_cast<int>((max_y_ - y) / metres_per_pixel_); // image rows grow downwards
  return col >= 0 && col < width_ && row >= 0 && row < height_;
}

void
TopViewImage::setPixel(int col, int row, LabelColor c)
{
  std::uint8_t* px = &rgb_[(static_cast<std::size_t>(row) * width_ + col) * 3];
  px[0] = c.r; px[1] = c.g; px[2] = c.b;
}

void
TopViewImage::drawLabelled(const pcl::PointCloud<PointXYZSemantic>& cloud)
{
  std::vector<std::size_t> order;
  order.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (finite(cloud[i]) && cloud[i].label != static_cast<std::uint32_t>(SemanticLabel::Ceiling))
      order.push_back(i);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cloud[a].z < cloud[b].z; });
  for (std::size_t i : order) {
    int col, row;
    if (toPixel(cloud[i].x, cloud[i].y, col, row))
      setPixel(col, row, labelColor(cloud[i].label));
  }
}

void
TopViewImage::drawFloorPlan(const pcl::PointCloud<PointXYZSemantic>& cloud, double floor_z,
                            double height, double band)
{
  const double low = floor_z + height - band, high = floor_z + height + band;
  for (const auto& p : cloud) {
    int col, row;
    if (finite(p) && p.z >= low && p.z <= high && toPixel(p.x, p.y, col, row))
      setPixel(col, row, {0, 0, 0});
  }
}

void
TopViewImage::drawMarkers(const std::vector<std::pair<double, double>>& xy, LabelColor colour)
{
  for (const auto& [x, y] : xy) {
    int col, row;
    if (!toPixel(static_cast<float>(x), static_cast<float>(y), col, row))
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
TopViewImage::countDrawn() const
{
  std::size_t n = 0;
  for (std::size_t i = 0; i < rgb_.size(); i += 3)
    n += (rgb_[i] != kBackground || rgb_[i + 1] != kBackground || rgb_[i + 2] != kBackground);
  return n;
}

void
TopViewImage::save(const std::string& path) const
{
  writeFileAtomically(path, [&](const std::string& tmp) {
    // saveRgbPNGFile picks the format from the extension: keep ".png" at the end.
    const std::string png_tmp = tmp + ".png";
    pcl::io::saveRgbPNGFile(png_tmp, rgb_.data(), width_, height_);
    std::error_code ec;
    std::filesystem::rename(png_tmp, tmp, ec);
    return !ec;
  });
}

double
TopViewImage::floorHeight(const pcl::PointCloud<PointXYZSemantic>& cloud)
{
  std::vector<float> z;
  for (const auto& p : cloud)
    if (finite(p) && p.label == static_cast<std::uint32_t>(SemanticLabel::Floor))
      z.push_back(p.z);
  if (z.empty())
    throw InputError("TopViewImage: the map has no floor points to find the floor height");
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  return z[z.size() / 2];
}
} // namespace pcl_semantic
