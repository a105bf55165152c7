#pragma once
/// \file approximate_kd_tree.h
/// The paper's optimized, approximate kd-tree (section 3.2) as a drop-in pcl::search::KdTree.

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/search/kd_search_params.h>

namespace pcl_semantic
{
namespace kd_detail
{
template <typename PointT>
inline bool
loadFinite(const PointT& p, float q[3])
{
  q[0] = p.x;
  q[1] = p.y;
  q[2] = p.z;
  return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
}

/// The squared max distance as every query compares it: float, +infinity when the square
/// overflows; -infinity (nothing passes) for a negative or NaN max distance.
inline float
squaredBound(float max_distance)
{
  if (!(max_distance >= 0.0f))
    return -std::numeric_limits<float>::infinity();
  const double sq = static_cast<double>(max_distance) * max_distance;
  return sq > std::numeric_limits<float>::max() ? std::numeric_limits<float>::infinity()
                                                : static_cast<float>(sq);
}
} // namespace kd_detail

/// Where an inner node splits its points (always perpendicular to the longest side of the
/// node's bounding box, as in the paper).
enum class KdSplitRule
{
  /// At the median point: a balanced tree, every bucket holds between half and all of the
  /// bucket size.
  Median,
  /// At the centre of the bounding box (3DTK's choice): cheaper to build, cells closer to
  /// cubes, unbalanced on uneven density.  Falls back to the median below depth 40, so the
  /// depth stays bounded on any input.
  BoxCentre
};

/// An optimized kd-tree for ICP correspondence search, with the paper's approximate query.
///
/// A pcl::search::KdTree subclass, so it plugs into pcl::Registration::setSearchMethodTarget
/// and pcl::registration::CorrespondenceEstimation unchanged; it never builds the base class's
/// FLANN index.  Built once per target: each inner node splits perpendicular to the longest side
/// of its points' bounding box; the split plane is put in the middle of the gap between the two
/// halves.  Storage is contiguous: a flat array of 8-byte nodes (left child follows its parent),
/// a leaf array, and the points' coordinates copied in leaf order next to their original indices,
/// each bucket sorted by index and stored in groups of 4 (x0..x3, y0..y3, z0..z3, padded), so
/// the nearest-point scan of a bucket is a branch-free 4-wide loop.
///
/// Conventions of all queries:
/// - Returned indices are into the cloud given to setInputCloud (not into its indices).
/// - Squared distances; a point at exactly the max distance / radius is included; nothing
///   farther than the max distance is returned.
/// - Ties (equal squared distance) go to the smaller index, so answers do not depend on the
///   tree layout.
/// - Non-finite cloud points (and indices pointing at them) are left out of the tree; a
///   non-finite query finds nothing.
/// - An empty tree (empty cloud, all points NaN, empty indices) finds nothing: 0 results.
/// - Approximate mode: the candidates are the points of the bucket the query falls into, so
///   nearestKSearch returns the k closest points *of that bucket* (fewer if the bucket is
///   smaller than k) and radiusSearch the bucket's points within the radius.  Exact mode
///   searches the whole tree.
/// - All const query methods are safe to call from several threads at once.
///
/// Immutable after setInputCloud: every query of this library takes its mode and max distance
/// as a KdSearchParams argument, so one tree serves threads and ICP iterations with different
/// parameters.  Only PCL's parameter-less nearestKSearch / radiusSearch overrides read the
/// defaults set by setSearchMode / setMaxDistance.
///
/// setPointRepresentation and setEpsilon of the base class do not affect this tree (it always
/// uses x, y, z).
template <typename PointT>
class ApproximateKdTree : public pcl::search::KdTree<PointT>
{
public:
  using Base = pcl::search::KdTree<PointT>;
  using PointCloud = typename Base::PointCloud;
  using PointCloudConstPtr = typename Base::PointCloudConstPtr;
  using IndicesConstPtr = pcl::IndicesConstPtr;
  using Ptr = std::shared_ptr<ApproximateKdTree<PointT>>;
  using ConstPtr = std::shared_ptr<const ApproximateKdTree<PointT>>;
  using SearchMode = KdSearchMode;
  using SplitRule = KdSplitRule;

  using Base::getIndices;
  using Base::getInputCloud;
  using Base::nearestKSearch; // keep the base class's (cloud, index) and batch overloads
  using Base::radiusSearch;

