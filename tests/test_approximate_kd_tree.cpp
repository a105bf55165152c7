#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/common/errors.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstring>
#include <cstdio>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <utility>
#include <vector>

using pcl_semantic::ApproximateKdTree;
using pcl_semantic::KdSearchMode;
using pcl_semantic::KdSearchParams;
using pcl_semantic::KdSplitRule;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Tree = ApproximateKdTree<pcl::PointXYZ>;

namespace
{
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

Cloud::Ptr
randomCloud(std::size_t n, unsigned seed, float extent = 10.0f)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  Cloud::Ptr cloud(new Cloud);
  for (std::size_t i = 0; i < n; ++i)
    cloud->push_back(pcl::PointXYZ(u(rng), u(rng), 0.3f * u(rng)));
  return cloud;
}

std::vector<pcl::PointXYZ>
randomQueries(std::size_t n, unsigned seed, float extent)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  std::vector<pcl::PointXYZ> q;
  for (std::size_t i = 0; i < n; ++i)
    q.emplace_back(u(rng), u(rng), u(rng));
  return q;
}

/// Same float expression as the tree, so distances compare exactly.
float
sqDist(const pcl::PointXYZ& c, const pcl::PointXYZ& q)
{
  const float dx = c.x - q.x, dy = c.y - q.y, dz = c.z - q.z;
  return dx * dx + dy * dy + dz * dz;
}

bool
finite(const pcl::PointXYZ& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

/// All (sq distance, index) of the candidate indices within max_sq, sorted by the tree's tie
/// rule (distance, then index).
std::vector<std::pair<float, int>>
bruteAll(const Cloud& cloud, const std::vector<int>& candidates, const pcl::PointXYZ& q,
         float max_sq = kInf)
{
  std::vector<std::pair<float, int>> all;
  for (const int i : candidates) {
    if (!finite(cloud[i]))
      continue;
    const float d = sqDist(cloud[i], q);
    if (d <= max_sq)
      all.emplace_back(d, i);
  }
  std::sort(all.begin(), all.end());
  return all;
}

std::vector<int>
allIndices(const Cloud& cloud)
{
  std::vector<int> idx(cloud.size());
  for (std::size_t i = 0; i < idx.size(); ++i)
    idx[i] = static_cast<int>(i);
  return idx;
}

const KdSearchParams kApproximate{KdSearchMode::Approximate, kInf};
const KdSearchParams kExact{KdSearchMode::Exact, kInf};

/// Checks exact nearest / kNN of `tree` (within `max_distance`) against brute force over
/// `candidates`.
void
expectExactEqualsBruteForce(const Tree& tree, const Cloud& cloud,
                            const std::vector<int>& candidates,
                            const std::vector<pcl::PointXYZ>& queries, float max_distance = kInf)
{
  const KdSearchParams exact{KdSearchMode::Exact, max_distance};
  pcl::Indices k_idx;
  std::vector<float> k_d;
  for (const auto& q : queries) {
    const auto truth = bruteAll(cloud, candidates, q, max_distance * max_distance);
    int index = -2;
    float d = -1.0f;
    const bool found = tree.nearest(q, exact, index, d);
    ASSERT_EQ(found, !truth.empty());
    if (found) {
      ASSERT_EQ(index, truth[0].second) << "query " << q;
      ASSERT_EQ(d, truth[0].first) << "query " << q;
    }
    else
      ASSERT_EQ(index, -1);
    for (const int k : {1, 3, 17}) {
      const int n = tree.nearestKSearch(q, k, exact, k_idx, k_d);
      const int expected = std::min<int>(k, static_cast<int>(truth.size()));
      ASSERT_EQ(n, expected);
      ASSERT_EQ(k_idx.size(), static_cast<std::size_t>(n));
      ASSERT_EQ(k_d.size(), static_cast<std::size_t>(n));
      for (int j = 0; j < n; ++j) {
        ASSERT_EQ(k_idx[j], truth[j].second) << "k=" << k << " j=" << j;
        ASSERT_EQ(k_d[j], truth[j].first);
      }
    }
  }
}
} // namespace

TEST(ApproximateKdTree, IsAPclSearchKdTree)
{
  Tree::Ptr tree(new Tree);
  pcl::search::KdTree<pcl::PointXYZ>::Ptr as_pcl = tree; // plugs into setSearchMethodTarget
  Cloud::Ptr cloud = randomCloud(100, 1);
  as_pcl->setInputCloud(cloud); // virtual: our build, not FLANN's
  EXPECT_EQ(tree->size(), 100u);
  EXPECT_EQ(as_pcl->getInputCloud(), cloud);
  EXPECT_EQ(as_pcl->getIndices(), nullptr);
  EXPECT_EQ(as_pcl->getName(), "ApproximateKdTree");
  pcl::Indices idx;
  std::vector<float> d;
  tree->setSearchMode(KdSearchMode::Exact);
  EXPECT_EQ(as_pcl->nearestKSearch(pcl::PointXYZ(0, 0, 0), 1, idx, d), 1);
  const auto truth = bruteAll(*cloud, allIndices(*cloud), pcl::PointXYZ(0, 0, 0));
  EXPECT_EQ(idx[0], truth[0].second);
  // The base class's (cloud, index) overload goes through our virtual search.
  EXPECT_EQ(as_pcl->nearestKSearch(*cloud, 5, 1, idx, d), 1);
  EXPECT_EQ(idx[0], 5);
  EXPECT_EQ(d[0], 0.0f);
}

TEST(ApproximateKdTree, ExactEqualsBruteForceOnRandomClouds)
{
  const Cloud::Ptr cloud = randomCloud(3000, 7);
  const auto queries = randomQueries(300, 8, 12.0f); // inside and outside the cloud's box
  for (const KdSplitRule rule : {KdSplitRule::Median, KdSplitRule::BoxCentre})
    for (const int bucket : {1, 4, 10, 33}) {
      Tree tree;
      tree.setSplitRule(rule);
      tree.setBucketSize(bucket);
      tree.setInputCloud(cloud);
      EXPECT_EQ(tree.size(), cloud->size());
      SCOPED_TRACE("bucket " + std::to_string(bucket));
      expectExactEqualsBruteForce(tree, *cloud, allIndices(*cloud), queries);
    }
}

