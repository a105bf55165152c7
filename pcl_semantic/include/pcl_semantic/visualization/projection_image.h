#pragma once
/// \file projection_image.h
/// Pictures of labelled clouds by parallel projection: a top view of the map coloured by
/// label, the paper's floor plan (Fig. 9: only points 125 cm ± 15 cm above the floor), and
/// side / front views like the paper's Fig. 3.

#include <pcl_semantic/common/point_types.h>

#include <pcl/point_cloud.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Writes an RGB raster (width × height, rows top down, 3 bytes a pixel) as a PNG,
/// atomically (complete or absent): the one PNG writer of the pictures.
void
saveRgbPng(const std::string& path, const std::vector<std::uint8_t>& rgb, int width, int height);

/// An RGB raster of a parallel projection, fixed metres per pixel:
/// Top: seen from +z (x right, y up); Side: seen from −y (x right, z up); Front: seen from
/// +x looking back at the origin (−y right, z up).
class ProjectionImage
{
public:
  enum class View { Top, Side, Front };

  /// Sizes the image to the extent of the finite points without the outermost 0.1 % on each
  /// side (stray far returns), plus a margin of 0.5 m and 2 % of the extent; points outside
  /// are not drawn. The pixel size grows if the longer side would exceed max_pixels. Throws
  /// InputError if no point is finite.
  ProjectionImage(const pcl::PointCloud<PointXYZSemantic>& cloud, View view = View::Top,
                  double metres_per_pixel = 0.02, int max_pixels = 1600);

  /// Draws points in their label colour, farthest first so the nearest surfaces show; in the
  /// top view ceiling points are left out unless keep_ceiling (they would hide the rooms).
  void drawLabelled(const pcl::PointCloud<PointXYZSemantic>& cloud, bool keep_ceiling = false);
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
  /// Image-plane coordinates (u right, v up) and depth (larger = nearer the viewer).
  void project(const PointXYZSemantic& p, double& u, double& v, double& depth) const;
  bool toPixel(double u, double v, int& col, int& row) const;
  void setPixel(int col, int row, LabelColor c);

  View view_ = View::Top;
  double min_u_ = 0, max_v_ = 0, metres_per_pixel_ = 0.02;
  int width_ = 0, height_ = 0;
  std::vector<std::uint8_t> rgb_;
};
} // namespace pcl_semantic
