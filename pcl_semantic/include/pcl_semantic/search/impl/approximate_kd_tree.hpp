#pragma once
/// \file impl/approximate_kd_tree.hpp
/// Template definitions of ApproximateKdTree (included by the header under PCL_NO_PRECOMPILE,
/// and by src/approximate_kd_tree.cpp for the explicitly instantiated point types).

#include <pcl_semantic/search/approximate_kd_tree.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>


#include <pcl_semantic/common/errors.h>

namespace pcl_semantic
{
namespace kd_detail
{
/// Float rounding can make the incremental cell distance a hair larger than the true one; visit
/// a cell unless it is clearly beyond the current bound, so exact mode stays exact on ties.
constexpr float kPruneSlack = 1.0f - 1e-5f;
/// Below this depth BoxCentre splits fall back to median splits (bounds the depth, see header).
constexpr int kMaxCentreSplitDepth = 40;

/// Tie rule of every query: smaller squared distance first, then smaller cloud index.
inline bool
closer(float d, int index, float other_d, int other_index)
{
  return d < other_d || (d == other_d && index < other_index);
}

// ---- result sets of the one traversal: worstSqDist() is the bound a candidate (and a cell,
// for pruning) must not exceed; addPoint(sq_dist, index) offers a candidate, only called with
// sq_dist <= worstSqDist() (each set rejects farther ones itself too) ----

/// k = 1 without output vectors (the ICP hot path): the closest candidate within the bound.
struct NearestSet
{
  explicit NearestSet(float bound) : best_d(bound) {}

  float
  worstSqDist() const { return best_d; }
  void
  addPoint(float d, int index)
  {
    // A first candidate at exactly the bound is taken: any index is < INT_MAX.
    if (closer(d, index, best_d, best_index)) {
      best_d = d;
      best_index = index;
    }
  }
  bool
  found() const { return best_index != INT_MAX; }

  float best_d;
  int best_index = INT_MAX;
};

/// The k best (squared distance, index) pairs seen so far (k >= 1), sorted under the tie rule,
/// stored straight in the caller's output vectors; only candidates within `bound` are taken.
struct KnnSet
{
  KnnSet(std::size_t k, float bound, pcl::Indices& indices, std::vector<float>& sq_dists)
    : k_(k), bound_(bound), indices_(indices), sq_dists_(sq_dists)
  {
    indices_.resize(k);
    sq_dists_.resize(k);
  }

  float
  worstSqDist() const { return count_ < k_ ? bound_ : sq_dists_[k_ - 1]; }

  void
  addPoint(float d, int index)
  {
    if (count_ < k_) {
      if (!(d <= bound_))
        return;
    }
    else if (!closer(d, index, sq_dists_[k_ - 1], indices_[k_ - 1]))
      return;
    std::size_t pos = count_ < k_ ? count_++ : k_ - 1;
    while (pos > 0 && closer(d, index, sq_dists_[pos - 1], indices_[pos - 1])) {
      sq_dists_[pos] = sq_dists_[pos - 1];
      indices_[pos] = indices_[pos - 1];
      --pos;
    }
    sq_dists_[pos] = d;
    indices_[pos] = index;
  }

  /// Shrinks the output to the number found and returns it.
  int
  finish()
  {
    indices_.resize(count_);
    sq_dists_.resize(count_);
    return static_cast<int>(count_);
  }

  std::size_t k_;
  std::size_t count_ = 0;
  float bound_;
  pcl::Indices& indices_;
  std::vector<float>& sq_dists_;
};

/// Every candidate within the radius, appended in visiting order (unsorted).
struct RadiusSet
{
  float
  worstSqDist() const { return sq_radius; }
  void
  addPoint(float d, int index)
  {
    if (d <= sq_radius) {
      indices.push_back(index);
      sq_dists.push_back(d);
    }
  }

