#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/detail/same_label_pairing.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

using namespace pcl_semantic;
using Cloud = pcl::PointCloud<PointXYZSemantic>;
using Forest = KdTreeForest<PointXYZSemantic>;
using Tree = ApproximateKdTree<PointXYZSemantic>;

namespace
{
constexpr std::uint32_t kArtefact = static_cast<std::uint32_t>(SemanticLabel::Artefact);

/// Random labelled points in a 4 m × 4 m × 2 m box: every label, some artefacts, a label
/// outside SemanticLabel (7) and a few NaN points.
Cloud::Ptr
randomCloud(std::size_t n, std::uint32_t seed, bool with_floor = true)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-2.f, 2.f), z(0.f, 2.f);
  std::uniform_int_distribution<int> label(0, 5);
  Cloud::Ptr cloud(new Cloud);
  for (std::size_t i = 0; i < n; ++i) {
    int l = label(rng);
    if (l == 5)
      l = 7;
    if (!with_floor && l == 1)
      l = 2;
    cloud->push_back(PointXYZSemantic(xy(rng), xy(rng), z(rng), static_cast<std::uint32_t>(l)));
    if (i % 97 == 0)
      cloud->back().x = NAN;
  }
  return cloud;
}

Eigen::Matrix4f
smallPose()
{
  Eigen::Affine3f pose(Eigen::AngleAxisf(0.05f, Eigen::Vector3f(0.2f, 0.1f, 1.f).normalized()));
  pose.translation() << 0.03f, -0.02f, 0.01f;
  return pose.matrix();
}

struct Partner
{
  int index = -1;
  float sq_dist = 0.f;
};

/// The nearest target point of `label` (not an artefact, finite) within max_distance, ties to
/// the smaller index: what the forest's exact search must answer.
Partner
bruteForce(const Cloud& target, const PointXYZSemantic& q, std::uint32_t label, double max_distance,
           bool any_label = false)
{
  Partner best;
  const float bound = static_cast<float>(max_distance * max_distance);
  for (std::size_t i = 0; i < target.size(); ++i) {
    const auto& p = target[i];
    if (!std::isfinite(p.x) || p.label == kArtefact || (!any_label && p.label != label))
      continue;
    const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
    const float d = dx * dx + dy * dy + dz * dz;
    if (d <= bound && (best.index < 0 || d < best.sq_dist)) {
      best.index = static_cast<int>(i);
      best.sq_dist = d;
    }
  }
  return best;
}

PointXYZSemantic
moved(const PointXYZSemantic& p, const Eigen::Matrix4f& pose)
{
  // As pairSameLabel moves its queries (the same float operations).
  const Eigen::Matrix3f rotation = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3f translation = pose.topRightCorner<3, 1>();
  PointXYZSemantic q = p;
  q.getVector3fMap() = rotation * q.getVector3fMap() + translation;
  return q;
}

void
buildForest(Forest& forest, const Cloud::Ptr& target, MissingLabelPolicy policy = MissingLabelPolicy::Skip)
{
  forest.setMissingLabelPolicy(policy);
  forest.setExcludedLabels({kArtefact});
  forest.setInputCloud(target);
}
} // namespace

TEST(PairSameLabel, ExactSearchIsTheBruteForceSameLabelNearestNeighbour)
{
  const auto target = randomCloud(3000, 1);
  const auto source = randomCloud(2000, 2);
  Forest forest;
  buildForest(forest, target);
  const Eigen::Matrix4f pose = smallPose();
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = 0.3;
  const LabelPairs result = pairSameLabel(forest, *source, pose, query);

  // Every usable source point, in source order, with exactly the brute-force partner.
  std::size_t k = 0;
  std::array<std::size_t, kNumLabels> per_label{};
  for (std::size_t i = 0; i < source->size(); ++i) {
    const auto& p = (*source)[i];
    if (!std::isfinite(p.x) || p.label == kArtefact || p.label >= kNumLabels)
      continue; // label 7 has no tree: policy Skip
    const Partner expected = bruteForce(*target, moved(p, pose), p.label, query.max_distance);
    if (expected.index < 0)
      continue;
    ASSERT_LT(k, result.pairs.size());
    const auto& c = result.pairs[k++];
    ASSERT_EQ(c.index_query, static_cast<int>(i));
    EXPECT_EQ(c.index_match, expected.index) << "source point " << i;
    EXPECT_EQ(c.distance, expected.sq_dist) << "source point " << i;
    ++per_label[p.label];
  }
  EXPECT_EQ(k, result.pairs.size());
  EXPECT_GT(k, 1000u);
  EXPECT_EQ(result.per_label, per_label);
  EXPECT_EQ(result.per_label[kArtefact], 0u);
  EXPECT_EQ(result.cache_queries, 0u);
}