  /// Points per leaf bucket and split rule, chosen with bench_kdtree's sweep on two simulated
  /// 43440-point corridor scans: box-centre splits build about 3x faster than median splits,
  /// answer exact queries faster and approximate ones better (more answers exact, smaller
  /// extra distance; PCL's ICP with approximate search ends nearer the truth).  Bucket 10 (the
  /// paper's authors' value too): as fast approximate queries as 8, faster exact ones, 74 % of
  /// the approximate answers within 0.15 m exact (8: 72 %, 4: 64 %); 16 and 32 are more exact
  /// but slower.
  static constexpr int kDefaultBucketSize = 10;
  static constexpr KdSplitRule kDefaultSplitRule = KdSplitRule::BoxCentre;

  /// Axis-aligned box; for a leaf cell the outer sides may be +-infinity.
  struct Box
  {
    float min[3];
    float max[3];
  };

  /// `mode`: the default of the PCL interface only (setSearchMode); `sorted`: radiusSearch
  /// results sorted (pcl::search::Search::setSortedResults).
  explicit ApproximateKdTree(SearchMode mode = SearchMode::Approximate, bool sorted = true);
  ~ApproximateKdTree() override = default;

  /// Builds the tree over `cloud` (or over `indices` of it).  Throws InputError for a null
  /// cloud or an index outside the cloud.  Does not build the base class's FLANN tree.
  void
  setInputCloud(const PointCloudConstPtr& cloud,
                const IndicesConstPtr& indices = IndicesConstPtr()) override;

  // ---- queries: per-call parameters (mode, max distance); the tree is not changed ----

  /// The single nearest neighbour in params.mode within params.max_distance, without
  /// allocating.  Returns false (index = -1, sq_dist untouched) when nothing is found.
  /// (Defined here, like nearestHinted: the ICP's per-query path, inlined into callers.)
  bool
  nearest(const PointT& query, const KdSearchParams& params, int& index, float& sq_dist) const
  {
    float q[3];
    index = -1;
    if (nodes_.empty() || !kd_detail::loadFinite(query, q))
      return false;
    const float max_sq = kd_detail::squaredBound(params.max_distance);
    if (params.mode == KdSearchMode::Exact)
      return nearestExact(q, max_sq, index, sq_dist);
    // Paper, section 3.2: the query's bucket only, no backtracking.
    float d;
    std::uint32_t slot;
    nearestInLeaf(leaves_[descend(q)], q, d, slot);
    if (!(d <= max_sq))
      return false;
    index = point_index_[slot];
    sq_dist = d;
    return true;
  }

  /// The paper's approximate nearest neighbour through a per-query cache for ICP: the caller
  /// keeps one KdNearestHint per query point between iterations (start with a default one).
  /// If the moved query still lies in the leaf of its last descent, that bucket is scanned
  /// without a descent (cache_hit = true); if it also lies inside the ball about the position
  /// where the bucket was last scanned, inside which the scanned closest point stays the
  /// closest (radius: half the gap between the closest and the second closest point's
  /// distance, at most the distance to the cell's sides, less a margin for float rounding),
  /// only its distance to that point is computed. Always the same answer and squared distance
  /// as nearest() in Approximate mode: params.mode is ignored (ask nearest() for exact
  /// answers), params.max_distance applies. A hint made by another tree (or a rebuild of this
  /// one) is a miss. Returns the index into the cloud, or -1 (nothing within the max distance,
  /// empty tree or non-finite query; the hint is still updated when the query is finite).
  int
  nearestHinted(const PointT& query, const KdSearchParams& params, KdNearestHint& hint, float& sq_dist,
                bool& cache_hit) const
  {
    float q[3];
    cache_hit = false;
    if (nodes_.empty() || !kd_detail::loadFinite(query, q))
      return -1;
    const float max_sq = kd_detail::squaredBound(params.max_distance);
    if (hint.tree != tree_id_) {
      hint = KdNearestHint();
      hint.tree = tree_id_;
    }
    else if (hint.radius_sq > 0.f) {
      const float dx = q[0] - hint.center[0], dy = q[1] - hint.center[1], dz = q[2] - hint.center[2];
      if (dx * dx + dy * dy + dz * dz < hint.radius_sq) {
        cache_hit = true;
        const float d = slotDistance(hint.slot, q);
        if (!(d <= max_sq))
          return -1;
        sq_dist = d;
        return point_index_[hint.slot];
      }
    }
    std::uint32_t leaf;
    if (static_cast<unsigned>(hint.leaf) < leaves_.size()) {
      const Box& c = leaves_[hint.leaf].cell;
      cache_hit = (q[0] >= c.min[0]) & (q[0] < c.max[0]) & (q[1] >= c.min[1]) & (q[1] < c.max[1]) &
                  (q[2] >= c.min[2]) & (q[2] < c.max[2]);
    }
    if (cache_hit)
      leaf = static_cast<std::uint32_t>(hint.leaf);
    else {
      leaf = descend(q);
      hint.leaf = static_cast<int>(leaf);
    }
    float d, second;
    std::uint32_t slot;
    nearestInLeaf(leaves_[leaf], q, d, slot, &second);
    setBall(hint, leaves_[leaf].cell, q, d, second, slot);
    if (!(d <= max_sq))
      return -1;
    sq_dist = d;
    return point_index_[slot];
  }

