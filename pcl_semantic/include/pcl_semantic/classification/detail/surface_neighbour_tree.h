#pragma once
/// \file surface_neighbour_tree.h
/// The exact neighbour search of LocalSurfaceClassifier: a small static kd-tree over the
/// support centroids, answering "the k nearest, or all within r_min if the k-th is closer"
/// without allocating per query.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace pcl_semantic
{
/// Static kd-tree (median splits on the longest side, buckets of kBucket points stored
/// contiguously in leaf order). Profiling the unorganized path on lidar_walk_060_119 (80k
/// points, 58k support centroids) put ~85 % of the labelling time in pcl::KdTreeFLANN's
/// nearestKSearch/radiusSearch (per-call allocations, FLANN's generic result sets); this tree
/// answers the same questions with the same float distances (x², y², z² summed in that order,
/// as FLANN's L2) and sorted ascending, ties to the smaller index, so the neighbour lists, and
/// thus the fitted planes, are those of the FLANN searches up to the order of exact ties.
/// Queries are const and thread-safe; results go into caller-owned vectors.
class SurfaceNeighbourTree
{
public:
  static constexpr int kBucket = 16;

  /// One neighbour: squared distance and index into the cloud given to build().
  using Neighbour = std::pair<float, int>;

  void
  build(const pcl::PointCloud<pcl::PointXYZ>& cloud)
  {
    const int n = static_cast<int>(cloud.size());
    x_.resize(n); y_.resize(n); z_.resize(n); index_.resize(n);
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i)
      order[i] = i;
    nodes_.clear();
    nodes_.reserve(2 * (n / kBucket + 1));
    if (n > 0)
      buildNode(cloud, order, 0, n);
    for (int i = 0; i < n; ++i) {
      const auto& p = cloud[order[i]];
      x_[i] = p.x; y_[i] = p.y; z_[i] = p.z; index_[i] = order[i];
    }
  }

  /// The k nearest points (fewer if the cloud is smaller), sorted; if the k-th lies closer
  /// than r_min (squared: r_min_sq), all points closer than r_min instead, sorted.
  void
  neighbours(const pcl::PointXYZ& q, int k, float r_min_sq, std::vector<Neighbour>& out) const
  {
    out.clear();
    if (nodes_.empty() || k <= 0)
      return;
    // k nearest: a sorted array of the best k so far, by (distance, index).
    float worst = std::numeric_limits<float>::infinity();
    knn(0, q, k, out, worst);
    if (static_cast<int>(out.size()) == k && out.back().first < r_min_sq) {
      out.clear();
      within(0, q, r_min_sq, out);
      std::sort(out.begin(), out.end());
    }
  }

  /// All points closer than r (squared: r_sq), sorted.
  void
  radius(const pcl::PointXYZ& q, float r_sq, std::vector<Neighbour>& out) const
  {
    out.clear();
    if (!nodes_.empty())
      within(0, q, r_sq, out);
    std::sort(out.begin(), out.end());
  }

private:
  struct Node
  {
    int begin, end;      ///< points [begin, end) in leaf order
    int axis;            ///< -1 for a leaf
    float split;         ///< left: coordinate <= split
    int right;           ///< index of the right child (the left one follows its parent)
  };

  static float
  coord(const pcl::PointXYZ& p, int axis) { return axis == 0 ? p.x : axis == 1 ? p.y : p.z; }

  int
  buildNode(const pcl::PointCloud<pcl::PointXYZ>& cloud, std::vector<int>& order, int begin, int end)
  {
    const int id = static_cast<int>(nodes_.size());
    nodes_.push_back(Node{begin, end, -1, 0.0f, -1});
    if (end - begin <= kBucket)
      return id;
    float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
    float hi[3] = {-lo[0], -lo[1], -lo[2]};
    for (int i = begin; i < end; ++i)
      for (int a = 0; a < 3; ++a) {
        const float c = coord(cloud[order[i]], a);
        lo[a] = std::min(lo[a], c);
        hi[a] = std::max(hi[a], c);
      }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[axis] - lo[axis])
        axis = a;
    const int mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](int a, int b) { return coord(cloud[a], axis) < coord(cloud[b], axis); });
    const float split = coord(cloud[order[mid]], axis);
    // Points equal to the split may lie on either side: the searches below test both sides
    // whenever the query is within its distance bound of the plane, so this stays exact.
    nodes_[id].axis = axis;
    nodes_[id].split = split;
    buildNode(cloud, order, begin, mid);
    const int right = buildNode(cloud, order, mid, end);
    nodes_[id].right = right;
    return id;
  }

  float
  distanceSq(const pcl::PointXYZ& q, int i) const
  {
    const float dx = x_[i] - q.x, dy = y_[i] - q.y, dz = z_[i] - q.z;
    return dx * dx + dy * dy + dz * dz;
  }

  void
  knn(int id, const pcl::PointXYZ& q, int k, std::vector<Neighbour>& best, float& worst) const
  {
    const Node& node = nodes_[id];
    if (node.axis < 0) {
      for (int i = node.begin; i < node.end; ++i) {
        const Neighbour candidate(distanceSq(q, i), index_[i]);
        if (static_cast<int>(best.size()) == k && !(candidate < best.back()))
          continue;
        if (static_cast<int>(best.size()) == k)
          best.pop_back();
        best.insert(std::upper_bound(best.begin(), best.end(), candidate), candidate);
        if (static_cast<int>(best.size()) == k)
          worst = best.back().first;
      }
      return;
    }
    const float diff = coord(q, node.axis) - node.split;
    const int near_child = diff <= 0.0f ? id + 1 : node.right;
    const int far_child = diff <= 0.0f ? node.right : id + 1;
    knn(near_child, q, k, best, worst);
    // <= : a point at exactly the worst distance may still win its tie by index.
    if (diff * diff <= worst)
      knn(far_child, q, k, best, worst);
  }

  void
  within(int id, const pcl::PointXYZ& q, float r_sq, std::vector<Neighbour>& out) const
  {
    const Node& node = nodes_[id];
    if (node.axis < 0) {
      for (int i = node.begin; i < node.end; ++i) {
        const float d = distanceSq(q, i);
        if (d < r_sq) // as FLANN's radius search: strictly closer
          out.emplace_back(d, index_[i]);
      }
      return;
    }
    const float diff = coord(q, node.axis) - node.split;
    const int near_child = diff <= 0.0f ? id + 1 : node.right;
    const int far_child = diff <= 0.0f ? node.right : id + 1;
    within(near_child, q, r_sq, out);
    if (diff * diff < r_sq)
      within(far_child, q, r_sq, out);
  }

  std::vector<Node> nodes_;
  std::vector<float> x_, y_, z_;
  std::vector<int> index_;
};
} // namespace pcl_semantic