  float sq_radius;
  pcl::Indices& indices;
  std::vector<float>& sq_dists;
};

/// Sorts radius results by the tie rule (distance, then index).
inline void
sortByDistance(pcl::Indices& indices, std::vector<float>& sq_dists)
{
  std::vector<std::pair<float, int>> found(indices.size());
  for (std::size_t i = 0; i < found.size(); ++i)
    found[i] = {sq_dists[i], indices[i]};
  std::sort(found.begin(), found.end());
  for (std::size_t i = 0; i < found.size(); ++i) {
    sq_dists[i] = found[i].first;
    indices[i] = found[i].second;
  }
}
} // namespace kd_detail

template <typename PointT>
ApproximateKdTree<PointT>::ApproximateKdTree(SearchMode mode, bool sorted)
  : Base(sorted)
{
  default_params_.mode = mode;
  this->name_ = "ApproximateKdTree";
}

template <typename PointT>
void
ApproximateKdTree<PointT>::setMaxDistance(float max_distance)
{
  if (!(max_distance > 0.0f))
    throw InputError("ApproximateKdTree: max distance must be > 0 (or infinity), got " +
                     std::to_string(max_distance));
  default_params_.max_distance = max_distance;
}

template <typename PointT>
void
ApproximateKdTree<PointT>::setBucketSize(int bucket_size)
{
  if (bucket_size < 1)
    throw InputError("ApproximateKdTree: bucket size must be >= 1, got " +
                     std::to_string(bucket_size));
  if (bucket_size == bucket_size_)
    return;
  bucket_size_ = bucket_size;
  if (input_)
    rebuild();
}

template <typename PointT>
void
ApproximateKdTree<PointT>::setSplitRule(SplitRule rule)
{
  if (rule == split_rule_)
    return;
  split_rule_ = rule;
  if (input_)
    rebuild();
}

template <typename PointT>
void
ApproximateKdTree<PointT>::setInputCloud(const PointCloudConstPtr& cloud,
                                         const IndicesConstPtr& indices)
{
  if (!cloud)
    throw InputError("ApproximateKdTree::setInputCloud: the input cloud is null");
  if (indices) {
    const auto n = static_cast<pcl::index_t>(cloud->size());
    for (const pcl::index_t i : *indices)
      if (i < 0 || i >= n)
        throw InputError("ApproximateKdTree::setInputCloud: index " + std::to_string(i) +
                         " is outside the input cloud of " + std::to_string(n) + " points");
  }
  // Deliberately not Base::setInputCloud: that would build the FLANN index we replace.
  input_ = cloud;
  indices_ = indices;
  rebuild();
}

template <typename PointT>
void
ApproximateKdTree<PointT>::rebuild()
{
  const PointCloud& cloud = *input_;
  // A new identity: hints of the old layout are misses now.
  static std::atomic<std::uint32_t> builds{0};
  do
    tree_id_ = ++builds;
  while (tree_id_ == 0);
  build_.clear();
  auto gather = [&](int i) {
    BuildPoint b;
    if (kd_detail::loadFinite(cloud[i], b.p)) {
      b.index = i;
      build_.push_back(b);
    }
  };
  if (indices_) {
    build_.reserve(indices_->size());
    for (const pcl::index_t i : *indices_)
      gather(i);
  }
  else {
    build_.reserve(cloud.size());
    for (int i = 0; i < static_cast<int>(cloud.size()); ++i)
      gather(i);
  }

  nodes_.clear();
  leaves_.clear();
  coords_.clear();
  point_index_.clear();
  depth_ = 0;
  num_points_ = build_.size();
  const auto n = static_cast<std::uint32_t>(build_.size());
  if (n == 0) {
    std::vector<BuildPoint>().swap(build_);
    return;
  }

  nodes_.reserve(4 * (n / static_cast<std::uint32_t>(bucket_size_)) + 16);
  leaves_.reserve(2 * (n / static_cast<std::uint32_t>(bucket_size_)) + 8);
  Box bbox, cell;
  for (int a = 0; a < 3; ++a) {
    bbox.min[a] = bbox.max[a] = build_[0].p[a];
    cell.min[a] = -std::numeric_limits<float>::infinity();
    cell.max[a] = std::numeric_limits<float>::infinity();
  }
  for (const BuildPoint& b : build_)
    for (int a = 0; a < 3; ++a) {
      bbox.min[a] = std::min(bbox.min[a], b.p[a]);
      bbox.max[a] = std::max(bbox.max[a], b.p[a]);
    }
  buildNode(0, n, bbox, cell, 1);
  // The reservations above are upper bounds (box-centre splits make uneven buckets).
  nodes_.shrink_to_fit();
  leaves_.shrink_to_fit();
  layOut();
  // The scratch is as large as the points' copy in coords_: freed, not kept for a rebuild
  // (the ICP rebuilds once per target; its memory counts for as long as the tree lives).
  std::vector<BuildPoint>().swap(build_);
}

template <typename PointT>
void
ApproximateKdTree<PointT>::layOut()
{
  // Slots: each leaf's points sorted by index (the first of equally close points in a bucket
  // is then the one with the smaller index), from a multiple of kLanes, the rest of its last
  // group padded with points at infinity.
  std::size_t slots = 0;
  for (const Leaf& leaf : leaves_)
    slots += (leaf.end - leaf.begin + kLanes - 1) / kLanes * kLanes;
  coords_.assign(3 * slots, std::numeric_limits<float>::infinity());
  point_index_.assign(slots, -1);
  std::uint32_t slot = 0;
  for (Leaf& leaf : leaves_) {
    BuildPoint* const first = build_.data() + leaf.begin;
    BuildPoint* const last = build_.data() + leaf.end;
    std::sort(first, last, [](const BuildPoint& l, const BuildPoint& r) { return l.index < r.index; });
    const auto count = static_cast<std::uint32_t>(last - first);
    leaf.begin = slot;
    leaf.end = slot + count;
    for (std::uint32_t j = 0; j < count; ++j) {
      const std::uint32_t s = slot + j;
      float* const group = coords_.data() + 3 * static_cast<std::size_t>(s - s % kLanes);
      for (int a = 0; a < 3; ++a)
        group[a * kLanes + s % kLanes] = first[j].p[a];
      point_index_[s] = first[j].index;
    }
    slot += (count + kLanes - 1) / kLanes * kLanes;
  }
}

template <typename PointT>
typename ApproximateKdTree<PointT>::BuildPoint*
ApproximateKdTree<PointT>::splitPoints(BuildPoint* first, BuildPoint* last, const Box& bbox,
                                       int axis, int depth) const
{
  auto less_than = [axis](float s) {
    return [axis, s](const BuildPoint& b) { return b.p[axis] < s; };
  };
  if (split_rule_ == SplitRule::BoxCentre && depth < kd_detail::kMaxCentreSplitDepth) {
    float s = 0.5f * bbox.min[axis] + 0.5f * bbox.max[axis];
    if (!(s > bbox.min[axis]))
      s = bbox.max[axis];
    return std::partition(first, last, less_than(s));
  }
  BuildPoint* middle = first + (last - first) / 2;
  std::nth_element(first, middle, last, [axis](const BuildPoint& l, const BuildPoint& r) {
    return l.p[axis] < r.p[axis];
  });
  const float median = middle->p[axis];
  float left_max = -std::numeric_limits<float>::infinity();
  for (const BuildPoint* b = first; b != middle; ++b)
    left_max = std::max(left_max, b->p[axis]);
  if (!(left_max < median)) {
    // Points equal to the median on both sides: split them off as a group.
    middle = std::partition(first, last, less_than(median));
    if (middle == first)
      middle = std::partition(first, last, [axis, median](const BuildPoint& b) {
        return b.p[axis] <= median;
      });
  }
  return middle;
}

template <typename PointT>
void
ApproximateKdTree<PointT>::buildNode(std::uint32_t begin, std::uint32_t end, const Box& bbox,
                                     const Box& cell, int depth)
{
  const auto me = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back({0.0f, 0u});
  depth_ = std::max(depth_, depth);

  // Paper: split perpendicular to the longest side of the bounding box.
  int axis = 0;
  float extent = bbox.max[0] - bbox.min[0];
  for (int a = 1; a < 3; ++a)
    if (bbox.max[a] - bbox.min[a] > extent) {
      extent = bbox.max[a] - bbox.min[a];
      axis = a;
    }

  // A bucket; also when all points coincide (duplicates cannot be split).
  if (end - begin <= static_cast<std::uint32_t>(bucket_size_) || !(extent > 0.0f)) {
    const auto leaf = static_cast<std::uint32_t>(leaves_.size());
    leaves_.push_back({cell, begin, end});
    nodes_[me].packed = (leaf << 2) | kLeaf;
    return;
  }

  BuildPoint* const first = build_.data() + begin;
  BuildPoint* const last = build_.data() + end;
  BuildPoint* const middle = splitPoints(first, last, bbox, axis, depth);

  Box left_box, right_box;
  auto box_of = [](const BuildPoint* b, const BuildPoint* e, Box& box) {
    for (int a = 0; a < 3; ++a) {
      box.min[a] = std::numeric_limits<float>::infinity();
      box.max[a] = -std::numeric_limits<float>::infinity();
    }
    for (; b != e; ++b)
      for (int a = 0; a < 3; ++a) {
        box.min[a] = std::min(box.min[a], b->p[a]);
        box.max[a] = std::max(box.max[a], b->p[a]);
      }
  };
  box_of(first, middle, left_box);
  box_of(middle, last, right_box);

  // Split plane in the middle of the empty gap between the halves: a query in the gap descends
  // to the nearer half, which makes the approximate answer better.  left < split <= right.
  const float gap_low = left_box.max[axis];
  const float gap_high = right_box.min[axis];
  float split = 0.5f * gap_low + 0.5f * gap_high;
  if (!(split > gap_low) || split > gap_high)
    split = gap_high;
  nodes_[me].split = split;

  Box left_cell = cell, right_cell = cell;
  left_cell.max[axis] = split;
  right_cell.min[axis] = split;
  const auto mid = static_cast<std::uint32_t>(middle - build_.data());
  buildNode(begin, mid, left_box, left_cell, depth + 1);
  nodes_[me].packed = (static_cast<std::uint32_t>(nodes_.size()) << 2) |
                      static_cast<std::uint32_t>(axis);
  buildNode(mid, end, right_box, right_cell, depth + 1);
}

template <typename PointT>
template <typename ResultSet>
inline void
ApproximateKdTree<PointT>::scanLeaf(const Leaf& leaf, const float q[3], ResultSet& result) const
{
  if constexpr (std::is_same_v<ResultSet, kd_detail::NearestSet>) {
    // One candidate per bucket: its closest point.
    float d;
    std::uint32_t slot;
    nearestInLeaf(leaf, q, d, slot);
    if (d <= result.worstSqDist())
      result.addPoint(d, point_index_[slot]);
  }
  else {
    const float* const c = coords_.data() + 3 * static_cast<std::size_t>(leaf.begin);
    for (std::uint32_t j = 0; j < leaf.end - leaf.begin; ++j) {
      const float* g = c + 3 * (j - j % kLanes) + j % kLanes;
      const float dx = g[0] - q[0];
      const float dy = g[kLanes] - q[1];
      const float dz = g[2 * kLanes] - q[2];
      const float d = dx * dx + dy * dy + dz * dz;
      // Every set rejects d > worstSqDist(): testing it first keeps the common miss to one
      // predictable compare, without loading the index.
      if (d <= result.worstSqDist())
        result.addPoint(d, point_index_[leaf.begin + j]);
    }
  }
}

template <typename PointT>
template <typename ResultSet>
void
ApproximateKdTree<PointT>::searchExact(std::uint32_t node, const float q[3], float cell_dist,
                                       float off[3], ResultSet& result) const
{
  const Node nd = nodes_[node];
  const std::uint32_t kind = nd.packed & 3u;
  if (kind == kLeaf) {
    scanLeaf(leaves_[nd.packed >> 2], q, result);
    return;
  }
  const float diff = q[kind] - nd.split;
  const std::uint32_t near_child = diff < 0.0f ? node + 1 : nd.packed >> 2;
  const std::uint32_t far_child = diff < 0.0f ? nd.packed >> 2 : node + 1;
  searchExact(near_child, q, cell_dist, off, result);
  // Incremental distance from q to the far cell (Arya & Mount): replace this axis's offset.
  const float old_off = off[kind];
  const float far_dist = cell_dist - old_off * old_off + diff * diff;
  if (far_dist * kd_detail::kPruneSlack <= result.worstSqDist()) {
    off[kind] = diff;
    searchExact(far_child, q, far_dist, off, result);
    off[kind] = old_off;
  }
}

template <typename PointT>
template <typename ResultSet>
inline void
ApproximateKdTree<PointT>::search(const float q[3], KdSearchMode mode, ResultSet& result) const
{
  if (mode == SearchMode::Approximate) {
    // Paper, section 3.2: the query's bucket only, no backtracking.
    scanLeaf(leaves_[descend(q)], q, result);
    return;
  }
  float off[3] = {0.0f, 0.0f, 0.0f};
  searchExact(0, q, 0.0f, off, result);
}

template <typename PointT>
bool
ApproximateKdTree<PointT>::nearestExact(const float q[3], float max_sq, int& index, float& sq_dist) const
{
  kd_detail::NearestSet result(max_sq);
  search(q, SearchMode::Exact, result);
  if (!result.found())
    return false;
  index = result.best_index;
  sq_dist = result.best_d;
  return true;
}

template <typename PointT>
int
ApproximateKdTree<PointT>::nearestKSearch(const PointT& point, int k,
                                          const KdSearchParams& params, pcl::Indices& k_indices,
                                          std::vector<float>& k_sqr_distances) const
{
  if (k == 1) { // the ICP case: no set, no reallocation of the caller's size-1 vectors
    int index;
    float d;
    if (nearest(point, params, index, d)) {
      k_indices.resize(1);
      k_sqr_distances.resize(1);
      k_indices[0] = index;
      k_sqr_distances[0] = d;
      return 1;
    }
    k_indices.clear();
    k_sqr_distances.clear();
    return 0;
  }
  float q[3];
  if (k <= 0 || nodes_.empty() || !kd_detail::loadFinite(point, q)) {
    k_indices.clear();
    k_sqr_distances.clear();
    return 0;
  }
  const float max_sq = kd_detail::squaredBound(params.max_distance);
  if (params.mode == SearchMode::Approximate) {
    // The set is sized by the bucket: no more candidates exist.
    const Leaf& leaf = leaves_[descend(q)];
    kd_detail::KnnSet result(std::min<std::size_t>(k, leaf.end - leaf.begin), max_sq,
                             k_indices, k_sqr_distances);
    scanLeaf(leaf, q, result);
    return result.finish();
  }
  kd_detail::KnnSet result(std::min<std::size_t>(k, size()), max_sq, k_indices,
                           k_sqr_distances);
  search(q, SearchMode::Exact, result);
  return result.finish();
}

template <typename PointT>
int
ApproximateKdTree<PointT>::radiusSearch(const PointT& point, double radius,
                                        const KdSearchParams& params, pcl::Indices& k_indices,
                                        std::vector<float>& k_sqr_distances,
                                        unsigned int max_nn) const
{
  k_indices.clear();
  k_sqr_distances.clear();
  float q[3];
  if (!(radius >= 0.0) || nodes_.empty() || !kd_detail::loadFinite(point, q))
    return 0;
  const double sq_radius_d = radius * radius;
  const float sq_radius =
      std::min(kd_detail::squaredBound(params.max_distance),
               sq_radius_d > std::numeric_limits<float>::max()
                   ? std::numeric_limits<float>::infinity()
                   : static_cast<float>(sq_radius_d));
  if (params.mode == SearchMode::Approximate) {
    // The bucket's points within the radius, as a bounded kNN set (always sorted).
    const Leaf& leaf = leaves_[descend(q)];
    std::size_t k = leaf.end - leaf.begin;
    if (max_nn > 0)
      k = std::min<std::size_t>(k, max_nn);
    kd_detail::KnnSet result(k, sq_radius, k_indices, k_sqr_distances);
    scanLeaf(leaf, q, result);
    return result.finish();
  }
  if (max_nn > 0 && max_nn < size()) { // only the max_nn closest: a bounded kNN search
    kd_detail::KnnSet result(max_nn, sq_radius, k_indices, k_sqr_distances);
    search(q, SearchMode::Exact, result);
    return result.finish();
  }
  kd_detail::RadiusSet result{sq_radius, k_indices, k_sqr_distances};
  search(q, SearchMode::Exact, result);
  if (sorted_results_ && k_indices.size() > 1)
    kd_detail::sortByDistance(k_indices, k_sqr_distances);
  return static_cast<int>(k_indices.size());
}

template <typename PointT>
int
ApproximateKdTree<PointT>::getLeafOf(const PointT& query) const
{
  float q[3];
  if (nodes_.empty() || !kd_detail::loadFinite(query, q))
    return -1;
  return static_cast<int>(descend(q));
}

template <typename PointT>
pcl::Indices
ApproximateKdTree<PointT>::getLeafIndices(int leaf) const
{
  if (leaf < 0 || leaf >= getNumLeaves())
    throw InputError("ApproximateKdTree::getLeafIndices: leaf " + std::to_string(leaf) +
                     " out of range (tree has " + std::to_string(getNumLeaves()) + " leaves)");
  const Leaf& l = leaves_[leaf];
  return pcl::Indices(point_index_.begin() + l.begin, point_index_.begin() + l.end);
}

template <typename PointT>
typename ApproximateKdTree<PointT>::Box
ApproximateKdTree<PointT>::getLeafCell(int leaf) const
{
  if (leaf < 0 || leaf >= getNumLeaves())
    throw InputError("ApproximateKdTree::getLeafCell: leaf " + std::to_string(leaf) +
                     " out of range (tree has " + std::to_string(getNumLeaves()) + " leaves)");
  return leaves_[leaf].cell;
}

} // namespace pcl_semantic

#define PCL_SEMANTIC_INSTANTIATE_ApproximateKdTree(T)                                          \
  template class pcl_semantic::ApproximateKdTree<T>;
