#include <pcl_semantic/mapping/detail/surface_visibility.h>
#include <pcl_semantic/registration/detail/back_face.h>

namespace pcl_semantic
{
std::vector<Eigen::Vector3f>
SurfaceVisibility::orientedNormals(const LabelledCloud& reduced, const Eigen::Vector3f& sensor,
                                   const LabelAwareNormals<PointXYZSemantic>::Options& normal_options) const
{
  std::vector<Eigen::Vector3f> oriented;
  if (!options_.cull_back_faces)
    return oriented;
  LabelAwareNormals<PointXYZSemantic> estimator(normal_options); // the ICP's surfaces
  const std::vector<SurfaceNormal> normals = estimator.compute(reduced);
  oriented.assign(reduced.size(), Eigen::Vector3f::Zero());
  for (std::size_t i = 0; i < reduced.size(); ++i) {
    const Eigen::Vector3f p = reduced[i].getVector3fMap();
    if (!(normals[i].weight > 0) || !p.allFinite())
      continue;
    // The side the sensor saw faces it.
    const Eigen::Vector3f n =
        normals[i].normal.dot(p - sensor) > 0 ? Eigen::Vector3f(-normals[i].normal) : normals[i].normal;
    oriented[i] = normals[i].weight * n;
  }
  return oriented;
}

bool
SurfaceVisibility::visible(const Eigen::Vector3f& point, const Eigen::Vector3f& normal,
                           const Eigen::Vector3f& sensor) const
{
  const float length = normal.norm();
  if (!options_.cull_back_faces || !(length > 0))
    return true;
  const Eigen::Vector3f towards_seen_from = normal / length; // turned towards the sensor that saw it
  return seesSameFace<float>(point, towards_seen_from, point + towards_seen_from, sensor,
                             static_cast<float>(options_.tolerance));
}

SurfaceVisibility::LabelledCloud::Ptr
SurfaceVisibility::visiblePart(const LabelledCloud& cloud, const std::vector<Eigen::Vector3f>& normals,
                               const Eigen::Vector3f& sensor) const
{
  LabelledCloud::Ptr part(new LabelledCloud);
  part->reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const PointXYZSemantic& p = cloud[i];
    if (visible(p.getVector3fMap(), normals[i], sensor))
      part->push_back(p);
  }
  part->width = static_cast<std::uint32_t>(part->size());
  part->height = 1;
  part->is_dense = cloud.is_dense;
  return part;
}
} // namespace pcl_semantic