TEST(ApproximateKdTree, ExactHandlesDuplicatesAndTies)
{
  Cloud::Ptr cloud(new Cloud);
  const Cloud::Ptr base = randomCloud(300, 11, 2.0f);
  for (int copy = 0; copy < 3; ++copy)
    for (const auto& p : *base)
      cloud->push_back(p);
  for (int i = 0; i < 60; ++i) // one point 60 times: a bucket that cannot be split
    cloud->push_back(pcl::PointXYZ(0.5f, 0.5f, 0.5f));
  std::vector<pcl::PointXYZ> queries = randomQueries(200, 12, 2.5f);
  for (std::size_t i = 0; i < base->size(); i += 10)
    queries.push_back((*base)[i]); // exact hits: three tied points at distance 0
  queries.emplace_back(0.5f, 0.5f, 0.5f);
  for (const KdSplitRule rule : {KdSplitRule::Median, KdSplitRule::BoxCentre})
  for (const int bucket : {1, 8}) {
    Tree tree;
    tree.setSplitRule(rule);
    tree.setBucketSize(bucket);
    tree.setInputCloud(cloud);
    expectExactEqualsBruteForce(tree, *cloud, allIndices(*cloud), queries);
  }
}

TEST(ApproximateKdTree, ExactOnCollinearAndPlanarSets)
{
  // Integer grid on the plane z = 0: queries at cell centres have 4 neighbours at equal
  // distance, on grid points 1 (then 4 more).
  Cloud::Ptr plane(new Cloud);
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
      plane->push_back(pcl::PointXYZ(static_cast<float>(i), static_cast<float>(j), 0.0f));
  std::vector<pcl::PointXYZ> queries;
  for (int i = 0; i < 39; i += 3)
    for (int j = 0; j < 39; j += 4) {
      queries.emplace_back(i + 0.5f, j + 0.5f, 0.0f);
      queries.emplace_back(static_cast<float>(i), static_cast<float>(j), 1.0f);
    }
  Cloud::Ptr line(new Cloud);
  for (int i = 0; i < 500; ++i)
    line->push_back(pcl::PointXYZ(0.25f * i, 0.5f * i, -0.1f * i));
  std::vector<pcl::PointXYZ> line_queries = randomQueries(200, 3, 60.0f);
  for (int i = 0; i < 499; i += 7) // midpoints: two tied neighbours
    line_queries.emplace_back(0.25f * (i + 0.5f), 0.5f * (i + 0.5f), -0.1f * (i + 0.5f));
  for (const KdSplitRule rule : {KdSplitRule::Median, KdSplitRule::BoxCentre}) {
    Tree tree;
    tree.setSplitRule(rule);
    tree.setInputCloud(plane);
    expectExactEqualsBruteForce(tree, *plane, allIndices(*plane), queries);
    tree.setInputCloud(line);
    expectExactEqualsBruteForce(tree, *line, allIndices(*line), line_queries);
  }
}

TEST(ApproximateKdTree, OnePoint)
{
  Cloud::Ptr cloud(new Cloud);
  cloud->push_back(pcl::PointXYZ(1, 2, 3));
  Tree tree;
  tree.setInputCloud(cloud);
  EXPECT_EQ(tree.getNumLeaves(), 1);
  EXPECT_EQ(tree.getDepth(), 1);
  for (const KdSearchParams& params : {kApproximate, kExact}) {
    int index;
    float d;
    ASSERT_TRUE(tree.nearest(pcl::PointXYZ(-5, 0, 0), params, index, d));
    EXPECT_EQ(index, 0);
    EXPECT_FLOAT_EQ(d, 36.0f + 4.0f + 9.0f);
    pcl::Indices idx;
    std::vector<float> dists;
    EXPECT_EQ(tree.nearestKSearch(pcl::PointXYZ(0, 0, 0), 5, params, idx, dists), 1);
    EXPECT_EQ(tree.radiusSearch(pcl::PointXYZ(1, 2, 3.5f), 0.5, params, idx, dists), 1);
    EXPECT_EQ(tree.radiusSearch(pcl::PointXYZ(1, 2, 3.5f), 0.49, params, idx, dists), 0);
  }
}

TEST(ApproximateKdTree, EmptyAndAllNanCloudsFindNothing)
{
  Cloud::Ptr empty(new Cloud);
  Cloud::Ptr all_nan(new Cloud);
  for (int i = 0; i < 10; ++i)
    all_nan->push_back(pcl::PointXYZ(kNaN, kNaN, kNaN));
  for (const Cloud::Ptr& cloud : {empty, all_nan})
    for (const KdSearchParams& params : {kApproximate, kExact}) {
      Tree tree;
      tree.setInputCloud(cloud);
      EXPECT_TRUE(tree.empty());
      EXPECT_EQ(tree.getNumLeaves(), 0);
      int index = 5;
      pcl_semantic::KdNearestHint hint;
      float d;
      bool hit = true;
      EXPECT_FALSE(tree.nearest(pcl::PointXYZ(0, 0, 0), params, index, d));
      EXPECT_EQ(index, -1);
      EXPECT_EQ(tree.nearestHinted(pcl::PointXYZ(0, 0, 0), params, hint, d, hit), -1);
      EXPECT_FALSE(hit);
      EXPECT_EQ(tree.getLeafOf(pcl::PointXYZ(0, 0, 0)), -1);
      pcl::Indices idx{1, 2};
      std::vector<float> dists{1.f, 2.f};
      EXPECT_EQ(tree.nearestKSearch(pcl::PointXYZ(0, 0, 0), 1, params, idx, dists), 0);
      EXPECT_TRUE(idx.empty());
      EXPECT_TRUE(dists.empty());
      EXPECT_EQ(tree.nearestKSearch(pcl::PointXYZ(0, 0, 0), 4, params, idx, dists), 0);
      EXPECT_EQ(tree.radiusSearch(pcl::PointXYZ(0, 0, 0), 100.0, params, idx, dists), 0);
      EXPECT_THROW(tree.getLeafIndices(0), pcl_semantic::InputError);
    }
}

TEST(ApproximateKdTree, BadInputThrows)
{
  Tree tree;
  EXPECT_THROW(tree.setInputCloud(Cloud::ConstPtr()), pcl_semantic::InputError);
  Cloud::Ptr cloud = randomCloud(10, 1);
  pcl::IndicesPtr bad(new pcl::Indices{0, 3, 10});
  EXPECT_THROW(tree.setInputCloud(cloud, bad), pcl_semantic::InputError);
  bad->back() = -1;
  EXPECT_THROW(tree.setInputCloud(cloud, bad), pcl_semantic::InputError);
  EXPECT_THROW(tree.setBucketSize(0), pcl_semantic::InputError);
  EXPECT_THROW(tree.setMaxDistance(0.0f), pcl_semantic::InputError);
  EXPECT_THROW(tree.setMaxDistance(-1.0f), pcl_semantic::InputError);
  EXPECT_THROW(tree.setMaxDistance(kNaN), pcl_semantic::InputError);
  EXPECT_NO_THROW(tree.setMaxDistance(kInf));
}