TEST(PairSameLabel, ApproximatePartnersHaveTheLabelAndAreNoCloserThanTheTrueOnes)
{
  const auto target = randomCloud(3000, 3);
  const auto source = randomCloud(2000, 4);
  Forest forest;
  buildForest(forest, target);
  const Eigen::Matrix4f pose = smallPose();
  PairingQuery query;
  query.mode = KdSearchMode::Approximate;
  query.max_distance = 0.3;
  const LabelPairs approximate = pairSameLabel(forest, *source, pose, query);
  ASSERT_GT(approximate.pairs.size(), 500u);
  std::size_t exact_answers = 0;
  for (const auto& c : approximate.pairs) {
    const auto& p = (*source)[c.index_query];
    ASSERT_EQ((*target)[c.index_match].label, p.label);
    ASSERT_LE(c.distance, 0.3f * 0.3f);
    const Partner truth = bruteForce(*target, moved(p, pose), p.label, query.max_distance);
    ASSERT_GE(truth.index, 0);
    EXPECT_GE(c.distance, truth.sq_dist);
    exact_answers += c.index_match == truth.index ? 1 : 0;
  }
  EXPECT_GT(exact_answers, approximate.pairs.size() / 3);

  // The cache gives the same pairs, the second pass without descents.
  std::vector<KdNearestHint> hints;
  query.nearest_hints = &hints;
  for (int pass = 0; pass < 2; ++pass) {
    const LabelPairs cached = pairSameLabel(forest, *source, pose, query);
    ASSERT_EQ(cached.pairs.size(), approximate.pairs.size());
    for (std::size_t i = 0; i < cached.pairs.size(); ++i) {
      EXPECT_EQ(cached.pairs[i].index_match, approximate.pairs[i].index_match);
      EXPECT_EQ(cached.pairs[i].distance, approximate.pairs[i].distance);
    }
    EXPECT_GT(cached.cache_queries, 0u);
    if (pass == 1)
      EXPECT_EQ(cached.cache_hits, cached.cache_queries); // same pose: every hint holds
  }
  EXPECT_EQ(hints.size(), source->size());
}

TEST(PairSameLabel, ResultDoesNotDependOnTheThreadCount)
{
  const auto target = randomCloud(3000, 5);
  const auto source = randomCloud(2500, 6);
  Forest forest;
  buildForest(forest, target);
  PairingQuery query;
  query.max_distance = 0.25;
  query.threads = 1;
  const LabelPairs one = pairSameLabel(forest, *source, smallPose(), query);
  query.threads = 3;
  const LabelPairs three = pairSameLabel(forest, *source, smallPose(), query);
  ASSERT_EQ(one.pairs.size(), three.pairs.size());
  for (std::size_t i = 0; i < one.pairs.size(); ++i) {
    EXPECT_EQ(one.pairs[i].index_query, three.pairs[i].index_query);
    EXPECT_EQ(one.pairs[i].index_match, three.pairs[i].index_match);
  }
  EXPECT_EQ(one.per_label, three.per_label);
}

