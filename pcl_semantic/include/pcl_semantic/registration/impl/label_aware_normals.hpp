#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/registration/label_aware_normals.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdint>
#include <vector>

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

/// The patch cell of coordinate `v` at edge `size` (unbounded).
inline std::int64_t
patchCell(float v, double size)
{
  return static_cast<std::int64_t>(std::floor(v / size));
}

/// Key of a patch from its cell and label (20 bits per axis: cells repeat every 2^20 patches).
inline std::uint64_t
patchKey(const std::int64_t cell[3], std::uint32_t label)
{
  const auto bits = [](std::int64_t c) { return static_cast<std::uint64_t>(c & 0xFFFFF); };
  return (std::uint64_t(label & 0x7) << 60) | (bits(cell[0]) << 40) | (bits(cell[1]) << 20) | bits(cell[2]);
}

/// Key of the patch holding `p` at edge `size`, per label.
inline std::uint64_t
patchKey(const Eigen::Vector3f& p, double size, std::uint32_t label)
{
  const std::int64_t cell[3] = {patchCell(p.x(), size), patchCell(p.y(), size), patchCell(p.z(), size)};
  return patchKey(cell, label);
}

/// Patch numbers by key: open addressing, no allocation per patch. Keys never have bit 63
/// set (patchKey), which marks a free slot.
class PatchIndex
{
public:
  static constexpr std::uint64_t kFree = ~std::uint64_t(0);

  /// Empties the index for about `expected` patches.
  void
  reset(std::size_t expected)
  {
    std::size_t capacity = 16;
    while (capacity < 2 * expected)
      capacity *= 2;
    keys_.assign(capacity, kFree);
    values_.resize(capacity);
    size_ = 0;
  }

  /// The number of `key`, `next` (and inserted) if it is new.
  int
  find(std::uint64_t key, int next)
  {
    if (2 * (size_ + 1) > keys_.size())
      grow();
    const std::size_t mask = keys_.size() - 1;
    for (std::size_t slot = hash(key) & mask;; slot = (slot + 1) & mask) {
      if (keys_[slot] == key)
        return values_[slot];
      if (keys_[slot] == kFree) {
        keys_[slot] = key;
        values_[slot] = next;
        ++size_;
        return next;
      }
    }
  }

private:
  static std::size_t
  hash(std::uint64_t key)
  {
    key ^= key >> 31;
    key *= 0x9E3779B97F4A7C15ull;
    return static_cast<std::size_t>(key ^ (key >> 29));
  }
  void
  grow()
  {
    std::vector<std::uint64_t> keys(2 * keys_.size(), kFree);
    std::vector<int> values(keys.size());
    const std::size_t mask = keys.size() - 1;
    for (std::size_t i = 0; i < keys_.size(); ++i) {
      if (keys_[i] == kFree)
        continue;
      std::size_t slot = hash(keys_[i]) & mask;
      while (keys[slot] != kFree)
        slot = (slot + 1) & mask;
      keys[slot] = keys_[i];
      values[slot] = values_[i];
    }
    keys_.swap(keys);
    values_.swap(values);
  }

  std::vector<std::uint64_t> keys_;
  std::vector<int> values_;
  std::size_t size_ = 0;
};

/// One patch of a level: its cell (the first point's), label and point sums.
struct Patch
{
  std::int64_t cell[3];
  std::uint32_t label;
  PatchSums sums;
};
/// Floor and ceiling: horizontal by their label (slope below τ).
inline bool
isHorizontalLabel(std::uint32_t label)
{
  return label == static_cast<std::uint32_t>(SemanticLabel::Floor) ||
         label == static_cast<std::uint32_t>(SemanticLabel::Ceiling);
}

/// The points that get a normal: finite, not artefacts, of a known label.
template <typename PointT>
std::vector<char>
usablePoints(const pcl::PointCloud<PointT>& cloud)
{
  std::vector<char> usable(cloud.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const PointT& p = cloud[i];
    usable[i] = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
                p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact) && p.label < kNumLabels;
  }
  return usable;
}

/// `number` is the patch of `cell` and `label` the index gave: appends it to `patches` when it
/// is new; sets `aliased` when another cell already had its key.
inline void
notePatch(const std::int64_t cell[3], std::uint32_t label, int number, std::vector<Patch>& patches, bool& aliased)
{
  if (number == static_cast<int>(patches.size()))
    patches.push_back({{cell[0], cell[1], cell[2]}, label, PatchSums()});
  else if (patches[number].cell[0] != cell[0] || patches[number].cell[1] != cell[1] ||
           patches[number].cell[2] != cell[2])
    aliased = true;
}

/// One level's patches of edge `size` by hashing the usable points (in point order).
template <typename PointT>
void
patchesOfPoints(const pcl::PointCloud<PointT>& cloud, const std::vector<char>& usable, double size, PatchIndex& index,
                std::vector<Patch>& patches, std::vector<int>& patch_of, bool& aliased)
{
  const std::size_t n = cloud.size();
  patches.clear();
  index.reset(n / 8 + 16);
  for (std::size_t i = 0; i < n; ++i) {
    if (!usable[i])
      continue;
    const Eigen::Vector3f p = cloud[i].getVector3fMap();
    const std::int64_t cell[3] = {patchCell(p.x(), size), patchCell(p.y(), size), patchCell(p.z(), size)};
    const std::uint32_t label = cloud[i].label;
    const int number = index.find(patchKey(cell, label), static_cast<int>(patches.size()));
    notePatch(cell, label, number, patches, aliased);
    patch_of[i] = number;
  }
}

