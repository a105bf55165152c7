#pragma once
/// \file classify_scan.h
/// The one "label an unlabelled scan with the default classifier" of the tools and benchmarks.

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/common/point_types.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace pcl_semantic
{
/// Labels `scan` with a default GradientClassifier (organized: the paper's profile gradient,
/// profiles along the columns or, with `profiles_along_rows`, the rows as in a 3DTK pitching
/// scan; unorganized: recovered scan grid or local surfaces). Throws what the classifier throws.
inline pcl::PointCloud<PointXYZSemantic>::Ptr
classifyScan(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan, bool profiles_along_rows = false)
{
  using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;
  Classifier classifier;
  if (profiles_along_rows)
    classifier.setProfileAxis(Classifier::ProfileAxis::Rows);
  classifier.setInputCloud(scan);
  pcl::PointCloud<PointXYZSemantic>::Ptr labelled(new pcl::PointCloud<PointXYZSemantic>);
  classifier.filter(*labelled);
  return labelled;
}
} // namespace pcl_semantic
