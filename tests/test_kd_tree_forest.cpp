#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <utility>
#include <vector>

using pcl_semantic::KdSearchMode;
using pcl_semantic::KdSearchParams;
using pcl_semantic::KdTreeForest;
using pcl_semantic::MissingLabelPolicy;
using pcl_semantic::PointXYZSemantic;

namespace
{
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();
const KdSearchParams kApproximate{KdSearchMode::Approximate, kInf};
const KdSearchParams kExact{KdSearchMode::Exact, kInf};

template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr
labelledCloud(std::size_t n, unsigned seed, const std::vector<std::uint32_t>& labels)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::uniform_int_distribution<std::size_t> pick(0, labels.size() - 1);
  typename pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
  for (std::size_t i = 0; i < n; ++i) {
    PointT p;
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng);
    p.label = labels[pick(rng)];
    cloud->push_back(p);
  }
  return cloud;
}

template <typename PointT>
std::vector<PointT>
queriesWithLabels(std::size_t n, unsigned seed, const std::vector<std::uint32_t>& labels)
{
  const auto cloud = labelledCloud<PointT>(n, seed, labels);
  return std::vector<PointT>(cloud->begin(), cloud->end());
}

template <typename PointT>
float
sqDist(const PointT& c, const PointT& q)
{
  const float dx = c.x - q.x, dy = c.y - q.y, dz = c.z - q.z;
  return dx * dx + dy * dy + dz * dz;
}

/// Brute-force nearest (distance, then index) over the points accepted by `use`; index -1 if none.
template <typename PointT, typename Use>
std::pair<float, int>
bruteNearest(const pcl::PointCloud<PointT>& cloud, const PointT& q, Use&& use)
{
  std::pair<float, int> best{std::numeric_limits<float>::infinity(), -1};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const PointT& c = cloud[i];
    if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z) || !use(c))
      continue;
    const std::pair<float, int> cand{sqDist(c, q), static_cast<int>(i)};
    if (best.second < 0 || cand < best)
      best = cand;
  }
  return best;
}
} // namespace

TEST(KdTreeForest, ExactQueriesEqualBruteForcePerLabel)
{
  auto cloud = labelledCloud<PointXYZSemantic>(4000, 1, {0, 1, 2, 3, 4});
  for (std::size_t i = 0; i < cloud->size(); i += 17)
    (*cloud)[i].y = kNaN;
  KdTreeForest<PointXYZSemantic> forest;
  forest.setInputCloud(cloud);
  std::size_t total = 0;
  for (std::uint32_t l = 0; l < 5; ++l) {
    ASSERT_TRUE(forest.hasLabelTree(l));
    total += forest.getNumPoints(l);
  }
  std::size_t finite = 0;
  for (const auto& p : *cloud)
    finite += std::isfinite(p.y) ? 1 : 0;
  EXPECT_EQ(total, finite);
  pcl::Indices idx;
  std::vector<float> d;
  for (const auto& q : queriesWithLabels<PointXYZSemantic>(500, 2, {0, 1, 2, 3, 4})) {
    const auto truth =
        bruteNearest(*cloud, q, [&](const PointXYZSemantic& c) { return c.label == q.label; });
    int index;
    float dist;
    ASSERT_TRUE(forest.nearest(q, kExact, index, dist));
    ASSERT_EQ(index, truth.second);
    ASSERT_EQ(dist, truth.first);
    // Explicit label overrides the query's own.
    const std::uint32_t other = (q.label + 1) % 5;
    ASSERT_TRUE(forest.nearest(other, q, kExact, index, dist));
    ASSERT_EQ((*cloud)[index].label, other);
    const int n = forest.nearestKSearch(q, 6, kExact, idx, d);
    ASSERT_EQ(n, 6);
    ASSERT_EQ(idx[0], truth.second);
    for (const int i : idx)
      ASSERT_EQ((*cloud)[i].label, q.label);
    forest.radiusSearch(q, 1.0, kExact, idx, d);
    for (const int i : idx)
      ASSERT_EQ((*cloud)[i].label, q.label);
    forest.radiusSearch(other, q, 1.0, kExact, idx, d, 3);
    ASSERT_LE(idx.size(), 3u);
    for (const int i : idx)
      ASSERT_EQ((*cloud)[i].label, other);
  }
}