TEST(ApproximateKdTree, NanPointsAreSkippedAndNanQueriesFindNothing)
{
  Cloud::Ptr cloud = randomCloud(1000, 21);
  for (std::size_t i = 0; i < cloud->size(); i += 3)
    (*cloud)[i].x = kNaN;
  (*cloud)[1].z = kInf;
  std::size_t finite_count = 0;
  for (const auto& p : *cloud)
    finite_count += finite(p) ? 1 : 0;
  Tree tree;
  tree.setInputCloud(cloud);
  for (const KdSearchParams& params : {kApproximate, kExact}) {
    EXPECT_EQ(tree.size(), finite_count);
    for (int leaf = 0; leaf < tree.getNumLeaves(); ++leaf)
      for (const int i : tree.getLeafIndices(leaf))
        ASSERT_TRUE(finite((*cloud)[i]));
    for (const auto& q : randomQueries(200, 22, 10.0f)) {
      int index;
      float d;
      ASSERT_TRUE(tree.nearest(q, params, index, d));
      ASSERT_TRUE(finite((*cloud)[index]));
    }
    int index;
    pcl_semantic::KdNearestHint hint;
    float d;
    bool hit;
    EXPECT_FALSE(tree.nearest(pcl::PointXYZ(kNaN, 0, 0), params, index, d));
    EXPECT_EQ(tree.nearestHinted(pcl::PointXYZ(kNaN, 0, 0), params, hint, d, hit), -1);
    EXPECT_EQ(hint.leaf, -1);
    pcl::Indices idx;
    std::vector<float> dists;
    EXPECT_EQ(tree.nearestKSearch(pcl::PointXYZ(0, kInf, 0), 3, params, idx, dists), 0);
    EXPECT_EQ(tree.radiusSearch(pcl::PointXYZ(0, 0, kNaN), 3.0, params, idx, dists), 0);
  }
  expectExactEqualsBruteForce(tree, *cloud, allIndices(*cloud), randomQueries(200, 23, 11.0f));
}

TEST(ApproximateKdTree, IndicesAreHonouredAndResultsIndexTheCloud)
{
  const Cloud::Ptr cloud = randomCloud(2000, 31);
  pcl::IndicesPtr subset(new pcl::Indices);
  std::vector<int> candidates;
  for (int i = 0; i < 2000; i += 3) {
    subset->push_back(i);
    candidates.push_back(i);
  }
  Tree tree;
  tree.setInputCloud(cloud, subset);
  EXPECT_EQ(tree.getIndices(), subset);
  EXPECT_EQ(tree.size(), subset->size());
  expectExactEqualsBruteForce(tree, *cloud, candidates, randomQueries(200, 32, 10.0f));
  // Approximate answers are members of the subset too.
  for (const auto& q : randomQueries(200, 33, 10.0f)) {
    int index;
    float d;
    ASSERT_TRUE(tree.nearest(q, kApproximate, index, d));
    ASSERT_EQ(index % 3, 0);
  }
}

TEST(ApproximateKdTree, MaxDistance)
{
  const Cloud::Ptr cloud = randomCloud(2000, 41);
  const auto queries = randomQueries(300, 42, 14.0f);
  Tree tree;
  tree.setInputCloud(cloud);
  const float max_sq = 0.8f * 0.8f;
  expectExactEqualsBruteForce(tree, *cloud, allIndices(*cloud), queries, 0.8f);
  int found = 0, not_found = 0;
  const Tree& approx = tree;
  for (const auto& q : queries) {
    int index;
    float d;
    const bool ok = approx.nearest(q, {KdSearchMode::Approximate, 0.8f}, index, d);
    // Without the limit: the bucket's closest point; with it: that point if near enough.
    const auto bucket = approx.getLeafIndices(approx.getLeafOf(q));
    std::vector<std::pair<float, int>> in_bucket;
    for (const int i : bucket)
      in_bucket.emplace_back(sqDist((*cloud)[i], q), i);
    const auto closest = *std::min_element(in_bucket.begin(), in_bucket.end());
    ASSERT_EQ(ok, closest.first <= max_sq);
    if (ok) {
      ASSERT_EQ(index, closest.second);
      ++found;
    }
    else
      ++not_found;
  }
  EXPECT_GT(found, 10);
  EXPECT_GT(not_found, 10);
  // radiusSearch's radius bounds too, whichever is smaller.
  pcl::Indices idx;
  std::vector<float> dists;
  for (const auto& q : queries) {
    const auto truth = bruteAll(*cloud, allIndices(*cloud), q, 1.5f * 1.5f);
    ASSERT_EQ(tree.radiusSearch(q, 1.5, kExact, idx, dists), static_cast<int>(truth.size()));
    for (std::size_t j = 0; j < truth.size(); ++j) {
      ASSERT_EQ(idx[j], truth[j].second);
      ASSERT_EQ(dists[j], truth[j].first);
    }
  }
  for (const auto& q : queries) {
    const auto truth = bruteAll(*cloud, allIndices(*cloud), q, 1.0f);
    ASSERT_EQ(tree.radiusSearch(q, 1.5, {KdSearchMode::Exact, 1.0f}, idx, dists),
              static_cast<int>(truth.size()));
  }
}

