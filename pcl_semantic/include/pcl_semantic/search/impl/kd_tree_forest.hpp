#pragma once
/// \file impl/kd_tree_forest.hpp
/// Template definitions of KdTreeForest.

#include <pcl_semantic/common/detail/takes_part.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/search/impl/approximate_kd_tree.hpp>

namespace pcl_semantic
{
template <typename PointT>
void
KdTreeForest<PointT>::configure(typename Tree::Ptr& tree) const
{
  // A tree with other build settings is replaced, not rebuilt twice (setBucketSize on a tree
  // with a cloud rebuilds it at once).
  if (!tree || tree->getBucketSize() != bucket_size_ || tree->getSplitRule() != split_rule_) {
    tree.reset(new Tree);
    tree->setBucketSize(bucket_size_);
    tree->setSplitRule(split_rule_);
  }
}

template <typename PointT>
void
KdTreeForest<PointT>::setBucketSize(int bucket_size)
{
  if (bucket_size < 1)
    throw InputError("KdTreeForest: bucket size must be >= 1, got " + std::to_string(bucket_size));
  if (bucket_size == bucket_size_)
    return;
  bucket_size_ = bucket_size;
  if (input_)
    rebuild();
}

template <typename PointT>
void
KdTreeForest<PointT>::setSplitRule(KdSplitRule rule)
{
  if (rule == split_rule_)
    return;
  split_rule_ = rule;
  if (input_)
    rebuild();
}

template <typename PointT>
void
KdTreeForest<PointT>::setExcludedLabels(const std::vector<std::uint32_t>& labels)
{
  std::vector<std::uint32_t> sorted = labels;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  if (sorted == excluded_labels_)
    return;
  excluded_labels_ = sorted;
  if (input_)
    rebuild();
}

template <typename PointT>
bool
KdTreeForest<PointT>::isExcluded(std::uint32_t label) const
{
  return std::binary_search(excluded_labels_.begin(), excluded_labels_.end(), label);
}

template <typename PointT>
void
KdTreeForest<PointT>::setInputCloud(const PointCloudConstPtr& cloud,
                                    const pcl::IndicesConstPtr& indices)
{
  if (!cloud)
    throw InputError("KdTreeForest::setInputCloud: the input cloud is null");
  if (indices) {
    const auto n = static_cast<pcl::index_t>(cloud->size());
    for (const pcl::index_t i : *indices)
      if (i < 0 || i >= n)
        throw InputError("KdTreeForest::setInputCloud: index " + std::to_string(i) +
                         " is outside the input cloud of " + std::to_string(n) + " points");
  }
  input_ = cloud;
  indices_ = indices;
  rebuild();
}

template <typename PointT>
template <typename Visit>
void
KdTreeForest<PointT>::forEachPoint(const Visit& visit) const
{
  // Finite, not excluded: the forest's points; an invalid label goes as kNumLabels.
  const PointCloud& cloud = *input_;
  const bool other_labels_excluded =
      !excluded_labels_.empty() && excluded_labels_.back() >= kNumLabels;
  std::array<bool, kNumLabels> excluded{};
  for (std::uint32_t l = 0; l < kNumLabels; ++l)
    excluded[l] = isExcluded(l);
  auto offer = [&](pcl::index_t i) {
    const PointT& p = cloud[i];
    if (!isFinitePoint(p))
      return;
    const std::uint32_t label = p.label;
    if (label < kNumLabels ? excluded[label] : other_labels_excluded && isExcluded(label))
      return;
    visit(i, std::min<std::uint32_t>(label, kNumLabels));
  };
  if (indices_)
    for (const pcl::index_t i : *indices_)
      offer(i);
  else
    for (pcl::index_t i = 0; i < static_cast<pcl::index_t>(cloud.size()); ++i)
      offer(i);
}

template <typename PointT>
void
KdTreeForest<PointT>::rebuild()
{
  // Two passes: count, then fill index lists of exactly that size (no growth slack kept by
  // the trees for as long as they live).
  std::array<std::size_t, kNumLabels + 1> counts{};
  forEachPoint([&](pcl::index_t, std::uint32_t label) { ++counts[label]; });
  num_invalid_label_points_ = counts[kNumLabels];
  std::array<pcl::IndicesPtr, kNumLabels> label_indices;
  for (std::size_t l = 0; l < kNumLabels; ++l) {
    label_indices[l].reset(new pcl::Indices);
    label_indices[l]->reserve(counts[l]);
  }
  forEachPoint([&](pcl::index_t i, std::uint32_t label) {
    if (label < kNumLabels)
      label_indices[label]->push_back(i);
  });

  for (std::size_t l = 0; l < kNumLabels; ++l) {
    label_present_[l] = !label_indices[l]->empty();
    if (!label_present_[l]) {
      label_trees_[l].reset(); // a label the new cloud lacks: its old tree is not kept
      continue;
    }
    configure(label_trees_[l]);
    label_trees_[l]->setInputCloud(input_, label_indices[l]);
  }
  std::lock_guard<std::mutex> lock(all_tree_mutex_);
  all_tree_built_.store(false, std::memory_order_release);
  all_tree_.reset(); // the old cloud's tree: not kept alive beside the new trees
}

template <typename PointT>
const typename KdTreeForest<PointT>::Tree*
KdTreeForest<PointT>::getLabelTree(std::uint32_t label) const
{
  if (!input_ || label >= kNumLabels || !label_present_[label])
    return nullptr;
  return label_trees_[label].get();
}

template <typename PointT>
const typename KdTreeForest<PointT>::Tree*
KdTreeForest<PointT>::getAllPointsTree() const
{
  if (!input_)
    return nullptr;
  if (!all_tree_built_.load(std::memory_order_acquire)) {
    std::lock_guard<std::mutex> lock(all_tree_mutex_);
    if (!all_tree_built_.load(std::memory_order_relaxed)) {
      // Its index list is made here, when a missing label first needs it.
      pcl::IndicesPtr all_indices(new pcl::Indices);
      std::size_t count = num_invalid_label_points_;
      for (std::size_t l = 0; l < kNumLabels; ++l)
        count += label_present_[l] ? label_trees_[l]->size() : 0;
      all_indices->reserve(count);
      forEachPoint([&](pcl::index_t i, std::uint32_t) { all_indices->push_back(i); });
      configure(all_tree_);
      all_tree_->setInputCloud(input_, all_indices);
      all_tree_built_.store(true, std::memory_order_release);
    }
  }
  return all_tree_.get();
}

template <typename PointT>
const typename KdTreeForest<PointT>::Tree*
KdTreeForest<PointT>::getTree(std::uint32_t label) const
{
  const Tree* tree = getLabelTree(label);
  if (tree || policy_ == MissingLabelPolicy::Skip)
    return tree;
  return getAllPointsTree();
}

template <typename PointT>
std::size_t
KdTreeForest<PointT>::getMemoryBytes() const
{
  auto bytes = [](const Tree* tree) -> std::size_t {
    if (!tree)
      return 0;
    const pcl::IndicesConstPtr& indices = tree->getIndices();
    return tree->getMemoryBytes() + (indices ? indices->capacity() * sizeof(pcl::index_t) : 0);
  };
  std::size_t total = 0;
  for (std::size_t l = 0; l < kNumLabels; ++l)
    total += label_present_[l] ? bytes(label_trees_[l].get()) : 0;
  std::lock_guard<std::mutex> lock(all_tree_mutex_);
  if (all_tree_built_.load(std::memory_order_acquire))
    total += bytes(all_tree_.get());
  return total;
}

template <typename PointT>
std::size_t
KdTreeForest<PointT>::getNumPoints(std::uint32_t label) const
{
  const Tree* tree = getLabelTree(label);
  return tree ? tree->size() : 0;
}

template <typename PointT>
bool
KdTreeForest<PointT>::nearest(std::uint32_t label, const PointT& query,
                              const KdSearchParams& params, int& index, float& sq_dist) const
{
  const Tree* tree = getTree(label);
  if (!tree) {
    index = -1;
    return false;
  }
  return tree->nearest(query, params, index, sq_dist);
}

template <typename PointT>
int
KdTreeForest<PointT>::nearestHinted(std::uint32_t label, const PointT& query, const KdSearchParams& params,
                                    KdNearestHint& hint, float& sq_dist, bool& cache_hit) const
{
  const Tree* tree = getTree(label);
  if (!tree) {
    cache_hit = false;
    return -1;
  }
  return tree->nearestHinted(query, params, hint, sq_dist, cache_hit);
}

template <typename PointT>
int
KdTreeForest<PointT>::nearestKSearch(std::uint32_t label, const PointT& query, int k,
                                     const KdSearchParams& params, pcl::Indices& k_indices,
                                     std::vector<float>& k_sqr_distances) const
{
  const Tree* tree = getTree(label);
  if (!tree) {
    k_indices.clear();
    k_sqr_distances.clear();
    return 0;
  }
  return tree->nearestKSearch(query, k, params, k_indices, k_sqr_distances);
}

template <typename PointT>
int
KdTreeForest<PointT>::radiusSearch(std::uint32_t label, const PointT& query, double radius,
                                   const KdSearchParams& params, pcl::Indices& k_indices,
                                   std::vector<float>& k_sqr_distances, unsigned int max_nn) const
{
  const Tree* tree = getTree(label);
  if (!tree) {
    k_indices.clear();
    k_sqr_distances.clear();
    return 0;
  }
  return tree->radiusSearch(query, radius, params, k_indices, k_sqr_distances, max_nn);
}

} // namespace pcl_semantic

#define PCL_SEMANTIC_INSTANTIATE_KdTreeForest(T) template class pcl_semantic::KdTreeForest<T>;
