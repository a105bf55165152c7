// Explicit instantiations for the labelled point types.
#include <pcl/registration/correspondence_estimation.h>
#include <pcl_semantic/registration/impl/semantic_correspondence_estimation.hpp>

template class pcl_semantic::SemanticCorrespondenceEstimation<pcl_semantic::PointXYZSemantic, float>;
template class pcl_semantic::SemanticCorrespondenceEstimation<pcl::PointXYZL, float>;
template class pcl_semantic::SemanticCorrespondenceEstimation<pcl::PointXYZRGBL, float>;