TEST(ApproximateKdTree, ApproximateReturnsClosestPointOfTheQueryBucket)
{
  const Cloud::Ptr cloud = randomCloud(5000, 51);
  // Half the queries near cloud points (as in ICP), half anywhere, also outside the cloud.
  std::vector<pcl::PointXYZ> queries = randomQueries(1000, 52, 11.0f);
  std::mt19937 rng(53);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  for (std::size_t i = 0; i < 1000; ++i) {
    const auto& p = (*cloud)[i];
    queries.emplace_back(p.x + noise(rng), p.y + noise(rng), p.z + noise(rng));
  }
  for (const KdSplitRule rule : {KdSplitRule::Median, KdSplitRule::BoxCentre})
    for (const int bucket : {1, 3, 10, 32}) {
      Tree tree;
      tree.setSplitRule(rule);
      tree.setBucketSize(bucket);
      tree.setInputCloud(cloud);
      std::size_t leaf_points = 0;
      for (int leaf = 0; leaf < tree.getNumLeaves(); ++leaf) {
        const auto members = tree.getLeafIndices(leaf);
        ASSERT_GE(members.size(), 1u);
        ASSERT_LE(members.size(), static_cast<std::size_t>(bucket));
        leaf_points += members.size();
      }
      ASSERT_EQ(leaf_points, cloud->size());
      int exact_equal = 0, exact_equal_near = 0;
      for (std::size_t qi = 0; qi < queries.size(); ++qi) {
        const auto& q = queries[qi];
        const int leaf = tree.getLeafOf(q);
        ASSERT_GE(leaf, 0);
        const auto cell = tree.getLeafCell(leaf);
        const float qv[3] = {q.x, q.y, q.z};
        for (int a = 0; a < 3; ++a) {
          ASSERT_GE(qv[a], cell.min[a]);
          ASSERT_LT(qv[a], cell.max[a]);
        }
        std::vector<int> members;
        for (const int i : tree.getLeafIndices(leaf))
          members.push_back(i);
        const auto bucket_truth = bruteAll(*cloud, members, q);
        int index;
        float d;
        ASSERT_TRUE(tree.nearest(q, kApproximate, index, d));
        ASSERT_EQ(index, bucket_truth[0].second);
        ASSERT_EQ(d, bucket_truth[0].first);
        int exact_index;
        float exact_d;
        ASSERT_TRUE(tree.nearest(q, kExact, exact_index, exact_d));
        ASSERT_GE(d, exact_d); // never closer than the true nearest neighbour
        exact_equal += index == exact_index ? 1 : 0;
        exact_equal_near += index == exact_index && qi >= 1000 ? 1 : 0;
        // k > 1: the k closest of the bucket.
        pcl::Indices idx;
        std::vector<float> dists;
        const int n = tree.nearestKSearch(q, 3, kApproximate, idx, dists);
        ASSERT_EQ(n, std::min<int>(3, static_cast<int>(members.size())));
        for (int j = 0; j < n; ++j)
          ASSERT_EQ(idx[j], bucket_truth[j].second);
      }
      // The approximation is a good one near the cloud (most answers exact), but it is not the
      // exact search.
      std::printf("bucket %d rule %d: exact answers %d / 1000 near, %d / 2000 all\n", bucket,
                  static_cast<int>(rule), exact_equal_near, exact_equal);
      EXPECT_GT(exact_equal_near, 500);
      EXPECT_LT(exact_equal, static_cast<int>(queries.size()));
    }
}

TEST(ApproximateKdTree, ApproximateFindsACloudPointItself)
{
  // Every point lies in its own leaf's cell, so querying a target point returns it (ICP at the
  // solution pairs points with themselves).
  const Cloud::Ptr cloud = randomCloud(3000, 61);
  for (const KdSplitRule rule : {KdSplitRule::Median, KdSplitRule::BoxCentre}) {
    Tree tree;
    tree.setSplitRule(rule);
    tree.setInputCloud(cloud);
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      int index;
      float d;
      ASSERT_TRUE(tree.nearest((*cloud)[i], kApproximate, index, d));
      ASSERT_EQ(index, static_cast<int>(i));
      ASSERT_EQ(d, 0.0f);
    }
  }
}

TEST(ApproximateKdTree, HintedEqualsApproximate)
{
  const Cloud::Ptr cloud = randomCloud(5000, 71);
  Tree tree;
  tree.setInputCloud(cloud);
  // Mode Exact is ignored by nearestHinted: always the approximate answer.
  const KdSearchParams approximate{KdSearchMode::Approximate, 2.0f};
  const KdSearchParams exact{KdSearchMode::Exact, 2.0f};
  std::vector<pcl::PointXYZ> queries = randomQueries(3000, 72, 10.0f);
  std::vector<pcl_semantic::KdNearestHint> hints(queries.size());
  hints[0].leaf = 1 << 30; // of no tree: just a miss
  hints[1].leaf = -7;
  std::mt19937 rng(73);
  std::normal_distribution<float> step(0.0f, 0.02f);
  std::size_t hits = 0, misses = 0;
  for (int round = 0; round < 4; ++round) {
    for (std::size_t i = 0; i < queries.size(); ++i) {
      int index;
      float d = -1.0f, cached_d = -1.0f;
      const bool ok = tree.nearest(queries[i], approximate, index, d);
      bool hit;
      const int cached =
          tree.nearestHinted(queries[i], i % 2 ? approximate : exact, hints[i], cached_d, hit);
      ASSERT_EQ(cached, ok ? index : -1);
      if (ok)
        ASSERT_EQ(cached_d, d);
      ASSERT_EQ(hints[i].leaf, tree.getLeafOf(queries[i]));
      if (round == 0)
        ASSERT_FALSE(hit);
      else
        (hit ? hits : misses) += 1;
      queries[i].x += step(rng); // ICP moves the source a little each iteration
      queries[i].y += step(rng);
      queries[i].z += step(rng);
    }
  }
  EXPECT_GT(hits, misses); // small moves mostly stay in the leaf
  EXPECT_GT(misses, 0u);
}

TEST(ApproximateKdTree, PerCallParamsEqualThePclInterfaceDefaults)
{
  // One tree answers every (mode, max distance) passed per call as a tree whose PCL-interface
  // defaults (setSearchMode / setMaxDistance) are those, and the calls leave its defaults alone.
  const Cloud::Ptr cloud = randomCloud(3000, 121);
  const auto queries = randomQueries(300, 122, 12.0f);
  Tree shared;
  shared.setInputCloud(cloud);
  pcl::Indices idx, ref_idx;
  std::vector<float> d, ref_d;
  for (const KdSearchMode mode : {KdSearchMode::Approximate, KdSearchMode::Exact})
    for (const float max_distance : {kInf, 0.8f, 0.3f}) {
      Tree configured(mode);
      configured.setMaxDistance(max_distance);
      configured.setInputCloud(cloud);
      const KdSearchParams params{mode, max_distance};
      const KdSearchParams approximate{KdSearchMode::Approximate, max_distance};
      std::vector<pcl_semantic::KdNearestHint> hints(queries.size());
      for (std::size_t qi = 0; qi < queries.size(); ++qi) {
        const auto& q = queries[qi];
        int index = -2, approx_index;
        float sq = -1.0f, approx_sq;
        // nearest is the k = 1 search.
        const bool found = shared.nearest(q, params, index, sq);
        ASSERT_EQ(found ? 1 : 0, configured.nearestKSearch(q, 1, ref_idx, ref_d));
        if (found) {
          ASSERT_EQ(index, ref_idx[0]);
          ASSERT_EQ(sq, ref_d[0]);
        }
        // The hinted search is the approximate one, in any mode.
        bool hit;
        const bool approx_found = shared.nearest(q, approximate, approx_index, approx_sq);
        ASSERT_EQ(shared.nearestHinted(q, params, hints[qi], sq, hit),
                  approx_found ? approx_index : -1);
        ASSERT_EQ(hints[qi].leaf, shared.getLeafOf(q));
        for (const int k : {1, 5}) {
          ASSERT_EQ(shared.nearestKSearch(q, k, params, idx, d),
                    configured.nearestKSearch(q, k, ref_idx, ref_d));
          ASSERT_EQ(idx, ref_idx);
          ASSERT_EQ(d, ref_d);
        }
        for (const unsigned max_nn : {0u, 3u}) {
          ASSERT_EQ(shared.radiusSearch(q, 1.0, params, idx, d, max_nn),
                    configured.radiusSearch(q, 1.0, ref_idx, ref_d, max_nn));
          ASSERT_EQ(idx, ref_idx);
          ASSERT_EQ(d, ref_d);
        }
      }
    }
  EXPECT_EQ(shared.getSearchMode(), KdSearchMode::Approximate);
  EXPECT_EQ(shared.getMaxDistance(), kInf);
}

