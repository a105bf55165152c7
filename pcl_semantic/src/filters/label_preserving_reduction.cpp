#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace pcl_semantic
{
namespace
{
bool
usable(const PointXYZSemantic& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
         p.label != static_cast<std::uint32_t>(SemanticLabel::Unknown);
}

struct VoxelKey
{
  std::int64_t x, y, z;
  std::uint32_t label;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z && label == o.label; }
};

struct VoxelKeyHash
{
  std::size_t operator()(const VoxelKey& k) const
  {
    std::uint64_t h = static_cast<std::uint64_t>(k.x) * 73856093ULL;
    h ^= static_cast<std::uint64_t>(k.y) * 19349663ULL;
    h ^= static_cast<std::uint64_t>(k.z) * 83492791ULL;
    h ^= static_cast<std::uint64_t>(k.label) * 2654435761ULL;
    return static_cast<std::size_t>(h);
  }
};

struct VoxelSum
{
  double x = 0, y = 0, z = 0;
  std::uint32_t count = 0;
  std::uint32_t first = 0; // first point's position: keeps the output order deterministic
};
} // namespace

void
LabelPreservingReduction::reduce(const Cloud& input, Cloud& output) const
{
  if (input.empty())
    throw InputError("LabelPreservingReduction: the input cloud is empty");
  if (!std::isfinite(voxel_size_))
    throw InputError("LabelPreservingReduction: the voxel size must be finite");

  // Step 1: median of the range along each profile (column, bottom-up), same direction.
  Cloud filtered = input;
  if (median_filter_ && input.isOrganized() && input.height >= 3) {
    const float jump_sq = static_cast<float>(median_jump_ * median_jump_);
    for (std::uint32_t col = 0; col < input.width; ++col)
      for (std::uint32_t row = 1; row + 1 < input.height; ++row) {
        const auto& a = input.at(col, row - 1);
        const auto& p = input.at(col, row);
        const auto& b = input.at(col, row + 1);
        if (!usable(a) || !usable(p) || !usable(b) || a.label != p.label || b.label != p.label)
          continue;
        if ((a.getVector3fMap() - p.getVector3fMap()).squaredNorm() > jump_sq ||
            (b.getVector3fMap() - p.getVector3fMap()).squaredNorm() > jump_sq)
          continue;
        float ranges[3] = {a.getVector3fMap().norm(), p.getVector3fMap().norm(),
                           b.getVector3fMap().norm()};
        const float range = p.getVector3fMap().norm();
        if (range <= 0.f)
          continue;
        std::sort(ranges, ranges + 3);
        filtered.at(col, row).getVector3fMap() = p.getVector3fMap() * (ranges[1] / range);
      }
  }

  output.clear();
  output.header = input.header;
  if (!(voxel_size_ > 0.0)) {
    for (const auto& p : filtered)
      if (usable(p))
        output.push_back(p);
  }
  else {
    // Step 2: one centroid per (voxel, label).
    const double inv = 1.0 / voxel_size_;
    std::unordered_map<VoxelKey, VoxelSum, VoxelKeyHash> voxels;
    voxels.reserve(filtered.size() / 4 + 1);
    for (std::uint32_t i = 0; i < filtered.size(); ++i) {
      const auto& p = filtered[i];
      if (!usable(p))
        continue;
      const VoxelKey key{static_cast<std::int64_t>(std::floor(p.x * inv)),
                         static_cast<std::int64_t>(std::floor(p.y * inv)),
                         static_cast<std::int64_t>(std::floor(p.z * inv)), p.label};
      VoxelSum& v = voxels[key];
      if (v.count == 0)
        v.first = i;
      v.x += p.x; v.y += p.y; v.z += p.z;
      ++v.count;
    }
    std::vector<const VoxelSum*> order;
    order.reserve(voxels.size());
    for (const auto& kv : voxels)
      order.push_back(&kv.second);
    std::sort(order.begin(), order.end(),
              [](const VoxelSum* a, const VoxelSum* b) { return a->first < b->first; });
    output.reserve(order.size());
    for (const VoxelSum* v : order) {
      PointXYZSemantic p(static_cast<float>(v->x / v->count), static_cast<float>(v->y / v->count),
                         static_cast<float>(v->z / v->count), filtered[v->first].label);
      output.push_back(p);
    }
  }
  output.width = static_cast<std::uint32_t>(output.size());
  output.height = 1;
  output.is_dense = true;
}
} // namespace pcl_semantic
