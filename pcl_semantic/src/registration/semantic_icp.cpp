// Explicit instantiations: users of these point types never compile the registration templates.
#include <pcl/registration/registration.h>
#include <pcl/registration/transformation_estimation_svd.h>
#include <pcl/registration/impl/registration.hpp>
#include <pcl/registration/impl/transformation_estimation_svd.hpp>
#include <pcl_semantic/registration/impl/semantic_icp.hpp>

template class pcl_semantic::SemanticIterativeClosestPoint<pcl_semantic::PointXYZSemantic, float>;
template class pcl_semantic::SemanticIterativeClosestPoint<pcl::PointXYZL, float>;
template class pcl_semantic::SemanticIterativeClosestPoint<pcl::PointXYZRGBL, float>;