TEST(ApproximateKdTree, DeprecatedNearestUsesThePclInterfaceDefaults)
{
  // Until its last caller passes KdSearchParams: the parameter-less nearest reads the defaults.
  const Cloud::Ptr cloud = randomCloud(2000, 141);
  for (const KdSearchMode mode : {KdSearchMode::Approximate, KdSearchMode::Exact}) {
    Tree tree(mode);
    tree.setMaxDistance(0.5f);
    tree.setInputCloud(cloud);
    const KdSearchParams params{mode, 0.5f};
    for (const auto& q : randomQueries(300, 142, 11.0f)) {
      int index, ref_index;
      float sq = -1.0f, ref_sq = -1.0f;
      ASSERT_EQ(tree.nearest(q, index, sq), tree.nearest(q, params, ref_index, ref_sq));
      ASSERT_EQ(index, ref_index);
      ASSERT_EQ(sq, ref_sq);
    }
  }
}

TEST(ApproximateKdTree, ParamsMaxDistanceEdgeCases)
{
  const Cloud::Ptr cloud = randomCloud(500, 131);
  Tree tree;
  tree.setInputCloud(cloud);
  pcl::Indices idx;
  std::vector<float> d;
  for (const KdSearchMode mode : {KdSearchMode::Approximate, KdSearchMode::Exact}) {
    int index;
    float sq;
    // 0: only a coinciding point (a point at exactly the max distance is included).
    ASSERT_TRUE(tree.nearest((*cloud)[7], {mode, 0.0f}, index, sq));
    EXPECT_EQ(index, 7);
    EXPECT_EQ(sq, 0.0f);
    EXPECT_FALSE(tree.nearest(pcl::PointXYZ(100, 0, 0), {mode, 0.0f}, index, sq));
    // Negative or NaN: nothing, no exception.
    for (const float bad : {-1.0f, kNaN}) {
      const KdSearchParams params{mode, bad};
      EXPECT_FALSE(tree.nearest((*cloud)[7], params, index, sq));
      EXPECT_EQ(index, -1);
      pcl_semantic::KdNearestHint hint;
      bool hit;
      EXPECT_EQ(tree.nearestHinted((*cloud)[7], params, hint, sq, hit), -1);
      EXPECT_EQ(tree.nearestKSearch((*cloud)[7], 3, params, idx, d), 0);
      EXPECT_EQ(tree.radiusSearch((*cloud)[7], 5.0, params, idx, d), 0);
      EXPECT_EQ(tree.radiusSearch((*cloud)[7], 5.0, params, idx, d, 2), 0);
    }
  }
}

TEST(ApproximateKdTree, KSearchAndRadiusSearchContract)
{
  const Cloud::Ptr cloud = randomCloud(1500, 81);
  const auto queries = randomQueries(100, 82, 10.0f);
  Tree tree;
  tree.setInputCloud(cloud);
  pcl::Indices idx;
  std::vector<float> d;
  EXPECT_EQ(tree.nearestKSearch(queries[0], 0, kExact, idx, d), 0);
  EXPECT_EQ(tree.nearestKSearch(queries[0], -3, kExact, idx, d), 0);
  EXPECT_EQ(tree.nearestKSearch(queries[0], 5000, kExact, idx, d), 1500); // k > size: all

  EXPECT_TRUE(std::is_sorted(d.begin(), d.end()));
  for (const auto& q : queries) {
    const auto truth = bruteAll(*cloud, allIndices(*cloud), q, 2.0f * 2.0f);
    // Unlimited: all within the radius, sorted.
    ASSERT_EQ(tree.radiusSearch(q, 2.0, kExact, idx, d), static_cast<int>(truth.size()));
    ASSERT_EQ(idx.size(), truth.size());
    ASSERT_EQ(d.size(), truth.size());
    for (std::size_t j = 0; j < truth.size(); ++j) {
      ASSERT_EQ(idx[j], truth[j].second);
      ASSERT_EQ(d[j], truth[j].first);
    }
    // max_nn: the max_nn closest of them.
    const int n = tree.radiusSearch(q, 2.0, kExact, idx, d, 4);
    ASSERT_EQ(n, std::min<int>(4, static_cast<int>(truth.size())));
    for (int j = 0; j < n; ++j)
      ASSERT_EQ(idx[j], truth[j].second);
    // Unsorted: the same set.
    tree.setSortedResults(false);
    ASSERT_EQ(tree.radiusSearch(q, 2.0, kExact, idx, d), static_cast<int>(truth.size()));
    std::vector<std::pair<float, int>> got;
    for (std::size_t j = 0; j < idx.size(); ++j)
      got.emplace_back(d[j], idx[j]);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, truth);
    tree.setSortedResults(true);
    ASSERT_EQ(tree.radiusSearch(q, -1.0, kExact, idx, d), 0);
  }
  // Approximate radius search: the bucket's points within the radius, sorted.
  for (const auto& q : queries) {
    std::vector<int> members;
    for (const int i : tree.getLeafIndices(tree.getLeafOf(q)))
      members.push_back(i);
    const auto truth = bruteAll(*cloud, members, q, 1.0f);
    ASSERT_EQ(tree.radiusSearch(q, 1.0, kApproximate, idx, d), static_cast<int>(truth.size()));
    for (std::size_t j = 0; j < truth.size(); ++j)
      ASSERT_EQ(idx[j], truth[j].second);
    ASSERT_EQ(tree.nearestKSearch(q, 100, kApproximate, idx, d),
              static_cast<int>(members.size()));
    ASSERT_TRUE(std::is_sorted(d.begin(), d.end()));
  }
}