TEST(KdTreeForest, PerCallParamsEqualBruteForcePerLabel)
{
  // One forest, built once, answers exact queries of any max distance: the brute-force nearest
  // of the query's (or the given) label within it.
  auto cloud = labelledCloud<PointXYZSemantic>(4000, 21, {0, 1, 2, 3, 4});
  KdTreeForest<PointXYZSemantic> forest;
  forest.setInputCloud(cloud);
  pcl::Indices idx;
  std::vector<float> d;
  for (const float max_distance : {std::numeric_limits<float>::infinity(), 0.6f, 0.25f}) {
    const KdSearchParams exact{KdSearchMode::Exact, max_distance};
    const float max_sq = max_distance * max_distance;
    for (const auto& q : queriesWithLabels<PointXYZSemantic>(300, 22, {0, 1, 2, 3, 4})) {
      const std::uint32_t other = (q.label + 2) % 5;
      for (const std::uint32_t label : {static_cast<std::uint32_t>(q.label), other}) {
        const auto truth =
            bruteNearest(*cloud, q, [&](const PointXYZSemantic& c) { return c.label == label; });
        const bool in_range = truth.first <= max_sq;
        int index = -2;
        float dist;
        ASSERT_EQ(forest.nearest(label, q, exact, index, dist), in_range);
        ASSERT_EQ(index, in_range ? truth.second : -1);
        ASSERT_EQ(forest.nearestKSearch(label, q, 1, exact, idx, d), in_range ? 1 : 0);
        if (in_range) {
          ASSERT_EQ(dist, truth.first);
          ASSERT_EQ(idx[0], truth.second);
        }
        forest.radiusSearch(label, q, 1.0, exact, idx, d);
        for (std::size_t j = 0; j < idx.size(); ++j) {
          ASSERT_EQ((*cloud)[idx[j]].label, label);
          ASSERT_LE(d[j], std::min(1.0f, max_sq));
        }
      }
      // Without a label: the query's own.
      int index, own_index;
      float dist, own_dist;
      ASSERT_EQ(forest.nearest(q, exact, index, dist),
                forest.nearest(q.label, q, exact, own_index, own_dist));
      ASSERT_EQ(index, own_index);
    }
  }
}

TEST(KdTreeForest, ApproximateAndHintedQueriesKeepTheLabel)
{
  const auto cloud = labelledCloud<PointXYZSemantic>(5000, 3, {1, 2, 3});
  KdTreeForest<PointXYZSemantic> forest;
  forest.setInputCloud(cloud);
  auto queries = queriesWithLabels<PointXYZSemantic>(1000, 4, {1, 2, 3});
  std::vector<pcl_semantic::KdNearestHint> hints(queries.size());
  for (int round = 0; round < 2; ++round)
    for (std::size_t i = 0; i < queries.size(); ++i) {
      int index;
      float d, cached_d;
      ASSERT_TRUE(forest.nearest(queries[i], kApproximate, index, d));
      ASSERT_EQ((*cloud)[index].label, queries[i].label);
      // The answer is the closest point of the query's bucket in its label's tree.
      const auto* tree = forest.getTree(queries[i].label);
      ASSERT_NE(tree, nullptr);
      const auto bucket = tree->getLeafIndices(tree->getLeafOf(queries[i]));
      ASSERT_NE(std::find(bucket.begin(), bucket.end(), index), bucket.end());
      bool hit;
      ASSERT_EQ(forest.nearestHinted(queries[i], kApproximate, hints[i], cached_d, hit), index);
      ASSERT_EQ(cached_d, d);
      queries[i].x += 0.01f;
    }
}

