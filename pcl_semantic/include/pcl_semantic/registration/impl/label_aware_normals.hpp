#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/registration/label_aware_normals.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace pcl_semantic
{
namespace normals_detail
{
/// Running sums of one patch: enough for its centroid and covariance.
struct PatchSums
{
  int count = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
};

/// The patch's plane, once computed.
struct PatchPlane
{
  bool is_plane = false;
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  float planarity = 0.f;
};

/// Key of the patch holding `p` at edge `size`, per label (20 bits per axis: cells repeat every 2^20 patches).
inline std::uint64_t
patchKey(const Eigen::Vector3f& p, double size, std::uint32_t label)
{
  const auto cell = [size](float v) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / size)) & 0xFFFFF);
  };
  return (std::uint64_t(label & 0x7) << 60) | (cell(p.x()) << 40) | (cell(p.y()) << 20) | cell(p.z());
}
} // namespace normals_detail

template <typename PointT>
void
LabelAwareNormals<PointT>::setOptions(const Options& options)
{
  const auto unit = [](double v) { return v >= 0.0 && v <= 1.0; };
  if (!(options.voxel_size > 0) || options.levels < 1 || options.min_points < 3 || !unit(options.min_planarity) ||
      !unit(options.line_ratio) || !unit(options.horizontal_fallback_weight) || !(options.max_horizontal_tilt >= 0))
    throw InputError("LabelAwareNormals: voxel_size must be > 0, levels >= 1, min_points >= 3, the ratios and "
                     "the fallback weight in [0, 1], the tilt >= 0");
  options_ = options;
}

template <typename PointT>
std::vector<SurfaceNormal>
LabelAwareNormals<PointT>::compute(const pcl::PointCloud<PointT>& cloud) const
{
  using namespace normals_detail;
  const std::size_t n = cloud.size();
  std::vector<SurfaceNormal> normals(n);
  std::vector<char> done(n, 0);
  std::vector<char> usable(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const PointT& p = cloud[i];
    usable[i] = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
                p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact) && p.label < kNumLabels;
    done[i] = !usable[i];
  }
  const auto horizontal = [](std::uint32_t label) {
    return label == static_cast<std::uint32_t>(SemanticLabel::Floor) ||
           label == static_cast<std::uint32_t>(SemanticLabel::Ceiling);
  };
  const float min_up_cos = static_cast<float>(std::cos(options_.max_horizontal_tilt));

  std::unordered_map<std::uint64_t, PatchSums> sums;
  std::unordered_map<std::uint64_t, PatchPlane> planes;
  double size = options_.voxel_size;
  for (int level = 0; level < options_.levels; ++level, size *= 2.0) {
    sums.clear();
    sums.reserve(n / 4 + 16);
    for (std::size_t i = 0; i < n; ++i) {
      if (!usable[i])
        continue;
      const Eigen::Vector3f p = cloud[i].getVector3fMap();
      PatchSums& s = sums[patchKey(p, size, cloud[i].label)];
      const Eigen::Vector3d d = p.cast<double>();
      ++s.count;
      s.sum += d;
      s.sum_sq += d * d.transpose();
    }
    planes.clear();
    planes.reserve(sums.size());
    for (const auto& [key, s] : sums) {
      PatchPlane plane;
      if (s.count >= options_.min_points) {
        const Eigen::Vector3d mean = s.sum / s.count;
        const Eigen::Matrix3d covariance = s.sum_sq / s.count - mean * mean.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
        eigen.computeDirect(covariance);
        const Eigen::Vector3d lambda = eigen.eigenvalues().cwiseMax(0.0); // ascending
        const double planarity = lambda(1) > 0 ? (lambda(1) - lambda(0)) / lambda(1) : 0.0;
        plane.is_plane = lambda(1) >= options_.line_ratio * lambda(2) && planarity >= options_.min_planarity;
        plane.normal = eigen.eigenvectors().col(0).cast<float>().normalized();
        plane.planarity = static_cast<float>(planarity);
      }
      planes.emplace(key, plane);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (done[i])
        continue;
      const Eigen::Vector3f p = cloud[i].getVector3fMap();
      const PatchPlane& plane = planes.at(patchKey(p, size, cloud[i].label));
      if (!plane.is_plane)
        continue;
      if (horizontal(cloud[i].label) && std::abs(plane.normal.z()) < min_up_cos)
        continue; // a floor patch leaning like a wall is a poor fit (a kerb, a step)
      normals[i].normal = plane.normal;
      normals[i].weight = plane.planarity;
      done[i] = 1;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!done[i] && horizontal(cloud[i].label)) {
      normals[i].normal = Eigen::Vector3f::UnitZ(); // the label says horizontal
      normals[i].weight = options_.horizontal_fallback_weight;
    }
  return normals;
}
} // namespace pcl_semantic
