#pragma once

#include <pcl_semantic/common/detail/thread_budget.h>
#include <pcl_semantic/common/detail/takes_part.h>
#include <pcl_semantic/registration/detail/same_label_pairing.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
namespace pairing_detail
{
inline int
threadsFor(const PairingQuery& query)
{
#ifdef _OPENMP
  return threadsToUse(query.threads); // 0: OpenMP's, less the cores other processes keep busy
#else
  return 1;
#endif
}

/// Fewer points than this per thread are paired by fewer threads (a parallel region costs
/// more than it saves on a few hundred queries).
constexpr int kMinPointsPerThread = 1024;

/// What one thread's range of a pass found, besides its pairs.
struct Counts
{
  std::size_t pairs = 0; ///< written from the start of the range
  std::size_t queries = 0, hits = 0;
  std::array<std::size_t, kNumLabels> per_label{};
};

/// The tree of each SemanticLabel value, looked up once per range; other labels each time.
template <typename Tree, typename TreeFor>
class LabelTrees
{
public:
  explicit LabelTrees(const TreeFor& tree_for) : tree_for_(tree_for) {}
  const Tree*
  operator()(std::uint32_t label)
  {
    if (label >= kNumLabels)
      return tree_for_(label);
    if (!looked_up_[label]) {
      trees_[label] = tree_for_(label);
      looked_up_[label] = true;
    }
    return trees_[label];
  }

private:
  const TreeFor& tree_for_;
  const Tree* trees_[kNumLabels] = {};
  bool looked_up_[kNumLabels] = {};
};

/// Pairs entries [begin, end) of the points (query.indices, or all) into `out`, in order:
/// each point that takes part, moved by (rotation, translation), with the nearest point of
/// its label's tree within d_max (through its cache entry when query.nearest_hints).
template <typename PointT, typename Tree, typename TreeFor>
Counts
pairRange(const TreeFor& tree_for, const pcl::PointCloud<PointT>& source, const Eigen::Matrix3f& rotation,
          const Eigen::Vector3f& translation, const PairingQuery& query, const pcl::PointCloud<PointT>* labels,
          int begin, int end, pcl::Correspondence* out)
{
  const KdSearchParams params = query.searchParams();
  const float max_sq_dist = query.maxSquaredDistance();
  std::vector<KdNearestHint>* hints = query.nearest_hints;
  LabelTrees<Tree, TreeFor> tree_of(tree_for);
  Counts c;
  pcl::Correspondence* next = out; // written through a pointer: no emplace_back call per pair
  for (int i = begin; i < end; ++i) {
    const int s = query.indices ? (*query.indices)[i] : i;
    const PointT& p = source[s];
    const std::uint32_t label = labels ? (*labels)[s].label : p.label;
    if (!takesPart(p, label, query.match_artefacts))
      continue;
    const Tree* tree = tree_of(label);
    if (!tree)
      continue; // its label is absent from the target (policy Skip)
    PointT moved = p;
    moved.getVector3fMap() = rotation * moved.getVector3fMap() + translation;
    int found = -1;
    float sq_dist = 0.f;
    if (hints) {
      bool hit = false;
      found = tree->nearestHinted(moved, params, (*hints)[i], sq_dist, hit);
      ++c.queries;
      c.hits += hit ? 1 : 0;
    }
    else if (!tree->nearest(moved, params, found, sq_dist))
      found = -1;
    if (found < 0 || sq_dist > max_sq_dist)
      continue;
    next->index_query = s;
    next->index_match = found;
    next->distance = sq_dist;
    ++next;
    if (label < kNumLabels)
      ++c.per_label[label];
  }
  c.pairs = static_cast<std::size_t>(next - out);
  return c;
}

/// Moves the ranges' pairs together, in order (range t starts at `range_begin(t)`), and adds
/// up their counts.
template <typename RangeBegin>
void
closeGaps(const std::vector<Counts>& counts, const RangeBegin& range_begin, LabelPairs& result)
{
  std::size_t kept = counts[0].pairs;
  for (std::size_t t = 1; t < counts.size(); ++t) {
    const auto first = result.pairs.begin() + range_begin(static_cast<int>(t));
    // kept <= begin: a move down, in order.
    std::move(first, first + static_cast<std::ptrdiff_t>(counts[t].pairs), result.pairs.begin() + kept);
    kept += counts[t].pairs;
  }
  result.pairs.resize(kept);
  for (const Counts& c : counts) {
    result.cache_queries += c.queries;
    result.cache_hits += c.hits;
    for (std::size_t l = 0; l < kNumLabels; ++l)
      result.per_label[l] += c.per_label[l];
  }
}
} // namespace pairing_detail

