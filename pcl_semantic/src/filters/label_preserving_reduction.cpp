#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>

#include <algorithm>
#include <cmath>
#include <string>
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
  std::uint32_t first = 0; // first point's place among the indices: keeps the output order deterministic
};
} // namespace

void
LabelPreservingReduction::filter(Cloud& output)
{
  if (!input_)
    throw InputError("LabelPreservingReduction: no input cloud (setInputCloud)");
  pcl::Filter<PointXYZSemantic>::filter(output);
}

void
LabelPreservingReduction::applyFilter(Cloud& output)
{
  const Cloud& input = *input_;
  if (input.empty())
    throw InputError("LabelPreservingReduction: the input cloud is empty");
  if (!std::isfinite(voxel_size_))
    throw InputError("LabelPreservingReduction: the voxel size must be finite");
  for (const auto index : *indices_)
    if (index < 0 || static_cast<std::size_t>(index) >= input.size())
      throw InputError("LabelPreservingReduction: index " + std::to_string(index) + " outside the input's " +
                       std::to_string(input.size()) + " points");

  const Cloud filtered = medianAlongProfiles(input);
  output.clear(); // the header and sensor pose pcl::Filter::filter set stay
  if (!(voxel_size_ > 0.0)) {
    for (const auto index : *indices_)
      if (usable(filtered[index]))
        output.push_back(filtered[index]);
  }
  else
    voxelCentroids(filtered, output);
  output.width = static_cast<std::uint32_t>(output.size());
  output.height = 1;
  output.is_dense = true;
}

LabelPreservingReduction::Cloud
LabelPreservingReduction::medianAlongProfiles(const Cloud& input) const
{
  Cloud filtered = input;
  const bool by_columns = profile_axis_ == ProfileAxis::Columns;
  const std::uint32_t profiles = by_columns ? input.width : input.height;
  const std::uint32_t profile_length = by_columns ? input.height : input.width;
  if (!median_filter_ || !input.isOrganized() || profile_length < 3)
    return filtered;
  // Index of point `along` of profile `profile` (column `profile` or row `profile`).
  const std::size_t width = input.width;
  const auto index = [&](std::uint32_t profile, std::uint32_t along) {
    return by_columns ? along * width + profile : profile * width + along;
  };
  const float jump_sq = static_cast<float>(median_jump_ * median_jump_);
  for (std::uint32_t profile = 0; profile < profiles; ++profile)
    for (std::uint32_t along = 1; along + 1 < profile_length; ++along) {
      const auto& a = input[index(profile, along - 1)];
      const auto& p = input[index(profile, along)];
      const auto& b = input[index(profile, along + 1)];
      if (!usable(a) || !usable(p) || !usable(b) || a.label != p.label || b.label != p.label)
        continue;
      if ((a.getVector3fMap() - p.getVector3fMap()).squaredNorm() > jump_sq ||
          (b.getVector3fMap() - p.getVector3fMap()).squaredNorm() > jump_sq)
        continue;
      float ranges[3] = {a.getVector3fMap().norm(), p.getVector3fMap().norm(), b.getVector3fMap().norm()};
      const float range = p.getVector3fMap().norm();
      if (range <= 0.f)
        continue;
      std::sort(ranges, ranges + 3);
      // The point moved along its ray to the median range: r' = median(r_a, r_p, r_b).
      filtered[index(profile, along)].getVector3fMap() = p.getVector3fMap() * (ranges[1] / range);
    }
  return filtered;
}

void
LabelPreservingReduction::voxelCentroids(const Cloud& filtered, Cloud& output) const
{
  const double inv = 1.0 / voxel_size_;
  std::unordered_map<VoxelKey, VoxelSum, VoxelKeyHash> voxels;
  voxels.reserve(filtered.size() / 4 + 1);
  for (std::uint32_t k = 0; k < indices_->size(); ++k) {
    const auto& p = filtered[(*indices_)[k]];
    if (!usable(p))
      continue;
    const VoxelKey key{static_cast<std::int64_t>(std::floor(p.x * inv)),
                       static_cast<std::int64_t>(std::floor(p.y * inv)),
                       static_cast<std::int64_t>(std::floor(p.z * inv)), p.label};
    VoxelSum& v = voxels[key];
    if (v.count == 0)
      v.first = k;
    v.x += p.x; v.y += p.y; v.z += p.z;
    ++v.count;
  }
  std::vector<const VoxelSum*> order;
  order.reserve(voxels.size());
  for (const auto& kv : voxels)
    order.push_back(&kv.second);
  std::sort(order.begin(), order.end(), [](const VoxelSum* a, const VoxelSum* b) { return a->first < b->first; });
  output.reserve(order.size());
  for (const VoxelSum* v : order) {
    // The centroid, Σp / n, carrying the voxel's label.
    PointXYZSemantic p(static_cast<float>(v->x / v->count), static_cast<float>(v->y / v->count),
                       static_cast<float>(v->z / v->count), filtered[(*indices_)[v->first]].label);
    output.push_back(p);
  }
}
} // namespace pcl_semantic
