#pragma once
/// \file nanoflann_kdtree.h
/// nanoflann's KDTreeSingleIndexAdaptor over a pcl::PointCloud<pcl::PointXYZ> as a peer of
/// ApproximateKdTree and FLANN in bench_kdtree. Header-only like nanoflann; without it (no
/// PCL_SEMANTIC_HAVE_NANOFLANN) kNanoflannAvailable is false and the tree answers nothing.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#ifdef PCL_SEMANTIC_HAVE_NANOFLANN
#include <nanoflann.hpp>
#endif

namespace pcl_semantic
{
namespace bench
{
#ifdef PCL_SEMANTIC_HAVE_NANOFLANN
constexpr bool kNanoflannAvailable = true;
inline std::string
nanoflannDescription()
{
  const int v = NANOFLANN_VERSION;
  return "nanoflann " + std::to_string(v >> 8) + "." + std::to_string((v >> 4) & 0xf) + "." + std::to_string(v & 0xf);
}

/// nanoflann's kd-tree of the finite points of a cloud (indices refer to the cloud as given).
class NanoflannKdTree
{
public:
  /// `leaf_size`: points per leaf (nanoflann's leaf_max_size; 10, as our tree's bucket).
  explicit NanoflannKdTree(int leaf_size = 10) : leaf_size_(leaf_size) {}
  NanoflannKdTree(const NanoflannKdTree&) = delete; // adaptor_ points at this object
  NanoflannKdTree&
  operator=(const NanoflannKdTree&) = delete;

  /// Copies the finite points and builds the index.
  void
  setInputCloud(const pcl::PointCloud<pcl::PointXYZ>& cloud)
  {
    points_.clear();
    indices_.clear();
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const auto& p = cloud[i];
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
        points_.push_back(p);
        indices_.push_back(static_cast<int>(i));
      }
    }
    index_ = std::make_unique<Index>(3, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size_));
  }

  /// Nearest point to `query`: exact for eps = 0, else within (1 + eps) of the nearest distance.
  bool
  nearest(const pcl::PointXYZ& query, int& index, float& squared_distance, float eps = 0.0f) const
  {
    if (!index_ || points_.empty())
      return false;
    std::uint32_t found = 0;
    nanoflann::KNNResultSet<float, std::uint32_t> result(1);
    result.init(&found, &squared_distance);
    const float q[3] = {query.x, query.y, query.z};
    index_->findNeighbors(result, q, nanoflann::SearchParams(32, eps));
    index = indices_[found];
    return true;
  }

private:
  /// nanoflann's view of points_.
  struct Adaptor
  {
    const NanoflannKdTree* self;
    std::size_t
    kdtree_get_point_count() const { return self->points_.size(); }
    float
    kdtree_get_pt(std::size_t i, std::size_t dim) const { return self->points_[i].data[dim]; }
    template <class Box>
    bool
    kdtree_get_bbox(Box&) const { return false; }
  };
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3,
                                                    std::uint32_t>;

  int leaf_size_;
  std::vector<pcl::PointXYZ> points_;
  std::vector<int> indices_;
  Adaptor adaptor_{this};
  std::unique_ptr<Index> index_;
};
#else
constexpr bool kNanoflannAvailable = false;
inline std::string
nanoflannDescription()
{
  return "not built: nanoflann not found";
}

/// Stand-in without nanoflann: builds nothing, finds nothing.
class NanoflannKdTree
{
public:
  explicit NanoflannKdTree(int = 10) {}
  void
  setInputCloud(const pcl::PointCloud<pcl::PointXYZ>&) {}
  bool
  nearest(const pcl::PointXYZ&, int&, float&, float = 0.0f) const { return false; }
};
#endif
} // namespace bench
} // namespace pcl_semantic
