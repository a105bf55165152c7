#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/global_relaxation.h>
#include <pcl_semantic/registration/detail/same_label_pairing.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/registration/lum.h>

#include <memory>

namespace pcl_semantic
{
std::vector<GlobalRelaxation::Edge>
GlobalRelaxation::neighbourEdges(const std::vector<Eigen::Isometry3d>& poses, std::size_t window)
{
  std::vector<Edge> edges;
  for (std::size_t newer = 1; newer < poses.size(); ++newer)
    for (std::size_t older = newer > window ? newer - window : 0; older < newer; ++older)
      edges.push_back({older, newer, poses[older].inverse() * poses[newer]});
  return edges;
}

std::vector<Eigen::Isometry3d>
GlobalRelaxation::relax(const std::vector<LabelledCloud::Ptr>& scans, const std::vector<Eigen::Isometry3d>& poses,
                        const std::vector<Edge>& edges, const Options& options, std::size_t* used)
{
  if (scans.size() != poses.size())
    throw InputError("GlobalRelaxation: one pose per scan expected");
  using Lum = pcl::registration::LUM<pcl::PointXYZ>;
  // LUM warns that vertex 0's pose is taken as the reference: we rely on exactly that.
  const auto verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  Lum lum;
  lum.setMaxIterations(options.iterations);
  lum.setConvergenceThreshold(1e-6f);
  // LUM fixes vertex 0 at the origin: work relative to scan 0, map back afterwards.
  const Eigen::Isometry3d anchor = poses.front();
  std::vector<std::unique_ptr<KdTreeForest<PointXYZSemantic>>> forests(scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
    pcl::copyPointCloud(*scans[i], *xyz);
    const Eigen::Affine3f pose((anchor.inverse() * poses[i]).matrix().cast<float>());
    float x, y, z, roll, pitch, yaw;
    pcl::getTranslationAndEulerAngles(pose, x, y, z, roll, pitch, yaw);
    Eigen::Vector6f vertex_pose;
    vertex_pose << x, y, z, roll, pitch, yaw;
    lum.addPointCloud(xyz, vertex_pose);
    forests[i].reset(new KdTreeForest<PointXYZSemantic>());
    forests[i]->setExcludedLabels({static_cast<std::uint32_t>(SemanticLabel::Artefact)});
    forests[i]->setInputCloud(scans[i]);
  }
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = options.pair_distance;
  std::size_t count = 0;
  for (const Edge& e : edges) {
    pcl::CorrespondencesPtr pairs(new pcl::Correspondences(
        pairSameLabel(*forests[e.older], *scans[e.newer], e.newer_in_older.matrix().cast<float>(), query).pairs));
    if (pairs->size() < options.min_pairs)
      continue;
    lum.setCorrespondences(static_cast<Lum::Vertex>(e.newer), static_cast<Lum::Vertex>(e.older), pairs);
    ++count;
  }
  if (used)
    *used = count;
  lum.compute();
  pcl::console::setVerbosityLevel(verbosity);
  std::vector<Eigen::Isometry3d> relaxed = poses;
  for (std::size_t i = 1; i < scans.size(); ++i) {
    Eigen::Isometry3d pose(lum.getTransformation(static_cast<Lum::Vertex>(i)).matrix().cast<double>());
    pose = anchor * pose;
    pose.linear() = Eigen::Quaterniond(pose.rotation()).normalized().toRotationMatrix();
    relaxed[i] = pose;
  }
  return relaxed;
}
} // namespace pcl_semantic
