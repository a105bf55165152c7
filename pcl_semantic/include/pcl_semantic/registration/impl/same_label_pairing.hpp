#pragma once

#include <pcl_semantic/registration/same_label_pairing.h>

#include <cmath>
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
  return query.threads > 0 ? query.threads : omp_get_max_threads();
#else
  return 1;
#endif
}
} // namespace pairing_detail

template <typename PointT>
template <typename TreeFor>
LabelPairs
SameLabelPairing<PointT>::pair(const TreeFor& tree_for, const Cloud& source, const Eigen::Matrix4f& pose,
                               const PairingQuery& query, const Cloud* labels)
{
  const pcl::Indices* indices = query.indices;
  const int n = static_cast<int>(indices ? indices->size() : source.size());
  std::vector<int>* hints = query.leaf_hints;
  if (hints && hints->size() != static_cast<std::size_t>(n))
    hints->assign(n, -1);
  std::vector<int> match(n, -1);
  std::vector<float> match_sq_dist(n, 0.f);
  const Eigen::Matrix3f rotation = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3f translation = pose.topRightCorner<3, 1>();
  const KdSearchParams params = query.searchParams();
  std::size_t queries = 0, hits = 0;
#pragma omp parallel for schedule(static) reduction(+ : queries, hits) num_threads(pairing_detail::threadsFor(query))
  for (int i = 0; i < n; ++i) {
    const int s = indices ? (*indices)[i] : i;
    const std::uint32_t label = labels ? (*labels)[s].label : source[s].label;
    if (!pairing_detail::takesPart(source[s], label, query.match_artefacts))
      continue;
    const Tree* tree = tree_for(label);
    if (!tree)
      continue; // its label is absent from the target (policy Skip)
    PointT moved = source[s];
    moved.getVector3fMap() = rotation * moved.getVector3fMap() + translation;
    int found = -1;
    float sq_dist = 0.f;
    if (hints) {
      bool hit = false;
      found = tree->nearestCached(moved, params, (*hints)[i], sq_dist, hit);
      ++queries;
      hits += hit ? 1 : 0;
    }
    else if (!tree->nearest(moved, params, found, sq_dist))
      found = -1;
    match[i] = found;
    match_sq_dist[i] = sq_dist;
  }

  // Compact in source order: deterministic whatever the thread count.
  LabelPairs result;
  result.cache_queries = queries;
  result.cache_hits = hits;
  result.pairs.reserve(n);
  const float max_sq_dist = query.maxSquaredDistance();
  for (int i = 0; i < n; ++i) {
    if (match[i] < 0 || match_sq_dist[i] > max_sq_dist)
      continue;
    const int s = indices ? (*indices)[i] : i;
    result.pairs.emplace_back(s, match[i], match_sq_dist[i]);
    const std::uint32_t label = labels ? (*labels)[s].label : source[s].label;
    if (label < kNumLabels)
      ++result.per_label[label];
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