  /// The k nearest neighbours (mode-dependent, see the class comment) within
  /// params.max_distance, sorted by distance.  Returns the number found; k_indices /
  /// k_sqr_distances are resized to it.  k <= 0 finds 0.
  int
  nearestKSearch(const PointT& query, int k, const KdSearchParams& params,
                 pcl::Indices& k_indices, std::vector<float>& k_sqr_distances) const;

  /// All neighbours within `radius` and within params.max_distance, whichever is smaller;
  /// mode-dependent, see the class comment.  max_nn > 0 keeps only the max_nn closest.
  /// Sorted by distance unless setSortedResults(false) (a build setting of the tree).
  /// Returns the number found.
  int
  radiusSearch(const PointT& query, double radius, const KdSearchParams& params,
               pcl::Indices& k_indices, std::vector<float>& k_sqr_distances,
               unsigned int max_nn = 0) const;

  // ---- pcl::search::KdTree interface: the queries above with the tree's default params ----

  /// nearestKSearch with getDefaultParams().  When used inside pcl::Registration keep the
  /// default max distance infinite: PCL's CorrespondenceEstimation reads the first result
  /// without checking the count.
  int
  nearestKSearch(const PointT& point, int k, pcl::Indices& k_indices,
                 std::vector<float>& k_sqr_distances) const override
  {
    return nearestKSearch(point, k, default_params_, k_indices, k_sqr_distances);
  }

  /// radiusSearch with getDefaultParams().
  int
  radiusSearch(const PointT& point, double radius, pcl::Indices& k_indices,
               std::vector<float>& k_sqr_distances, unsigned int max_nn = 0) const override
  {
    return radiusSearch(point, radius, default_params_, k_indices, k_sqr_distances, max_nn);
  }

  /// Defaults of the PCL interface ONLY: the mode and max distance of the two overrides above,
  /// which PCL (pcl::Registration, CorrespondenceEstimation) calls without parameters.  The
  /// queries taking a KdSearchParams ignore them.  Set them before handing the tree to PCL,
  /// not while other threads query it.
  void
  setSearchMode(SearchMode mode) { default_params_.mode = mode; }
  SearchMode
  getSearchMode() const { return default_params_.mode; }
  /// Default max distance of the PCL interface (metres, > 0; +infinity = no limit, the
  /// default).  Throws InputError for <= 0 or NaN.
  void
  setMaxDistance(float max_distance);
  float
  getMaxDistance() const { return default_params_.max_distance; }
  const KdSearchParams&
  getDefaultParams() const { return default_params_; }

  // ---- deprecated (remaining caller: bench/bench_real_pairs.cpp) ----

  /// Deprecated: use the KdSearchParams overload.  Reads the PCL-interface defaults above.
  bool
  nearest(const PointT& query, int& index, float& sq_dist) const
  {
    return nearest(query, default_params_, index, sq_dist);
  }

  /// Maximum points per leaf bucket (>= 1; more only where points coincide).  Rebuilds the
  /// tree if the value changes and a cloud is set.
  void
  setBucketSize(int bucket_size);
  int
  getBucketSize() const { return bucket_size_; }

  /// Rebuilds the tree if the value changes and a cloud is set.
  void
  setSplitRule(SplitRule rule);
  SplitRule
  getSplitRule() const { return split_rule_; }