TEST(PairSameLabel, ArtefactsIndicesLabelSourceAndMissingLabels)
{
  const auto target = randomCloud(2000, 7, false); // no floor in the target
  const auto source = randomCloud(1500, 8);
  Forest skip, fall_back;
  buildForest(skip, target);
  buildForest(fall_back, target, MissingLabelPolicy::FallBackToAll);
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = 0.4;
  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();

  // Skip: floor and label-7 points take no part; FallBackToAll: they search all points.
  const pcl::Indices skipping = SameLabelPairing<PointXYZSemantic>::pairable(skip, *source, query);
  const pcl::Indices falling = SameLabelPairing<PointXYZSemantic>::pairable(fall_back, *source, query);
  EXPECT_LT(skipping.size(), falling.size());
  for (const auto i : skipping) {
    EXPECT_NE((*source)[i].label, 1u);
    EXPECT_NE((*source)[i].label, kArtefact);
    EXPECT_TRUE(std::isfinite((*source)[i].x));
  }
  for (const auto& c : pairSameLabel(fall_back, *source, identity, query).pairs) {
    const auto& p = (*source)[c.index_query];
    if (p.label == 1u || p.label == 7u)
      EXPECT_EQ(c.index_match, bruteForce(*target, p, p.label, query.max_distance, true).index);
    else
      EXPECT_EQ((*target)[c.index_match].label, p.label);
  }

  // Only the given indices are paired.
  query.indices = &skipping;
  const LabelPairs listed = pairSameLabel(skip, *source, identity, query);
  query.indices = nullptr;
  const LabelPairs all = pairSameLabel(skip, *source, identity, query);
  ASSERT_EQ(listed.pairs.size(), all.pairs.size());

  // Artefacts pair only when asked, and only with a forest that has them.
  for (const auto& c : all.pairs)
    EXPECT_NE((*source)[c.index_query].label, kArtefact);
  Forest with_artefacts;
  with_artefacts.setInputCloud(target);
  query.match_artefacts = true;
  EXPECT_GT(pairSameLabel(with_artefacts, *source, identity, query).per_label[kArtefact], 0u);
  query.match_artefacts = false;

  // Labels from another cloud: all "wall" here, so every pair is with a target wall point.
  Cloud::Ptr walls(new Cloud(*source));
  for (auto& p : *walls)
    p.label = 2;
  const LabelPairs relabelled = pairSameLabel(skip, *source, identity, query, walls.get());
  EXPECT_GT(relabelled.per_label[2], all.per_label[2]);
  for (const auto& c : relabelled.pairs)
    EXPECT_EQ((*target)[c.index_match].label, 2u);
}

TEST(PairClosest, IsTheBruteForceNearestNeighbourOfAnyLabel)
{
  const auto target = randomCloud(2000, 9);
  const auto source = randomCloud(1000, 10);
  pcl::IndicesPtr usable(new pcl::Indices);
  for (std::size_t i = 0; i < target->size(); ++i)
    if ((*target)[i].label != kArtefact)
      usable->push_back(static_cast<int>(i));
  Tree tree;
  tree.setInputCloud(target, usable);
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = 0.3;
  const LabelPairs result = pairClosest(tree, *source, smallPose(), query);
  ASSERT_GT(result.pairs.size(), 300u);
  for (const auto& c : result.pairs) {
    const auto& p = (*source)[c.index_query];
    const Partner truth = bruteForce(*target, moved(p, smallPose()), p.label, query.max_distance, true);
    EXPECT_EQ(c.index_match, truth.index);
    EXPECT_EQ(c.distance, truth.sq_dist);
  }
}

namespace
{
using test_support::Lcg;

/// Labelled dyadic points: labels 0..4, 7 (outside SemanticLabel), a few NaN points.
Cloud::Ptr
dyadicCloud(std::size_t n, std::uint64_t seed)
{
  Lcg g{seed};
  Cloud::Ptr cloud(new Cloud);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t label = g.next() % 6;
    if (label == 5)
      label = 7;
    cloud->push_back(PointXYZSemantic(g.dyadic(4), g.dyadic(4), g.dyadic(1), label));
    if (i % 89 == 0)
      cloud->back().y = NAN;
  }
  return cloud;
}

std::uint64_t
hashPairs(std::uint64_t h, const LabelPairs& p)
{
  auto add = [&h](std::uint32_t v) { h = (h ^ v) * 1099511628211ull; };
  add(static_cast<std::uint32_t>(p.pairs.size()));
  for (const auto& c : p.pairs) {
    add(static_cast<std::uint32_t>(c.index_query));
    add(static_cast<std::uint32_t>(c.index_match));
    std::uint32_t bits;
    std::memcpy(&bits, &c.distance, 4);
    add(bits);
  }
  for (const std::size_t n : p.per_label)
    add(static_cast<std::uint32_t>(n));
  add(static_cast<std::uint32_t>(p.cache_queries));
  add(static_cast<std::uint32_t>(p.cache_hits));
  return h;
}
} // namespace

