#pragma once
/// \file top_view_image.h
/// Top-view pictures of labelled clouds: the whole map coloured by label, and the paper's
/// floor plan (Fig. 9: only points 125 cm ± 15 cm above the floor).

#include <pcl_semantic/point_types.h>

#include <pcl/point_cloud.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// An RGB raster seen from above (+z), x to the right, y up, fixed metres per pixel.
class TopViewImage
{
public:
  /// Sizes the image to the bounding box of the finite points plus a margin; the pixel size
  /// grows if the longer side would exceed max_pixels. Throws InputError if no point is finite.
  TopViewImage(const pcl::PointCloud<PointXYZSemantic>& cloud, double metres_per_pixel = 0.02,
               int max_pixels = 1600);

  /// Draws points in their label colour, lowest first so the view shows the top surfaces;
  /// ceiling points are left out (they would hide the rooms).
  void drawLabelled(const pcl::PointCloud<PointXYZSemantic>& cloud);
  /// Draws in black the points with floor_z + height − band ≤ z ≤ floor_z + height + band.
  void drawFloorPlan(const pcl::PointCloud<PointXYZSemantic>& cloud, double floor_z,
                     double height = 1.25, double band = 0.15);
  /// Marks positions (e.g. scan poses) as small crosses.
  void drawMarkers(const std::vector<std::pair<double, double>>& xy, LabelColor colour);

  /// Writes a PNG atomically (complete or absent).
  void save(const std::string& path) const;

  int width() const { return width_; }
  int height() const { return height_; }
  /// Pixels that are not background.
  std::size_t countDrawn() const;

  /// Median z of the floor-labelled points (the map's floor height); throws InputError if
  /// the cloud has no floor points.
  static double floorHeight(const pcl::PointCloud<PointXYZSemantic>& cloud);

private:
  bool toPixel(float x, float y, int& col, int& row) const;
  void setPixel(int col, int row, LabelColor c);

  double min_x_ = 0, max_y_ = 0, metres_per_pixel_ = 0.02;
  int width_ = 0, height_ = 0;
  std::vector<std::uint8_t> rgb_;
};
} // namespace pcl_semantic