TEST(KdTreeForest, MissingLabelPolicies)
{
  // No ceiling (3) points, some points with labels outside 0..4.
  auto cloud = labelledCloud<PointXYZSemantic>(3000, 5, {0, 1, 2, 4, 7, 1000});
  KdTreeForest<PointXYZSemantic> forest;
  forest.setInputCloud(cloud);
  EXPECT_FALSE(forest.hasLabelTree(3));
  EXPECT_FALSE(forest.hasLabelTree(7));
  EXPECT_EQ(forest.getLabelTree(1000), nullptr);
  std::size_t invalid = 0;
  for (const auto& p : *cloud)
    invalid += p.label >= 5 ? 1 : 0;
  EXPECT_EQ(forest.getNumInvalidLabelPoints(), invalid);
  EXPECT_GT(invalid, 0u);

  PointXYZSemantic q(0.5f, 0.5f, 0.5f, 3);
  int index = 7;
  float d;
  pcl::Indices idx{1};
  std::vector<float> dists{1.0f};
  // Skip (default): nothing.
  EXPECT_EQ(forest.getMissingLabelPolicy(), MissingLabelPolicy::Skip);
  EXPECT_EQ(forest.getTree(3), nullptr);
  EXPECT_FALSE(forest.nearest(q, kExact, index, d));
  EXPECT_EQ(index, -1);
  EXPECT_EQ(forest.nearestKSearch(q, 3, kExact, idx, dists), 0);
  EXPECT_TRUE(idx.empty());
  EXPECT_EQ(forest.radiusSearch(q, 10.0, kExact, idx, dists), 0);
  pcl_semantic::KdNearestHint hint;
  bool hit = true;
  EXPECT_EQ(forest.nearestHinted(q, kApproximate, hint, d, hit), -1);
  EXPECT_FALSE(hit);
  // Valid-label queries never return invalid-label points.
  for (const auto& p : queriesWithLabels<PointXYZSemantic>(300, 6, {0, 1, 2, 4})) {
    ASSERT_TRUE(forest.nearest(p, kExact, index, d));
    ASSERT_EQ((*cloud)[index].label, p.label);
  }

  // FallBackToAll: the nearest of all points, whatever their label.
  forest.setMissingLabelPolicy(MissingLabelPolicy::FallBackToAll);
  const auto* all = forest.getTree(3);
  ASSERT_NE(all, nullptr);
  EXPECT_EQ(all, forest.getAllPointsTree());
  EXPECT_EQ(all->size(), cloud->size());
  for (const std::uint32_t label : {3u, 7u, 99u})
    for (auto p : queriesWithLabels<PointXYZSemantic>(200, 7 + label, {0})) {
      p.label = label;
      const auto truth = bruteNearest(*cloud, p, [](const PointXYZSemantic&) { return true; });
      ASSERT_TRUE(forest.nearest(p, kExact, index, d));
      ASSERT_EQ(index, truth.second);
      ASSERT_EQ(d, truth.first);
    }
}

TEST(KdTreeForest, ExcludedLabelsAreInNoTree)
{
  const auto cloud = labelledCloud<PointXYZSemantic>(3000, 8, {1, 2, 4, 9});
  KdTreeForest<PointXYZSemantic> forest;
  forest.setMissingLabelPolicy(MissingLabelPolicy::FallBackToAll);
  forest.setExcludedLabels({4, 9});
  EXPECT_TRUE(forest.isExcluded(4));
  EXPECT_TRUE(forest.isExcluded(9));
  EXPECT_FALSE(forest.isExcluded(2));
  forest.setInputCloud(cloud);
  EXPECT_FALSE(forest.hasLabelTree(4));
  EXPECT_EQ(forest.getNumInvalidLabelPoints(), 0u);
  for (auto p : queriesWithLabels<PointXYZSemantic>(300, 9, {1, 2, 4})) {
    int index;
    float d;
    ASSERT_TRUE(forest.nearest(p, kExact, index, d)); // label 4 falls back to all non-excluded points
    ASSERT_NE((*cloud)[index].label, 4u);
    ASSERT_NE((*cloud)[index].label, 9u);
    if (p.label == 4) {
      const auto truth = bruteNearest(
          *cloud, p, [](const PointXYZSemantic& c) { return c.label == 1 || c.label == 2; });
      ASSERT_EQ(index, truth.second);
    }
  }
  // Changing the exclusion rebuilds.
  forest.setExcludedLabels({});
  EXPECT_TRUE(forest.hasLabelTree(4));
  EXPECT_GT(forest.getNumInvalidLabelPoints(), 0u);
}

TEST(KdTreeForest, IndicesAreHonoured)
{
  const auto cloud = labelledCloud<PointXYZSemantic>(3000, 10, {1, 2, 3});
  pcl::IndicesPtr subset(new pcl::Indices);
  for (int i = 0; i < 3000; i += 4)
    subset->push_back(i);
  KdTreeForest<PointXYZSemantic> forest;
  forest.setInputCloud(cloud, subset);
  EXPECT_EQ(forest.getIndices(), subset);
  for (const auto& q : queriesWithLabels<PointXYZSemantic>(300, 11, {1, 2, 3})) {
    int index;
    float d;
    ASSERT_TRUE(forest.nearest(q, kExact, index, d));
    const auto truth = bruteNearest(*cloud, q, [&](const PointXYZSemantic& c) {
      const std::size_t at = static_cast<std::size_t>(&c - &(*cloud)[0]);
      return at % 4 == 0 && c.label == q.label;
    });
    ASSERT_EQ(index, truth.second);
  }
  pcl::IndicesPtr bad(new pcl::Indices{0, 5000});
  EXPECT_THROW(forest.setInputCloud(cloud, bad), pcl_semantic::InputError);
  EXPECT_THROW(forest.setInputCloud(nullptr), pcl_semantic::InputError);
}

