#include <pcl_semantic/mapping/detail/voxel_metascan.h>

#include <cmath>

namespace pcl_semantic
{
namespace
{
std::int64_t
cell(float v, double size)
{
  return static_cast<std::int64_t>(std::floor(v / size));
}

/// Three cells of 21 bits (two's complement, wrapped) and 1 spare bit; `label` (4 bits) in
/// the top: unique within ±2^20 cells of the origin (±52 km at 5 cm).
std::uint64_t
packKey(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t label = 0)
{
  constexpr std::uint64_t mask = (std::uint64_t(1) << 20) - 1;
  return (std::uint64_t(x) & mask) | ((std::uint64_t(y) & mask) << 20) | ((std::uint64_t(z) & mask) << 40) |
         (std::uint64_t(label & 0xF) << 60);
}

bool
finite(const PointXYZSemantic& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}
} // namespace

void
VoxelMetascan::add(const LabelledCloud& in_map, const std::vector<Eigen::Vector3f>& normals)
{
  const double voxel = options_.voxel_size;
  if (voxel <= 0)
    return addChunk(in_map, normals);
  const bool with_normals = normals.size() == in_map.size();
  for (std::size_t i = 0; i < in_map.size(); ++i) {
    const auto& p = in_map[i];
    if (!finite(p))
      continue;
    const std::uint64_t key = packKey(cell(p.x, voxel), cell(p.y, voxel), cell(p.z, voxel), p.label);
    auto [it, inserted] = voxel_index_.try_emplace(key, static_cast<std::uint32_t>(voxels_.size()));
    if (inserted) {
      voxels_.emplace_back();
      voxels_.back().label = p.label;
      blocks_[packKey(cell(p.x, kBlockSize), cell(p.y, kBlockSize), cell(p.z, kBlockSize))].push_back(it->second);
    }
    Voxel& v = voxels_[it->second];
    v.x += p.x;
    v.y += p.y;
    v.z += p.z;
    if (with_normals) {
      v.nx += normals[i].x();
      v.ny += normals[i].y();
      v.nz += normals[i].z();
    }
    ++v.count;
  }
}

void
VoxelMetascan::addChunk(const LabelledCloud& in_map, const std::vector<Eigen::Vector3f>& normals)
{
  const bool with_normals = normals.size() == in_map.size();
  Chunk chunk;
  chunk.points.reset(new LabelledCloud);
  chunk.points->reserve(in_map.size());
  for (std::size_t i = 0; i < in_map.size(); ++i) {
    const auto& p = in_map[i];
    if (finite(p)) {
      chunk.points->push_back(p);
      if (with_normals)
        chunk.normals.push_back(normals[i]);
      chunk.box.extend(p.getVector3fMap());
    }
  }
  if (!chunk.points->empty())
    chunks_.push_back(std::move(chunk));
}

Eigen::AlignedBox3f
VoxelMetascan::reach(const LabelledCloud& reduced, const Eigen::Isometry3d& pose, float grow)
{
  Eigen::AlignedBox3f box; // empty: contains nothing
  const Eigen::Affine3f to_map(pose.matrix().cast<float>());
  for (const auto& p : reduced)
    if (finite(p))
      box.extend(to_map * p.getVector3fMap());
  if (!box.isEmpty()) {
    box.min().array() -= grow;
    box.max().array() += grow;
  }
  return box;
}

VoxelMetascan::LabelledCloud::Ptr
VoxelMetascan::target(const LabelledCloud& reduced, const Eigen::Isometry3d& pose, double first_max_distance,
                      const SurfaceVisibility& visibility) const
{
  Eigen::AlignedBox3f box; // empty: contains nothing
  if (options_.crop)
    box = reach(reduced, pose, static_cast<float>(first_max_distance + options_.margin));
  const Eigen::Vector3f sensor = pose.translation().cast<float>();
  LabelledCloud::Ptr target(new LabelledCloud);
  if (options_.voxel_size <= 0)
    chunkTarget(box, sensor, visibility, *target);
  else
    voxelTarget(box, sensor, visibility, *target);
  target->width = static_cast<std::uint32_t>(target->size());
  target->height = 1;
  target->is_dense = true;
  return target;
}

void
VoxelMetascan::chunkTarget(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& sensor,
                           const SurfaceVisibility& visibility, LabelledCloud& target) const
{
  const bool crop = options_.crop;
  for (const auto& chunk : chunks_) {
    if (crop && !box.intersects(chunk.box))
      continue;
    const bool with_normals = chunk.normals.size() == chunk.points->size();
    for (std::size_t i = 0; i < chunk.points->size(); ++i) {
      const auto& p = (*chunk.points)[i];
      if ((!crop || box.contains(p.getVector3fMap())) &&
          (!with_normals || visibility.visible(p.getVector3fMap(), chunk.normals[i], sensor)))
        target.push_back(p);
    }
  }
}

void
VoxelMetascan::voxelTarget(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& sensor,
                           const SurfaceVisibility& visibility, LabelledCloud& target) const
{
  const bool crop = options_.crop;
  const auto add = [&](std::uint32_t index) {
    const Voxel& v = voxels_[index];
    const Eigen::Vector3f c(float(v.x / v.count), float(v.y / v.count), float(v.z / v.count));
    if ((!crop || box.contains(c)) && visibility.visible(c, Eigen::Vector3f(v.nx, v.ny, v.nz), sensor))
      target.push_back(PointXYZSemantic(c.x(), c.y(), c.z(), v.label));
  };
  if (!crop) {
    for (std::uint32_t i = 0; i < voxels_.size(); ++i)
      add(i);
    return;
  }
  if (box.isEmpty())
    return;
  // The blocks the box touches (a centroid lies in its voxel's block).
  // Widened by a voxel: a voxel's block is its first point's, within a voxel of the centroid.
  const Eigen::Vector3f lo = box.min().array() - float(options_.voxel_size);
  const Eigen::Vector3f hi = box.max().array() + float(options_.voxel_size);
  for (std::int64_t bx = cell(lo.x(), kBlockSize); bx <= cell(hi.x(), kBlockSize); ++bx)
    for (std::int64_t by = cell(lo.y(), kBlockSize); by <= cell(hi.y(), kBlockSize); ++by)
      for (std::int64_t bz = cell(lo.z(), kBlockSize); bz <= cell(hi.z(), kBlockSize); ++bz) {
        const auto block = blocks_.find(packKey(bx, by, bz));
        if (block != blocks_.end())
          for (const std::uint32_t index : block->second)
            add(index);
      }
}
} // namespace pcl_semantic