  // ---- introspection (tests, benchmarks) ----

  /// Number of points in the tree (finite points of the input / of its indices).
  std::size_t
  size() const { return num_points_; }
  bool
  empty() const { return num_points_ == 0; }
  int
  getNumLeaves() const { return static_cast<int>(leaves_.size()); }
  int
  getNumNodes() const { return static_cast<int>(nodes_.size()); }
  /// Levels from the root to the deepest leaf (a single leaf tree has depth 1, empty 0).
  int
  getDepth() const { return depth_; }

  /// Bytes the tree keeps for its points (nodes, leaves, coordinates, indices; capacity, not
  /// size), not counting the cloud or the index list given to setInputCloud.  About 26 bytes
  /// per point with the default bucket and split rule.
  std::size_t
  getMemoryBytes() const
  {
    return nodes_.capacity() * sizeof(Node) + leaves_.capacity() * sizeof(Leaf) +
           coords_.capacity() * sizeof(float) + point_index_.capacity() * sizeof(int) +
           build_.capacity() * sizeof(BuildPoint);
  }

  /// The leaf the query descends to (its bucket), or -1 for an empty tree / non-finite query.
  int
  getLeafOf(const PointT& query) const;
  /// Indices (into the cloud) of the points in a leaf's bucket.  Throws InputError if `leaf`
  /// is out of range.
  pcl::Indices
  getLeafIndices(int leaf) const;
  /// The leaf's cell: the region of space whose queries descend to it (min inclusive, max
  /// exclusive; outer sides infinite).  Throws InputError if `leaf` is out of range.
  Box
  getLeafCell(int leaf) const;

protected:
  using Base::indices_;
  using Base::input_;
  using Base::sorted_results_;

private:
  /// Inner node: split plane `split` on axis `kind` (0..2), left child at this index + 1, right
  /// child at `child`.  Leaf: kind == kLeaf, `child` = leaf number.
  struct Node
  {
    float split;
    std::uint32_t packed; // (child << 2) | kind
  };
  static constexpr std::uint32_t kLeaf = 3;

  struct Leaf
  {
    Box cell;
    /// Slots [begin, end) of the leaf-ordered arrays (while building: the range of build_).
    /// begin is a multiple of 4; the slots up to the next multiple of 4 are padding.
    std::uint32_t begin;
    std::uint32_t end;
  };
  /// Slots per group of the coordinate array: x of 4 slots, then y, then z.
  static constexpr std::uint32_t kLanes = 4;

  struct BuildPoint
  {
    float p[3];
    int index;
  };

  void
  rebuild();
  void
  buildNode(std::uint32_t begin, std::uint32_t end, const Box& bbox, const Box& cell, int depth);
  /// Partitions [first, last) by the split rule along `axis`; returns the first right point.
  BuildPoint*
  splitPoints(BuildPoint* first, BuildPoint* last, const Box& bbox, int axis, int depth) const;

