#pragma once
/// \file surface_visibility.h
/// Back-face culling of a registration target: only the surfaces a new scan can see from its
/// predicted pose.

#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/registration/label_aware_normals.h>

#include <Eigen/Core>
#include <pcl/point_cloud.h>

#include <vector>

namespace pcl_semantic
{
/// Each registered scan's matching points keep an oriented normal (turned towards the sensor
/// that saw them, scaled by its weight; zero: no surface); a target point is left out when the
/// new sensor lies behind its surface's plane.
class SurfaceVisibility
{
public:
  using LabelledCloud = pcl::PointCloud<PointXYZSemantic>;

  /// What of a target (the previous scan, or the metascan) a new scan is registered against:
  /// only the surfaces it can see from its predicted pose.
  struct Options
  {
    /// Leave out the target points whose surface faces away from the new scan's predicted
    /// sensor position: each registered scan's matching points get their surface normal
    /// (LabelAwareNormals, as the ICP's, turned towards the sensor that saw them; in the
    /// voxel map the sum over the voxel's points), and a point is left out when the new
    /// sensor lies more than `tolerance` behind that surface's plane. A scan that has just
    /// passed through a door sees the lab side of the 10 cm thick wall, and without this pairs
    /// it with the corridor side the map holds, 10 cm away and well within the plane metric's
    /// 0.25 m: the scan slid 2.5–3 cm back towards the corridor at every door passage of the
    /// 32-scan corridor (see README). false: every target point (the paper's, and
    /// Options::paper()'s). Meant for the plane metric: with point to point, whose last d_max
    /// (5 cm) does not reach the other face, it measured mixed on that corridor (metascan
    /// 3.63 cm / 0.59° against 4.60 cm / 0.20° without) and cost the 9-scan corridor two
    /// iteration caps, so the map tool turns it off with --metric point-to-point.
    bool cull_back_faces = true;
    double tolerance = 0.1; ///< m: a sensor this close to a surface's plane still sees it
  };

  SurfaceVisibility() = default;
  explicit SurfaceVisibility(const Options& options) : options_(options) {}
  const Options& getOptions() const { return options_; }

  /// The matching points' surface normals (sensor frame), turned towards the sensor and
  /// scaled by their weight (zero: no surface); empty without Options::cull_back_faces.
  std::vector<Eigen::Vector3f> orientedNormals(const LabelledCloud& reduced, const Eigen::Vector3f& sensor,
                                               const LabelAwareNormals<PointXYZSemantic>::Options& normal_options) const;
  /// Whether a sensor at `sensor` can see the surface through `point` with the oriented
  /// normal `normal` (zero: unknown, seen).
  bool visible(const Eigen::Vector3f& point, const Eigen::Vector3f& normal, const Eigen::Vector3f& sensor) const;
  /// The points of `cloud` a sensor at `sensor` can see (`normals`: their oriented normals, in
  /// the cloud's frame).
  LabelledCloud::Ptr visiblePart(const LabelledCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                                 const Eigen::Vector3f& sensor) const;

private:
  Options options_;
};
} // namespace pcl_semantic