TEST(ApproximateKdTree, RebuildsWhenBucketSizeChanges)
{
  const Cloud::Ptr cloud = randomCloud(4000, 91);
  Tree tree;
  tree.setSplitRule(KdSplitRule::Median);
  tree.setBucketSize(4);
  tree.setInputCloud(cloud);
  const int leaves_small = tree.getNumLeaves();
  tree.setBucketSize(32);
  EXPECT_LT(tree.getNumLeaves(), leaves_small / 4);
  EXPECT_EQ(tree.size(), cloud->size());
  // A balanced (median) tree of 4000 points in buckets of <= 32: depth log2(4000/32) + 1.
  EXPECT_LE(tree.getDepth(), 9);
}

TEST(ApproximateKdTree, ConcurrentQueriesEqualSequential)
{
  const Cloud::Ptr cloud = randomCloud(20000, 101);
  const auto queries = randomQueries(20000, 102, 11.0f);
  Tree tree;
  tree.setInputCloud(cloud);
  for (const KdSearchParams& params : {kApproximate, kExact}) {
    const std::size_t n = queries.size();
    std::vector<int> seq_index(n), seq_knn(n), par_index(n, -9), par_knn(n, -9);
    std::vector<float> seq_d(n), par_d(n);
    pcl::Indices idx;
    std::vector<float> d;
    for (std::size_t i = 0; i < n; ++i) {
      tree.nearest(queries[i], params, seq_index[i], seq_d[i]);
      tree.nearestKSearch(queries[i], 4, params, idx, d);
      seq_knn[i] = idx.back();
    }
    // The test binary is not built with OpenMP: plain threads make the same concurrent calls.
    const unsigned num_threads = 4;
    std::vector<std::thread> threads;
    for (unsigned t = 0; t < num_threads; ++t)
      threads.emplace_back([&, t] {
        pcl::Indices local_idx;
        std::vector<float> local_d;
        for (std::size_t i = t; i < n; i += num_threads) {
          tree.nearest(queries[i], params, par_index[i], par_d[i]);
          tree.nearestKSearch(queries[i], 4, params, local_idx, local_d);
          par_knn[i] = local_idx.back();
        }
      });
    for (auto& th : threads)
      th.join();
    EXPECT_EQ(seq_index, par_index);
    EXPECT_EQ(seq_d, par_d);
    EXPECT_EQ(seq_knn, par_knn);
  }
}

namespace
{
/// Points on the walls, floor and furniture of a small room: no symmetry, so ICP has one answer.
Cloud::Ptr
syntheticRoom(unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Cloud::Ptr cloud(new Cloud);
  for (int i = 0; i < 1500; ++i) {
    const float a = u(rng), b = u(rng);
    cloud->push_back(pcl::PointXYZ(4.0f * a, 3.0f * b, 0.0f));  // floor 4 x 3
    cloud->push_back(pcl::PointXYZ(0.0f, 3.0f * a, 2.5f * b));  // wall x = 0
    cloud->push_back(pcl::PointXYZ(4.0f * a, 3.0f, 2.5f * b));  // wall y = 3
    cloud->push_back(pcl::PointXYZ(1.0f + 0.6f * a, 0.5f + 0.4f * b, 0.8f)); // table top
    cloud->push_back(pcl::PointXYZ(2.5f + 0.3f * a, 0.2f, 1.6f * b));       // cabinet side
  }
  return cloud;
}
} // namespace

TEST(ApproximateKdTree, DropInForPclIterativeClosestPoint)
{
  const Cloud::Ptr target = syntheticRoom(111);
  Eigen::Affine3f truth = Eigen::Affine3f::Identity();
  truth.translate(Eigen::Vector3f(0.08f, -0.05f, 0.03f));
  truth.rotate(Eigen::AngleAxisf(0.06f, Eigen::Vector3f::UnitZ()));
  // source = truth^-1 * (another sampling of the same room), so aligning source onto target
  // must recover `truth` up to the sampling noise.
  Cloud::Ptr source(new Cloud);
  pcl::transformPointCloud(*syntheticRoom(112), *source, Eigen::Affine3f(truth.inverse()));

  for (const KdSearchMode mode : {KdSearchMode::Approximate, KdSearchMode::Exact}) {
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    Tree::Ptr tree(new Tree(mode));
    icp.setSearchMethodTarget(tree); // the one line that swaps FLANN for this tree
    icp.setInputSource(source);
    icp.setInputTarget(target);
    icp.setMaxCorrespondenceDistance(0.5);
    icp.setMaximumIterations(200);
    icp.setTransformationEpsilon(1e-12);
    icp.setEuclideanFitnessEpsilon(1e-12);
    Cloud aligned;
    icp.align(aligned);
    EXPECT_EQ(tree->getInputCloud(), target) << "ICP built our tree on its target";
    EXPECT_EQ(tree->size(), target->size());
    ASSERT_TRUE(icp.hasConverged());
    const Eigen::Matrix4f error = icp.getFinalTransformation() * truth.inverse().matrix();
    const float translation_error = error.topRightCorner<3, 1>().norm();
    const float rotation_error = (error.topLeftCorner<3, 3>() - Eigen::Matrix3f::Identity()).norm();
    std::printf("%s search: ICP ends %.2f mm, %.4f (rotation matrix norm) from the truth\n",
                mode == KdSearchMode::Exact ? "exact" : "approximate", 1e3 * translation_error,
                rotation_error);
    // Start 10 cm / 3.4 degrees off; the two samplings are 6 cm apart.  Exact search ends
    // within the sampling noise (2.4 mm measured); approximate pairs cost some accuracy (about
    // 1 cm measured with point-to-point ICP, which has no d_max schedule).
    const float tolerance = mode == KdSearchMode::Exact ? 4e-3f : 2e-2f;
    EXPECT_LT(translation_error, tolerance) << icp.getFinalTransformation();
    EXPECT_LT(rotation_error, tolerance);
  }
}