TEST(KdTreeForest, BuildSettingsReachEveryTree)
{
  const auto cloud = labelledCloud<PointXYZSemantic>(4000, 12, {1, 2});
  KdTreeForest<PointXYZSemantic> forest;
  forest.setBucketSize(4);
  forest.setSplitRule(pcl_semantic::KdSplitRule::Median);
  forest.setInputCloud(cloud);
  forest.setMissingLabelPolicy(MissingLabelPolicy::FallBackToAll);
  EXPECT_EQ(forest.getLabelTree(1)->getBucketSize(), 4);
  EXPECT_EQ(forest.getAllPointsTree()->getSplitRule(), pcl_semantic::KdSplitRule::Median);
  const int leaves_before = forest.getLabelTree(1)->getNumLeaves();
  forest.setBucketSize(16); // rebuilds
  EXPECT_LT(forest.getLabelTree(1)->getNumLeaves(), leaves_before);
  EXPECT_EQ(forest.getTree(3)->getBucketSize(), 16); // all-points tree rebuilt with it
  // The max distance of each call holds for every label.
  for (const auto& q : queriesWithLabels<PointXYZSemantic>(300, 13, {1, 2})) {
    int index;
    float d;
    const auto truth =
        bruteNearest(*cloud, q, [&](const PointXYZSemantic& c) { return c.label == q.label; });
    ASSERT_EQ(forest.nearest(q, {KdSearchMode::Exact, 0.3f}, index, d),
              truth.first <= 0.3f * 0.3f);
  }
  EXPECT_THROW(forest.setBucketSize(0), pcl_semantic::InputError);
}

TEST(KdTreeForest, WorksForPclLabelledTypesAndEmptyInput)
{
  const auto xyzl = labelledCloud<pcl::PointXYZL>(1000, 14, {1, 2, 3});
  KdTreeForest<pcl::PointXYZL> forest_l;
  forest_l.setInputCloud(xyzl);
  const auto rgbl = labelledCloud<pcl::PointXYZRGBL>(1000, 15, {2, 3});
  KdTreeForest<pcl::PointXYZRGBL> forest_rgbl;
  forest_rgbl.setInputCloud(rgbl);
  for (const auto& q : queriesWithLabels<pcl::PointXYZL>(100, 16, {1, 2, 3})) {
    int index;
    float d;
    ASSERT_TRUE(forest_l.nearest(q, kExact, index, d));
    ASSERT_EQ(index, bruteNearest(*xyzl, q, [&](const pcl::PointXYZL& c) {
                       return c.label == q.label;
                     }).second);
  }
  for (const auto& q : queriesWithLabels<pcl::PointXYZRGBL>(100, 17, {2, 3})) {
    int index;
    float d;
    ASSERT_TRUE(forest_rgbl.nearest(q, kExact, index, d));
    ASSERT_EQ((*rgbl)[index].label, q.label);
  }
  // Before setInputCloud and on an empty cloud: no trees, nothing found.
  KdTreeForest<pcl::PointXYZL> empty;
  empty.setMissingLabelPolicy(MissingLabelPolicy::FallBackToAll);
  pcl::PointXYZL q;
  q.x = q.y = q.z = 0.0f;
  q.label = 1;
  int index;
  float d;
  EXPECT_EQ(empty.getTree(1), nullptr);
  EXPECT_FALSE(empty.nearest(q, kExact, index, d));
  empty.setInputCloud(pcl::PointCloud<pcl::PointXYZL>::Ptr(new pcl::PointCloud<pcl::PointXYZL>));
  EXPECT_FALSE(empty.hasLabelTree(1));
  EXPECT_FALSE(empty.nearest(q, kApproximate, index, d)); // falls back to an empty all-points tree
}