/// One level's patches as the parents of the `finer` level's (cell c -> c >> 1), each point's
/// patch_of moved up to its parent. False (patch_of untouched) when two cells alias.
inline bool
patchesOfParents(const std::vector<Patch>& finer, const std::vector<char>& usable, PatchIndex& index,
                 std::vector<Patch>& patches, std::vector<int>& patch_of, bool& aliased)
{
  std::vector<int> parent(finer.size());
  index.reset(finer.size() / 4 + 16);
  for (std::size_t f = 0; f < finer.size() && !aliased; ++f) {
    const std::int64_t cell[3] = {finer[f].cell[0] >> 1, finer[f].cell[1] >> 1, finer[f].cell[2] >> 1};
    const int number = index.find(patchKey(cell, finer[f].label), static_cast<int>(patches.size()));
    notePatch(cell, finer[f].label, number, patches, aliased);
    parent[f] = number;
  }
  if (aliased)
    return false; // the finer level's patch_of are still there: patchesOfPoints overwrites them
  for (std::size_t i = 0; i < usable.size(); ++i)
    if (usable[i])
      patch_of[i] = parent[patch_of[i]];
  return true;
}

/// The reduction: each patch's Σ 1, Σ d, Σ d dᵀ over its points, in point order, and whether
/// a point not yet done needs the patch.
template <typename PointT>
void
sumPatches(const pcl::PointCloud<PointT>& cloud, const std::vector<char>& usable, const std::vector<char>& done,
           const std::vector<int>& patch_of, std::vector<Patch>& patches, std::vector<char>& needed)
{
  needed.assign(patches.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!usable[i])
      continue;
    PatchSums& s = patches[patch_of[i]].sums;
    const Eigen::Vector3d d = cloud[i].getVector3fMap().template cast<double>();
    ++s.count;
    s.sum += d;
    s.sum_sq += d * d.transpose();
    needed[patch_of[i]] |= !done[i];
  }
}

/// The per-patch math: the plane of a patch from its sums. Covariance C = Σ d dᵀ / n − μ μᵀ,
/// eigenvalues λ₀ ≤ λ₁ ≤ λ₂, normal = the eigenvector of λ₀, planarity (λ₁ − λ₀) / λ₁; a plane
/// if λ₁ ≥ line_ratio · λ₂ (not a line) and planarity ≥ min_planarity.
inline PatchPlane
patchPlane(const PatchSums& s, double line_ratio, double min_planarity)
{
  PatchPlane plane;
  const Eigen::Vector3d mean = s.sum / s.count;
  const Eigen::Matrix3d covariance = s.sum_sq / s.count - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(covariance);
  const Eigen::Vector3d lambda = eigen.eigenvalues().cwiseMax(0.0); // ascending
  const double planarity = lambda(1) > 0 ? (lambda(1) - lambda(0)) / lambda(1) : 0.0;
  plane.is_plane = lambda(1) >= line_ratio * lambda(2) && planarity >= min_planarity;
  plane.normal = eigen.eigenvectors().col(0).cast<float>().normalized();
  plane.planarity = static_cast<float>(planarity);
  return plane;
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
  const std::vector<char> usable = usablePoints(cloud);
  std::vector<char> done(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    done[i] = !usable[i];
  const float min_up_cos = static_cast<float>(std::cos(options_.max_horizontal_tilt));

  // Per level: each usable point's patch number (patch_of), the patches' sums in the order
  // of their first point, then the planes of the patches a point still needs. Every patch
  // sums its points in point order, as one pass over the points would. The finest level
  // hashes the points; a coarser level hashes the finer patches (the cell of edge 2s holding a
  // cell c of edge s is floor(c / 2): v / 2s is exactly (v / s) / 2) unless two cells of one
  // level share a key (clouds wider than 2^20 patches), which sends that level and the
  // coarser ones through the points.
  std::vector<int> patch_of(n, -1);
  std::vector<Patch> patches, finer;
  std::vector<PatchPlane> planes;
  std::vector<char> needed;
  PatchIndex index;
  bool aliased = false;
  double size = options_.voxel_size;
  for (int level = 0; level < options_.levels; ++level, size *= 2.0) {
    finer.swap(patches);
    patches.clear();
    if (level == 0 || aliased || !patchesOfParents(finer, usable, index, patches, patch_of, aliased))
      patchesOfPoints(cloud, usable, size, index, patches, patch_of, aliased);
    sumPatches(cloud, usable, done, patch_of, patches, needed);
    planes.assign(patches.size(), PatchPlane());
    for (std::size_t k = 0; k < patches.size(); ++k)
      if (needed[k] && patches[k].sums.count >= options_.min_points)
        planes[k] = patchPlane(patches[k].sums, options_.line_ratio, options_.min_planarity);
    for (std::size_t i = 0; i < n; ++i) {
      if (done[i])
        continue;
      const PatchPlane& plane = planes[patch_of[i]];
      if (!plane.is_plane)
        continue;
      if (isHorizontalLabel(cloud[i].label) && std::abs(plane.normal.z()) < min_up_cos)
        continue; // a floor patch leaning like a wall is a poor fit (a kerb, a step)
      normals[i].normal = plane.normal;
      normals[i].weight = plane.planarity;
      done[i] = 1;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!done[i] && isHorizontalLabel(cloud[i].label)) {
      normals[i].normal = Eigen::Vector3f::UnitZ(); // the label says horizontal
      normals[i].weight = options_.horizontal_fallback_weight;
    }
  return normals;
}
} // namespace pcl_semantic