namespace
{
/// 64-bit FNV-1a over 32-bit words.
struct Fnv
{
  std::uint64_t h = 1469598103934665603ull;
  void
  add(std::uint32_t v)
  {
    h = (h ^ v) * 1099511628211ull;
  }
  void
  add(int v) { add(static_cast<std::uint32_t>(v)); }
  void
  add(float v)
  {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    add(bits);
  }
};

using test_support::Lcg;

/// 6000 points on dyadic coordinates (duplicates included: ties), clustered on planes like a scan.
Cloud::Ptr
dyadicCloud()
{
  Lcg g{12345};
  Cloud::Ptr cloud(new Cloud);
  for (int i = 0; i < 6000; ++i) {
    pcl::PointXYZ p(g.dyadic(8), g.dyadic(8), g.dyadic(2));
    switch (g.next() % 4) {
    case 0: p.z = -1.0f; break;          // floor
    case 1: p.y = 3.0f; break;           // wall
    case 2: p.x = std::round(p.x); break; // ribs: many equal x
    default: break;
    }
    cloud->push_back(p);
    if (i % 50 == 0)
      cloud->push_back(p); // a duplicate with a larger index
  }
  return cloud;
}

std::vector<pcl::PointXYZ>
dyadicQueries(std::size_t n)
{
  Lcg g{777};
  std::vector<pcl::PointXYZ> q;
  for (std::size_t i = 0; i < n; ++i)
    q.emplace_back(g.dyadic(9), g.dyadic(9), g.dyadic(3));
  return q;
}

/// The approximate answers (nearest, hinted, 3-NN, radius 0.5 m) and the buckets of a tree,
/// hashed: what the pins below compare with the answers of the tree before the speed work.
std::uint64_t
answersHash(const Tree& tree, const std::vector<pcl::PointXYZ>& queries, float max_distance)
{
  Fnv f;
  const KdSearchParams approx{KdSearchMode::Approximate, max_distance};
  pcl::Indices k_idx;
  std::vector<float> k_d;
  std::vector<pcl_semantic::KdNearestHint> hints(queries.size());
  for (int pass = 0; pass < 3; ++pass)
    for (std::size_t i = 0; i < queries.size(); ++i) {
      pcl::PointXYZ q = queries[i];
      q.x += 0.0625f * pass; // moved queries: cache hits and misses
      int index = -2;
      float d = -1.0f;
      const bool found = tree.nearest(q, approx, index, d);
      f.add(found ? index : -1);
      if (found)
        f.add(d);
      bool hit = false;
      float cached_d = -1.0f;
      const int cached = tree.nearestHinted(q, approx, hints[i], cached_d, hit);
      EXPECT_EQ(cached, found ? index : -1);
      if (found)
        EXPECT_EQ(cached_d, d);
      if (pass > 0)
        continue;
      const int n = tree.nearestKSearch(q, 3, approx, k_idx, k_d);
      f.add(n);
      for (int j = 0; j < n; ++j) {
        f.add(k_idx[j]);
        f.add(k_d[j]);
      }
      const int r = tree.radiusSearch(q, 0.5, approx, k_idx, k_d);
      f.add(r);
      for (int j = 0; j < r; ++j)
        f.add(k_idx[j]);
    }
  // The buckets as sets with their cells, in an order that does not depend on the layout.
  std::vector<std::vector<int>> buckets;
  for (int leaf = 0; leaf < tree.getNumLeaves(); ++leaf) {
    pcl::Indices members = tree.getLeafIndices(leaf);
    std::sort(members.begin(), members.end());
    std::vector<int> key(members.begin(), members.end());
    const Tree::Box cell = tree.getLeafCell(leaf);
    for (int a = 0; a < 3; ++a) {
      std::uint32_t lo, hi;
      std::memcpy(&lo, &cell.min[a], 4);
      std::memcpy(&hi, &cell.max[a], 4);
      key.push_back(static_cast<int>(lo));
      key.push_back(static_cast<int>(hi));
    }
    buckets.push_back(key);
  }
  std::sort(buckets.begin(), buckets.end());
  f.add(static_cast<int>(buckets.size()));
  f.add(tree.getDepth());
  for (const auto& b : buckets)
    for (const int v : b)
      f.add(v);
  return f.h;
}
} // namespace

// Pins the approximate answers of the speed work (issue 14): the tree of the same points must
// give the same buckets and the same answers as the tree measured in docs/bench.  The clouds
// and queries are dyadic, so the expected hashes hold on every platform.
TEST(ApproximateKdTree, ApproximateAnswersArePinned)
{
  const Cloud::Ptr cloud = dyadicCloud();
  const auto queries = dyadicQueries(3000);
  struct Case
  {
    KdSplitRule rule;
    int bucket;
    float max_distance;
    std::uint64_t expected;
  };
  const Case cases[] = {
      {KdSplitRule::BoxCentre, 10, kInf, 0x605b7ef399584ffeull},
      {KdSplitRule::BoxCentre, 10, 0.25f, 0x6c590c3ee7f2ff38ull},
      {KdSplitRule::BoxCentre, 1, kInf, 0xcd72f040e079e8d3ull},
      {KdSplitRule::BoxCentre, 4, 0.5f, 0xa3a8d8deaf42dbb6ull},
      {KdSplitRule::Median, 10, kInf, 0x21fc1da41b1c1987ull},
      {KdSplitRule::Median, 7, 0.25f, 0x68a71de52dd548b2ull},
  };
  for (const Case& c : cases) {
    Tree tree;
    tree.setSplitRule(c.rule);
    tree.setBucketSize(c.bucket);
    tree.setInputCloud(cloud);
    const std::uint64_t h = answersHash(tree, queries, c.max_distance);
    std::printf("pin rule %d bucket %d max %g: 0x%016llxull\n", static_cast<int>(c.rule), c.bucket,
                c.max_distance, static_cast<unsigned long long>(h));
    EXPECT_EQ(h, c.expected);
    // Exact mode is brute force on the same points (ties to the smaller index).
    expectExactEqualsBruteForce(tree, *cloud, allIndices(*cloud),
                                std::vector<pcl::PointXYZ>(queries.begin(), queries.begin() + 300),
                                c.max_distance);
  }
}

namespace
{
/// The leaf cache's contract from the public interface: the approximate answer, a hit when
/// the query is still in the leaf of the last call (`leaf_hint`; -1: none), which it updates.
int
leafCacheReference(const Tree& tree, const pcl::PointXYZ& q, const KdSearchParams& params, int& leaf_hint,
                   float& sq_dist, bool& hit)
{
  const int leaf = tree.getLeafOf(q);
  hit = leaf >= 0 && leaf == leaf_hint;
  if (leaf >= 0)
    leaf_hint = leaf;
  int index;
  if (!tree.nearest(q, {KdSearchMode::Approximate, params.max_distance}, index, sq_dist))
    return -1;
  return index;
}

/// nearestHinted against the leaf cache's contract on the same moving queries: the same index,
/// the same squared distance bits, the same cache_hit and leaf hint; returns the ball hits.
std::size_t
expectHintedKeepsTheContract(const Tree& tree, std::vector<pcl::PointXYZ> queries, float sigma, int rounds,
                         unsigned seed, std::vector<pcl_semantic::KdNearestHint>& hinted, std::vector<int>& hints)
{
  const KdSearchParams approximate{KdSearchMode::Approximate, 0.5f};
  if (hints.size() != queries.size())
    hints.assign(queries.size(), -1);
  if (hinted.size() != queries.size())
    hinted.assign(queries.size(), pcl_semantic::KdNearestHint());
  std::mt19937 rng(seed);
  std::normal_distribution<float> step(0.0f, sigma);
  std::size_t ball_hits = 0;
  for (int round = 0; round < rounds; ++round) {
    for (std::size_t i = 0; i < queries.size(); ++i) {
      float d = -1.0f, hinted_d = -1.0f;
      bool hit = false, hinted_hit = false;
      const int cached = leafCacheReference(tree, queries[i], approximate, hints[i], d, hit);
      const pcl_semantic::KdNearestHint before = hinted[i];
      const int answer = tree.nearestHinted(queries[i], approximate, hinted[i], hinted_d, hinted_hit);
      EXPECT_EQ(answer, cached) << "round " << round << " query " << i;
      if (cached >= 0)
        EXPECT_EQ(std::memcmp(&d, &hinted_d, sizeof d), 0) << d << " " << hinted_d;
      EXPECT_EQ(hinted_hit, hit);
      EXPECT_EQ(hinted[i].leaf, hints[i]);
      // A ball hit leaves the hint as it was.
      if (before.radius_sq > 0.f && before.tree == hinted[i].tree && hinted_hit &&
          std::memcmp(&before, &hinted[i], sizeof before) == 0)
        ++ball_hits;
      queries[i].x += step(rng);
      queries[i].y += step(rng);
      queries[i].z += step(rng);
    }
  }
  return ball_hits;
}
} // namespace

