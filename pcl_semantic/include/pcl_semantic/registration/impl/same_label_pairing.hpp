#pragma once

#include <pcl_semantic/common/thread_budget.h>
#include <pcl_semantic/registration/same_label_pairing.h>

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
/// Finite, and not on the robot unless artefacts are matched.
template <typename PointT>
inline bool
takesPart(const PointT& p, std::uint32_t label, bool match_artefacts)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
         (match_artefacts || label != static_cast<std::uint32_t>(SemanticLabel::Artefact));
}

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

} // namespace pairing_detail

template <typename PointT>
template <typename TreeFor>
LabelPairs
SameLabelPairing<PointT>::pair(const TreeFor& tree_for, const Cloud& source, const Eigen::Matrix4f& pose,
                               const PairingQuery& query, const Cloud* labels)
{
  const pcl::Indices* indices = query.indices;
  const int n = static_cast<int>(indices ? indices->size() : source.size());
  std::vector<KdNearestHint>* nearest_hints = query.nearest_hints;
  std::vector<int>* hints = nearest_hints ? nullptr : query.leaf_hints;
  if (hints && hints->size() != static_cast<std::size_t>(n))
    hints->assign(n, -1);
  if (nearest_hints && nearest_hints->size() != static_cast<std::size_t>(n))
    nearest_hints->assign(n, KdNearestHint());
  const Eigen::Matrix3f rotation = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3f translation = pose.topRightCorner<3, 1>();
  const KdSearchParams params = query.searchParams();
  const float max_sq_dist = query.maxSquaredDistance();

  // Each thread pairs one contiguous range of the points, in order, into the same range of
  // the result; the ranges are then moved together, so the pairs are in source order whatever
  // the thread count, with no buffer beside the result.
  int threads = pairing_detail::threadsFor(query);
  threads = std::max(1, std::min(threads, n / pairing_detail::kMinPointsPerThread));
  LabelPairs result;
  result.pairs.resize(n);
  std::vector<pairing_detail::Counts> counts(threads);

  // Range t of the points (and of the result) starts here.
  auto range_begin = [&](int t) { return static_cast<int>(static_cast<long long>(n) * t / threads); };
  auto pass = [&](int t) {
    const int begin = range_begin(t);
    const int end = range_begin(t + 1);
    // Written through a pointer (no emplace_back call per pair).
    pcl::Correspondence* const first_pair = result.pairs.data() + begin;
    pcl::Correspondence* next_pair = first_pair;
    pairing_detail::Counts c;
    // The tree of each SemanticLabel value, looked up once per pass.
    const Tree* label_tree[kNumLabels];
    bool looked_up[kNumLabels] = {};
    for (int i = begin; i < end; ++i) {
      const int s = indices ? (*indices)[i] : i;
      const PointT& p = source[s];
      const std::uint32_t label = labels ? (*labels)[s].label : p.label;
      if (!pairing_detail::takesPart(p, label, query.match_artefacts))
        continue;
      const Tree* tree;
      if (label < kNumLabels) {
        if (!looked_up[label]) {
          label_tree[label] = tree_for(label);
          looked_up[label] = true;
        }
        tree = label_tree[label];
      }
      else
        tree = tree_for(label);
      if (!tree)
        continue; // its label is absent from the target (policy Skip)
      PointT moved = p;
      moved.getVector3fMap() = rotation * moved.getVector3fMap() + translation;
      int found = -1;
      float sq_dist = 0.f;
      if (nearest_hints) {
        bool hit = false;
        found = tree->nearestHinted(moved, params, (*nearest_hints)[i], sq_dist, hit);
        ++c.queries;
        c.hits += hit ? 1 : 0;
      }
      else if (hints) {
        bool hit = false;
        found = tree->nearestCached(moved, params, (*hints)[i], sq_dist, hit);
        ++c.queries;
        c.hits += hit ? 1 : 0;
      }
      else if (!tree->nearest(moved, params, found, sq_dist))
        found = -1;
      if (found < 0 || sq_dist > max_sq_dist)
        continue;
      next_pair->index_query = s;
      next_pair->index_match = found;
      next_pair->distance = sq_dist;
      ++next_pair;
      if (label < kNumLabels)
        ++c.per_label[label];
    }
    c.pairs = static_cast<std::size_t>(next_pair - first_pair);
    counts[t] = c;
  };
  if (threads == 1)
    pass(0);
  else {
#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (int t = 0; t < threads; ++t)
      pass(t);
  }

  std::size_t kept = counts[0].pairs;
  for (int t = 1; t < threads; ++t) {
    const auto first = result.pairs.begin() + range_begin(t);
    // kept <= begin: a move down, in order.
    std::move(first, first + static_cast<std::ptrdiff_t>(counts[t].pairs), result.pairs.begin() + kept);
    kept += counts[t].pairs;
  }
  result.pairs.resize(kept);
  for (const pairing_detail::Counts& c : counts) {
    result.cache_queries += c.queries;
    result.cache_hits += c.hits;
    for (std::size_t l = 0; l < kNumLabels; ++l)
      result.per_label[l] += c.per_label[l];
  }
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
    if (pairing_detail::takesPart(source[s], label, query.match_artefacts) && tree_for(label))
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
