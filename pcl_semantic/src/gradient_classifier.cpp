// Explicit instantiations so users of the common point types never compile the template.
#include <pcl/impl/pcl_base.hpp>
#include <pcl_semantic/impl/gradient_classifier.hpp>

template class pcl::PCLBase<pcl_semantic::PointXYZSemantic>;
template class pcl_semantic::GradientClassifier<pcl::PointXYZ, pcl_semantic::PointXYZSemantic>;
template class pcl_semantic::GradientClassifier<pcl::PointXYZ, pcl::PointXYZL>;
template class pcl_semantic::GradientClassifier<pcl::PointXYZ, pcl::PointXYZRGBL>;
template class pcl_semantic::GradientClassifier<pcl_semantic::PointXYZSemantic, pcl_semantic::PointXYZSemantic>;