TEST(ApproximateKdTree, HintedKeepsTheLeafCachesContract)
{
  const Cloud::Ptr cloud = randomCloud(5000, 81);
  Tree tree;
  tree.setInputCloud(cloud);
  std::vector<pcl::PointXYZ> queries = randomQueries(3000, 82, 10.0f);
  // Some queries on the points themselves, and between two points (ties of the scan).
  for (std::size_t i = 0; i < 200; ++i)
    queries[i] = (*cloud)[i];
  std::vector<pcl_semantic::KdNearestHint> hinted;
  std::vector<int> hints;
  // ICP-like moves: large first, then small, then tiny.
  for (const float sigma : {0.05f, 0.005f, 0.0005f, 0.0f}) {
    const std::size_t ball_hits = expectHintedKeepsTheContract(tree, queries, sigma, 3, 83, hinted, hints);
    if (sigma < 0.001f)
      EXPECT_GT(ball_hits, queries.size()); // small moves mostly stay in their ball
  }
}

TEST(ApproximateKdTree, HintedHandlesTiesDuplicatesAndOtherTrees)
{
  // A dyadic grid with duplicates: many exactly equal distances.
  Cloud::Ptr cloud(new Cloud);
  for (int x = 0; x < 16; ++x)
    for (int y = 0; y < 16; ++y)
      for (int k = 0; k < 1 + (x + y) % 3; ++k)
        cloud->push_back(pcl::PointXYZ(0.125f * x, 0.125f * y, 0.0f));
  Tree tree;
  tree.setInputCloud(cloud);
  std::vector<pcl::PointXYZ> queries;
  for (int x = 0; x < 64; ++x)
    for (int y = 0; y < 64; ++y)
      queries.emplace_back(0.03125f * x - 0.1f, 0.03125f * y - 0.1f, 0.0625f * (x % 3));
  std::vector<pcl_semantic::KdNearestHint> hinted;
  std::vector<int> hints;
  expectHintedKeepsTheContract(tree, queries, 0.001f, 4, 91, hinted, hints);
  // Hints of another tree (and of this tree before a rebuild) are misses, never answers (the
  // leaf cache starts afresh with them).
  Tree other;
  other.setInputCloud(randomCloud(2000, 92, 2.0f));
  std::vector<int> other_hints;
  expectHintedKeepsTheContract(other, queries, 0.001f, 2, 93, hinted, other_hints);
  tree.setBucketSize(4); // a rebuild
  std::vector<int> rebuilt_hints;
  expectHintedKeepsTheContract(tree, queries, 0.001f, 2, 94, hinted, rebuilt_hints);
  // Far-off queries, beyond the max distance: -1, the hint still kept up.
  std::vector<pcl::PointXYZ> far(queries.size(), pcl::PointXYZ(50.0f, 50.0f, 50.0f));
  expectHintedKeepsTheContract(tree, far, 0.001f, 3, 95, hinted, rebuilt_hints);
  // A non-finite query finds nothing and keeps the hint.
  pcl_semantic::KdNearestHint hint;
  float d;
  bool hit;
  EXPECT_GE(tree.nearestHinted(pcl::PointXYZ(0.1f, 0.1f, 0.f), KdSearchParams{}, hint, d, hit), 0);
  const pcl_semantic::KdNearestHint kept = hint;
  EXPECT_EQ(tree.nearestHinted(pcl::PointXYZ(kNaN, 0.f, 0.f), KdSearchParams{}, hint, d, hit), -1);
  EXPECT_FALSE(hit);
  EXPECT_EQ(std::memcmp(&kept, &hint, sizeof hint), 0);
}

TEST(ApproximateKdTree, HintedOnOneLeafTree)
{
  // One bucket, an infinite cell: every later query is a ball hit (or a tie).
  Cloud::Ptr cloud(new Cloud);
  cloud->push_back(pcl::PointXYZ(1.f, 2.f, 3.f));
  cloud->push_back(pcl::PointXYZ(-1.f, 0.5f, 0.f));
  Tree tree;
  tree.setInputCloud(cloud);
  std::vector<pcl::PointXYZ> queries = randomQueries(500, 101, 4.0f);
  std::vector<pcl_semantic::KdNearestHint> hinted;
  std::vector<int> hints;
  expectHintedKeepsTheContract(tree, queries, 0.01f, 4, 102, hinted, hints);
}

TEST(ApproximateKdTree, KeepsAboutTwentySixBytesPerPointAndNoBuildScratch)
{
  // The coordinates (12 B a point, padded to groups of 4), an index (4 B), nodes and leaves;
  // the 16-byte build scratch is freed after the build (it would make about 42 B).
  for (const std::size_t n : {std::size_t(2000), std::size_t(40000)}) {
    const Cloud::Ptr cloud = randomCloud(n, 151);
    pcl_semantic::ApproximateKdTree<pcl::PointXYZ> tree;
    EXPECT_EQ(tree.getMemoryBytes(), 0u);
    tree.setInputCloud(cloud);
    const double per_point = static_cast<double>(tree.getMemoryBytes()) / n;
    EXPECT_GT(per_point, 16.0) << n << " points";
    EXPECT_LT(per_point, 32.0) << n << " points";
    tree.setBucketSize(4); // a rebuild keeps no scratch either
    EXPECT_LT(static_cast<double>(tree.getMemoryBytes()) / n, 40.0) << n << " points, bucket 4";
  }
}