  /// Leaf number for a finite query (tree not empty).
  std::uint32_t
  descend(const float q[3]) const
  {
    const Node* const nodes = nodes_.data();
    std::uint32_t n = 0;
    for (;;) {
      const Node node = nodes[n];
      const std::uint32_t kind = node.packed & 3u;
      if (kind == kLeaf)
        return node.packed >> 2;
      n = q[kind] < node.split ? n + 1 : node.packed >> 2;
    }
  }
  /// Lays the points out leaf by leaf (sorted by index, groups of kLanes) after buildNode.
  void
  layOut();
  /// The closest point of a leaf (smallest index on ties): its slot and squared distance.
  /// `second`: if given, the smallest squared distance of the other slots (the best distance
  /// again when two slots tie; +infinity for a single point).
  void
  nearestInLeaf(const Leaf& leaf, const float q[3], float& best_d, std::uint32_t& best_slot,
                float* second = nullptr) const
  {
    // The lexicographically smallest (squared distance, slot) of the bucket; slots are in index
    // order, so ties go to the smaller index.  Padding slots are at +infinity, after the points:
    // they never win.  The distance is the same float expression as in scanLeaf.
    const float* c = coords_.data() + 3 * static_cast<std::size_t>(leaf.begin);
    const std::uint32_t groups = (leaf.end - leaf.begin + kLanes - 1) / kLanes;
#ifdef __SSE2__
    const __m128 qx = _mm_set1_ps(q[0]), qy = _mm_set1_ps(q[1]), qz = _mm_set1_ps(q[2]);
    __m128 best = _mm_set1_ps(std::numeric_limits<float>::infinity()), next = best;
    __m128i slot = _mm_setr_epi32(0, 1, 2, 3), current = slot;
    const __m128i step = _mm_set1_epi32(static_cast<int>(kLanes));
    for (std::uint32_t g = 0; g < groups; ++g, c += 3 * kLanes) {
      const __m128 dx = _mm_sub_ps(_mm_loadu_ps(c), qx);
      const __m128 dy = _mm_sub_ps(_mm_loadu_ps(c + kLanes), qy);
      const __m128 dz = _mm_sub_ps(_mm_loadu_ps(c + 2 * kLanes), qz);
      const __m128 d = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
      const __m128i closer = _mm_castps_si128(_mm_cmplt_ps(d, best)); // the earlier group wins ties
      if (second)
        next = _mm_min_ps(next, _mm_max_ps(d, best)); // the lane's second smallest
      best = _mm_min_ps(d, best);
      slot = _mm_or_si128(_mm_and_si128(closer, current), _mm_andnot_si128(closer, slot));
      current = _mm_add_epi32(current, step);
    }
    // The smallest distance of the 4 lanes, then the smallest slot among the lanes that have it
    // (usually one).
    __m128 m = _mm_min_ps(best, _mm_shuffle_ps(best, best, _MM_SHUFFLE(1, 0, 3, 2)));
    m = _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
    unsigned lanes = static_cast<unsigned>(_mm_movemask_ps(_mm_cmpeq_ps(best, m)));
    alignas(16) std::int32_t slots[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(slots), slot);
    std::int32_t s = INT_MAX;
    for (int l = 0; l < 4; ++l)
      s = (lanes >> l & 1u) && slots[l] < s ? slots[l] : s;
    best_d = _mm_cvtss_f32(m);
    best_slot = leaf.begin + static_cast<std::uint32_t>(s);
    if (second) {
      // The other lanes' best and every lane's second best.
      alignas(16) float lane_best[4], lane_next[4];
      _mm_store_ps(lane_best, best);
      _mm_store_ps(lane_next, next);
      float other = std::numeric_limits<float>::infinity();
      for (int l = 0; l < 4; ++l) {
        other = lane_next[l] < other ? lane_next[l] : other;
        if (slots[l] != s)
          other = lane_best[l] < other ? lane_best[l] : other;
      }
      *second = other;
    }
#else
    best_d = std::numeric_limits<float>::infinity();
    float next = best_d;
    std::uint32_t best_j = 0;
    for (std::uint32_t j = 0; j < groups * kLanes; ++j) {
      const float* g = c + 3 * (j - j % kLanes) + j % kLanes;
      const float dx = g[0] - q[0];
      const float dy = g[kLanes] - q[1];
      const float dz = g[2 * kLanes] - q[2];
      const float d = dx * dx + dy * dy + dz * dz;
      next = d < best_d ? best_d : (d < next ? d : next);
      best_j = d < best_d ? j : best_j;
      best_d = d < best_d ? d : best_d;
    }
    best_slot = leaf.begin + best_j;
    if (second)
      *second = next;
#endif
  }
  /// The squared distance of the point in `slot` to `q`, the same float expression as
  /// nearestInLeaf's.
  float
  slotDistance(std::uint32_t slot, const float q[3]) const
  {
    const float* const c = coords_.data() + 3 * static_cast<std::size_t>(slot - slot % kLanes) + slot % kLanes;
#ifdef __SSE2__
    const __m128 dx = _mm_sub_ps(_mm_set_ss(c[0]), _mm_set_ss(q[0]));
    const __m128 dy = _mm_sub_ps(_mm_set_ss(c[kLanes]), _mm_set_ss(q[1]));
    const __m128 dz = _mm_sub_ps(_mm_set_ss(c[2 * kLanes]), _mm_set_ss(q[2]));
    return _mm_cvtss_f32(_mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz)));
#else
    const float dx = c[0] - q[0];
    const float dy = c[kLanes] - q[1];
    const float dz = c[2 * kLanes] - q[2];
    return dx * dx + dy * dy + dz * dz;
#endif
  }
  /// The ball of nearestHinted after a scan at q in a leaf of `cell`: closest point `slot` at
  /// squared distance d, the next at `second`.
  void
  setBall(KdNearestHint& hint, const Box& cell, const float q[3], float d, float second, std::uint32_t slot) const;
  /// Exact nearest for a finite query (tree not empty).
  bool
  nearestExact(const float q[3], float max_sq, int& index, float& sq_dist) const;

  // The searches, templated on their result set (kd_detail::NearestSet, KnnSet, RadiusSet in
  // impl/approximate_kd_tree.hpp): a result set gives the current pruning bound,
  // worstSqDist(), and takes candidates, addPoint(sq_dist, index).

  /// Offers every point of a leaf's bucket to the result set.
  template <typename ResultSet>
  void
  scanLeaf(const Leaf& leaf, const float q[3], ResultSet& result) const;
  /// Approximate mode: the query's bucket; exact mode: searchExact from the root.
  template <typename ResultSet>
  void
  search(const float q[3], KdSearchMode mode, ResultSet& result) const;
  /// Exact search below `node`, whose cell is `cell_dist` (squared) from q; off[a] is q's
  /// offset from the cell along axis a (0 inside).  Visits the nearer child first.
  template <typename ResultSet>
  void
  searchExact(std::uint32_t node, const float q[3], float cell_dist, float off[3],
              ResultSet& result) const;

  KdSearchParams default_params_; ///< of the PCL interface only, see setSearchMode
  SplitRule split_rule_ = kDefaultSplitRule;
  int bucket_size_ = kDefaultBucketSize;

  std::vector<Node> nodes_;
  std::vector<Leaf> leaves_;
  /// Coordinates in leaf order, by groups of kLanes slots: x of the group's 4 slots, y, z.
  /// Padding slots are at +infinity (never the closest), index -1.
  std::vector<float> coords_;
  std::vector<int> point_index_;   ///< index into the input cloud, per slot
  std::size_t num_points_ = 0;
  std::vector<BuildPoint> build_;  ///< scratch of rebuild(), empty between builds
  int depth_ = 0;
  std::uint32_t tree_id_ = 0;      ///< unique per build (KdNearestHint::tree), 0 before any
};