// Pins the pairs of the speed work (issue 14): approximate, cached (over passes that move the
// source, hits and misses) and exact pairing on dyadic clouds moved by an exact pose (a quarter
// turn and a dyadic shift), so the expected hashes hold on every platform; exact = brute force.
TEST(PairSameLabel, PairsArePinned)
{
  const auto target = dyadicCloud(20000, 3);
  const auto source = dyadicCloud(15000, 4);
  Forest forest, fallback;
  buildForest(forest, target);
  buildForest(fallback, target, MissingLabelPolicy::FallBackToAll);
  Tree tree;
  pcl::IndicesPtr usable(new pcl::Indices);
  for (std::size_t i = 0; i < target->size(); ++i)
    if ((*target)[i].label != kArtefact)
      usable->push_back(static_cast<int>(i));
  tree.setInputCloud(target, usable);
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
  pose.topLeftCorner<3, 3>() << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  for (const int threads : {1, 2, 3}) {
    std::uint64_t h = 1469598103934665603ull;
    std::vector<KdNearestHint> hints, fallback_hints, tree_hints;
    for (int pass = 0; pass < 4; ++pass) {
      pose(0, 3) = 0.125f + 0.03125f * pass;
      pose(1, 3) = -0.0625f * pass;
      PairingQuery query;
      query.threads = threads;
      query.max_distance = pass < 2 ? 0.25 : 0.125;
      query.mode = KdSearchMode::Approximate;
      h = hashPairs(h, pairSameLabel(forest, *source, pose, query));
      query.nearest_hints = &hints;
      h = hashPairs(h, pairSameLabel(forest, *source, pose, query));
      query.nearest_hints = &fallback_hints;
      h = hashPairs(h, pairSameLabel(fallback, *source, pose, query));
      query.nearest_hints = &tree_hints;
      h = hashPairs(h, pairClosest(tree, *source, pose, query));
      query.nearest_hints = nullptr;
      query.mode = KdSearchMode::Exact;
      const LabelPairs exact = pairSameLabel(forest, *source, pose, query);
      h = hashPairs(h, exact);
      if (threads == 1 && pass == 3) {
        std::size_t expected_pairs = 0;
        for (std::size_t i = 0; i < source->size(); ++i) {
          const auto& p = (*source)[i];
          if (!std::isfinite(p.y) || p.label == kArtefact || p.label >= kNumLabels)
            continue;
          expected_pairs += bruteForce(*target, moved(p, pose), p.label, query.max_distance).index >= 0;
        }
        ASSERT_EQ(exact.pairs.size(), expected_pairs);
        for (const auto& c : exact.pairs) {
          const auto& p = (*source)[c.index_query];
          const Partner truth = bruteForce(*target, moved(p, pose), p.label, query.max_distance);
          ASSERT_EQ(c.index_match, truth.index);
          ASSERT_EQ(c.distance, truth.sq_dist);
        }
      }
    }
    std::printf("pairs pin, %d threads: 0x%016llxull\n", threads, static_cast<unsigned long long>(h));
    EXPECT_EQ(h, 0x8cf5cf05f6fdece3ull);
  }
}

TEST(PairSameLabel, NearestHintsGiveThePlainDescentsPairs)
{
  // An ICP-like sequence of poses, moving less and less: the cache (nearest_hints) gives the
  // same pairs and distances as the paper's plain descent, for any thread count.
  const auto target = randomCloud(6000, 21);
  const auto source = randomCloud(5000, 22);
  Forest forest;
  buildForest(forest, target);
  for (const int threads : {1, 2}) {
    std::vector<KdNearestHint> nearest_hints;
    std::size_t hits = 0;
    Eigen::Matrix4f pose = smallPose();
    for (int pass = 0; pass < 8; ++pass) {
      const float step = 0.02f / float(1 << pass);
      pose(0, 3) += step;
      pose(1, 3) -= 0.5f * step;
      const float angle = 0.01f * step;
      pose.topLeftCorner<3, 3>() = pose.topLeftCorner<3, 3>() * Eigen::AngleAxisf(angle, Eigen::Vector3f::UnitZ()).toRotationMatrix();
      PairingQuery query;
      query.threads = threads;
      query.max_distance = pass < 3 ? 0.3 : 0.2;
      const LabelPairs cached = pairSameLabel(forest, *source, pose, query); // plain descent
      query.nearest_hints = &nearest_hints;
      const LabelPairs hinted = pairSameLabel(forest, *source, pose, query);
      ASSERT_EQ(hinted.pairs.size(), cached.pairs.size());
      for (std::size_t i = 0; i < cached.pairs.size(); ++i) {
        ASSERT_EQ(hinted.pairs[i].index_query, cached.pairs[i].index_query);
        ASSERT_EQ(hinted.pairs[i].index_match, cached.pairs[i].index_match);
        ASSERT_EQ(std::memcmp(&hinted.pairs[i].distance, &cached.pairs[i].distance, sizeof(float)), 0);
      }
      EXPECT_EQ(hinted.per_label, cached.per_label);
      EXPECT_EQ(cached.cache_queries, 0u);
      EXPECT_GT(hinted.cache_queries, 0u);
      hits += hinted.cache_hits;
    }
    EXPECT_GT(hits, 0u) << "later passes need no descent";
    EXPECT_EQ(nearest_hints.size(), source->size());
  }
}