TEST(KdTreeForest, OneConstForestServesThreadsWithDifferentParams)
{
  // Four threads query one const forest at once, each with its own mode and max distance;
  // label 4 has no tree, so they also race to build the all-points tree lazily.  Every answer
  // must equal the single-threaded brute force within the thread's max distance: the nearest
  // point of the query's label (of all points for label 4) in exact mode, the nearest point of
  // the query's bucket in approximate mode and for the cached search.
  const auto cloud = labelledCloud<PointXYZSemantic>(8000, 18, {1, 2, 3});
  const auto queries = queriesWithLabels<PointXYZSemantic>(6000, 19, {1, 2, 3, 4});
  const std::vector<KdSearchParams> params = {{KdSearchMode::Exact, kInf},
                                              {KdSearchMode::Exact, 0.3f},
                                              {KdSearchMode::Approximate, kInf},
                                              {KdSearchMode::Approximate, 0.3f}};
  KdTreeForest<PointXYZSemantic> reference, built;
  for (auto* f : {&reference, &built}) {
    f->setMissingLabelPolicy(MissingLabelPolicy::FallBackToAll);
    f->setInputCloud(cloud);
  }
  const KdTreeForest<PointXYZSemantic>& forest = built;

  const std::size_t n = queries.size();
  std::vector<std::pair<float, int>> exact(n), approx(n);
  for (std::size_t i = 0; i < n; ++i) {
    const PointXYZSemantic& q = queries[i];
    exact[i] = bruteNearest(*cloud, q, [&](const PointXYZSemantic& c) {
      return q.label == 4 || c.label == q.label;
    });
    // The reference forest has the same trees, so the same buckets.
    const auto* tree = reference.getTree(q.label);
    const pcl::Indices bucket = tree->getLeafIndices(tree->getLeafOf(q));
    approx[i] = bruteNearest(*cloud, q, [&](const PointXYZSemantic& c) {
      const int at = static_cast<int>(&c - &(*cloud)[0]);
      return std::find(bucket.begin(), bucket.end(), at) != bucket.end();
    });
  }
  auto within = [](const std::pair<float, int>& best, float max_distance) {
    return best.first <= max_distance * max_distance ? best.second : -1;
  };

  const std::size_t num_threads = params.size();
  std::vector<std::vector<int>> nearest(num_threads), knn(num_threads), cached(num_threads);
  std::atomic<std::size_t> ready{0};
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < num_threads; ++t)
    threads.emplace_back([&, t] {
      ++ready;
      while (ready.load() < num_threads) // start together: race for the all-points tree
        std::this_thread::yield();
      pcl::Indices idx;
      std::vector<float> d;
      for (std::size_t i = 0; i < n; ++i) {
        int index;
        pcl_semantic::KdNearestHint hint;
        float sq;
        bool hit;
        forest.nearest(queries[i], params[t], index, sq);
        nearest[t].push_back(index);
        knn[t].push_back(forest.nearestKSearch(queries[i], 1, params[t], idx, d) ? idx[0] : -1);
        cached[t].push_back(forest.nearestHinted(queries[i], params[t], hint, sq, hit));
      }
    });
  for (auto& th : threads)
    th.join();

  for (std::size_t t = 0; t < num_threads; ++t) {
    std::vector<int> expected(n), expected_cached(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& best = params[t].mode == KdSearchMode::Exact ? exact[i] : approx[i];
      expected[i] = within(best, params[t].max_distance);
      expected_cached[i] = within(approx[i], params[t].max_distance);
    }
    EXPECT_EQ(nearest[t], expected) << "thread " << t;
    EXPECT_EQ(knn[t], expected) << "thread " << t;
    EXPECT_EQ(cached[t], expected_cached) << "thread " << t;
    std::size_t found = 0;
    for (const int e : expected)
      found += e >= 0 ? 1 : 0;
    EXPECT_GT(found, n / 10) << "thread " << t; // the max distance leaves answers to compare
  }
}

TEST(KdTreeForest, MemoryIsTheTreesAndTheirExactIndexLists)
{
  const std::size_t n = 30000;
  const std::vector<std::uint32_t> labels{1, 2, 3};
  const auto cloud = labelledCloud<PointXYZSemantic>(n, 5, labels);
  KdTreeForest<PointXYZSemantic> forest;
  EXPECT_EQ(forest.getMemoryBytes(), 0u);
  forest.setInputCloud(cloud);
  std::size_t trees = 0, listed = 0;
  for (const std::uint32_t label : labels) {
    const auto* tree = forest.getLabelTree(label);
    ASSERT_NE(tree, nullptr);
    trees += tree->getMemoryBytes();
    // Counted, then filled: no growth slack.
    EXPECT_EQ(tree->getIndices()->capacity(), tree->getIndices()->size());
    listed += tree->getIndices()->size();
  }
  EXPECT_EQ(listed, n);
  EXPECT_EQ(forest.getMemoryBytes(), trees + listed * sizeof(pcl::index_t));
  EXPECT_LT(static_cast<double>(forest.getMemoryBytes()) / n, 36.0);
  // The all-points tree is made (with its own list) on first need only.
  forest.buildAllPointsTree();
  EXPECT_GT(forest.getMemoryBytes(), trees + listed * sizeof(pcl::index_t));
  EXPECT_EQ(forest.getAllPointsTree()->size(), n);
}