template <typename PointT>
inline void
ApproximateKdTree<PointT>::setBall(KdNearestHint& hint, const Box& cell, const float q[3], float d, float second,
                                   std::uint32_t slot) const
{
  hint.radius_sq = -1.f;
  if (!(d < second) || !std::isfinite(d))
    return; // a tie (or nothing): no ball
  // A float squared distance errs by less than 4e-7 of itself, so with S = √D at the center the
  // closest point stays the closest (in float) within (S₂ − (1 + 1e-6) S₁) / (2 + 1e-6) of it,
  // S₁ rounded up and S₂ down by 1e-6 (and 1e-12 m, for distances near float underflow).
  const double s1 = std::sqrt(static_cast<double>(d)) * (1.0 + 1e-6) + 1e-12;
  const double s2 = std::isfinite(second) ? std::sqrt(static_cast<double>(second)) * (1.0 - 1e-6) - 1e-12
                                          : std::numeric_limits<double>::infinity();
  double radius = (s2 - (1.0 + 1e-6) * s1) / (2.0 + 1e-6);
  // ... and the query stays inside the cell (min inclusive, max exclusive).
  for (int a = 0; a < 3; ++a) {
    const double qa = q[a];
    radius = std::min(radius, (qa - static_cast<double>(cell.min[a])) * (1.0 - 1e-9));
    radius = std::min(radius, (static_cast<double>(cell.max[a]) - qa) * (1.0 - 1e-9));
  }
  if (!(radius > 1e-12))
    return;
  // Squared and shrunk, so that the float test |q' − center|² < radius_sq (which errs by less
  // than 4e-7) only passes for q' closer than `radius`.
  hint.radius_sq = static_cast<float>(radius * radius * (1.0 - 1e-5));
  for (int a = 0; a < 3; ++a)
    hint.center[a] = q[a];
  hint.slot = slot;
}

} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/search/impl/approximate_kd_tree.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternApproximateKdTree(T) extern template class pcl_semantic::ApproximateKdTree<T>;
PCL_INSTANTIATE(ExternApproximateKdTree, PCL_SEMANTIC_XYZ_POINT_TYPES)
#endif
