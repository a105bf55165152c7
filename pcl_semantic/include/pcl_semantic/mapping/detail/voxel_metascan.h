#pragma once
/// \file voxel_metascan.h
/// The metascan (paper section 4): all registered scans so far, map frame, as the local map a
/// new scan is registered against. Model: KISS-ICP's VoxelHashMap (Vizzo et al., RA-L 2023).

#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/mapping/detail/surface_visibility.h>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace pcl_semantic
{
/// Without a voxel size: each scan's matching points and their box. With one: per voxel and
/// label the centroid of the points registered into it (and the sum of their oriented normals),
/// indexed by blocks of kBlockSize so a crop visits only the blocks its box touches.
class VoxelMetascan
{
public:
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  /// Metascan mode: what of the metascan a new scan is registered against.
  struct Options
  {
    /// Only the metascan within the new scan's reach: the bounding box of its matching points
    /// at the predicted pose, grown by the first d_max and `margin`. Bounds the target (and
    /// its trees) by what one scan can see, not by the length of the sequence. false: the
    /// whole metascan (the paper's).
    bool crop = true;
    double margin = 0.5; ///< m beyond the first d_max: the ICP's own motion at the box's edge
    /// Voxel map (m): the metascan holds, per voxel and label, the centroid of all the points
    /// registered into it, instead of every point. A scan area seen by k scans otherwise holds
    /// k noisy copies of each surface, and a nearest partner within that thick, dense slab
    /// pulls a point hardly at all: the all-points metascan's drift (see README). 0: every
    /// point kept (the paper's metascan).
    double voxel_size = 0.05;
    /// The metascan takes each scan's points with the reduction's median filter of the ranges
    /// along each profile (organized scans) even where the scan is matched with its raw
    /// points (Options::voxel_size 0 without median_all_points): the map is what every later
    /// scan pairs with, and 3 cm of range noise in it biased those pairs. Corridor, 32 scans,
    /// all points, kernel_ratio 1/3: 1.13 -> 0.61 cm (see README). false: the matching points (the paper's;
    /// the map tool's --metric point-to-point too: the 9-scan corridor's metascan measured
    /// 1.19 -> 1.62 cm with it, one iteration cap).
    bool median = true;
    /// The pairwise chain anchors the metascan: each step is also registered against the
    /// previous scan (with its checks and retries), and the metascan's result (the prediction
    /// registered against it) is kept only if trusted and within the guess schedule's first
    /// d_max of that pairwise pose; else the pairwise pose refined on the metascan, under the
    /// same test; else the pairwise pose. Registered against the metascan alone, a scan
    /// overlaps older scans well at wrong poses too: Hannover1's scans 37-38 were kept 1.9 and
    /// 3.8 m off, the lidar walk's scans 6, 15 and 18 up to 1.9 m and 13 deg off (ATE 33.5 m
    /// and 3.1 m). false: the metascan alone (the paper's).
    bool pairwise_anchor = true;
  };

  /// The voxel size must not change once points were added (the mapper checks).
  void setOptions(const Options& options) { options_ = options; }
  const Options& getOptions() const { return options_; }

  /// Adds a registered scan's matching points (map frame) and their oriented normals (map
  /// frame, weighted; zero: none; empty: no normals).
  void add(const LabelledCloud& in_map, const std::vector<Eigen::Vector3f>& normals);
  /// The target for a scan `reduced` (sensor frame) at `pose`: the cropped map (Options::crop),
  /// or all of it, less what `visibility` says its sensor cannot see.
  LabelledCloud::Ptr target(const LabelledCloud& reduced, const Eigen::Isometry3d& pose, double first_max_distance,
                            const SurfaceVisibility& visibility) const;

private:
  struct Chunk
  {
    LabelledCloud::Ptr points;
    std::vector<Eigen::Vector3f> normals; ///< oriented, map frame (empty: none)
    Eigen::AlignedBox3f box;
  };
  struct Voxel
  {
    double x = 0, y = 0, z = 0; ///< sums
    float nx = 0, ny = 0, nz = 0; ///< sum of the points' oriented, weighted normals
    std::uint32_t count = 0, label = 0;
  };
  static constexpr double kBlockSize = 2.0; ///< m

  void addChunk(const LabelledCloud& in_map, const std::vector<Eigen::Vector3f>& normals);
  /// The bounding box of `reduced` at `pose`, grown by `grow` (empty: no finite points).
  static Eigen::AlignedBox3f reach(const LabelledCloud& reduced, const Eigen::Isometry3d& pose, float grow);
  void chunkTarget(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& sensor, const SurfaceVisibility& visibility,
                   LabelledCloud& target) const;
  void voxelTarget(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& sensor, const SurfaceVisibility& visibility,
                   LabelledCloud& target) const;

  Options options_;
  std::vector<Chunk> chunks_;
  std::vector<Voxel> voxels_;
  std::unordered_map<std::uint64_t, std::uint32_t> voxel_index_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> blocks_;
};
} // namespace pcl_semantic