template <typename PointT>
template <typename TreeFor>
LabelPairs
SameLabelPairing<PointT>::pair(const TreeFor& tree_for, const Cloud& source, const Eigen::Matrix4f& pose,
                               const PairingQuery& query, const Cloud* labels)
{
  const int n = static_cast<int>(query.indices ? query.indices->size() : source.size());
  if (query.nearest_hints && query.nearest_hints->size() != static_cast<std::size_t>(n))
    query.nearest_hints->assign(n, KdNearestHint());
  const Eigen::Matrix3f rotation = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3f translation = pose.topRightCorner<3, 1>();

  // Each thread pairs one contiguous range of the points, in order, into the same range of
  // the result; the ranges are then moved together, so the pairs are in source order whatever
  // the thread count, with no buffer beside the result.
  int threads = pairing_detail::threadsFor(query);
  threads = std::max(1, std::min(threads, n / pairing_detail::kMinPointsPerThread));
  LabelPairs result;
  result.pairs.resize(n);
  std::vector<pairing_detail::Counts> counts(threads);
  auto range_begin = [&](int t) { return static_cast<int>(static_cast<long long>(n) * t / threads); };
  auto pass = [&](int t) {
    counts[t] = pairing_detail::pairRange<PointT, Tree>(tree_for, source, rotation, translation, query, labels,
                                                        range_begin(t), range_begin(t + 1),
                                                        result.pairs.data() + range_begin(t));
  };
  if (threads == 1)
    pass(0);
  else {
#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (int t = 0; t < threads; ++t)
      pass(t);
  }
  pairing_detail::closeGaps(counts, range_begin, result);
  return result;
}

template <typename PointT>
template <typename TreeFor>
pcl::Indices
SameLabelPairing<PointT>::select(const TreeFor& tree_for, const Cloud& source, const PairingQuery& query,
                                 const Cloud* labels)
{
  pcl::Indices selected;
  const std::size_t n = query.indices ? query.indices->size() : source.size();
  selected.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const pcl::index_t s = query.indices ? (*query.indices)[i] : static_cast<pcl::index_t>(i);
    const std::uint32_t label = labels ? (*labels)[s].label : source[s].label;
    if (takesPart(source[s], label, query.match_artefacts) && tree_for(label))
      selected.push_back(s);
  }
  return selected;
}

template <typename PointT>
LabelPairs
SameLabelPairing<PointT>::pairSameLabel(const Forest& forest, const Cloud& source, const Eigen::Matrix4f& pose,
                                        const PairingQuery& query, const Cloud* labels)
{
  return pair([&forest](std::uint32_t label) { return forest.getTree(label); }, source, pose, query, labels);
}

template <typename PointT>
LabelPairs
SameLabelPairing<PointT>::pairClosest(const Tree& tree, const Cloud& source, const Eigen::Matrix4f& pose,
                                      const PairingQuery& query)
{
  return pair([&tree](std::uint32_t) { return &tree; }, source, pose, query, nullptr);
}

template <typename PointT>
pcl::Indices
SameLabelPairing<PointT>::pairable(const Forest& forest, const Cloud& source, const PairingQuery& query,
                                   const Cloud* labels)
{
  return select([&forest](std::uint32_t label) { return forest.getTree(label); }, source, query, labels);
}

template <typename PointT>
pcl::Indices
SameLabelPairing<PointT>::pairable(const Tree& tree, const Cloud& source, const PairingQuery& query)
{
  return select([&tree](std::uint32_t) { return &tree; }, source, query, nullptr);
}
} // namespace pcl_semantic
