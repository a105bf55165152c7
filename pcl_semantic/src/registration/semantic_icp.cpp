// Explicit instantiations: users of these point types never compile the registration templates.
#include <pcl/registration/registration.h>
#include <pcl/registration/transformation_estimation_svd.h>
#include <pcl/registration/impl/registration.hpp>
#include <pcl/registration/impl/transformation_estimation_svd.hpp>
#include <pcl_semantic/registration/impl/semantic_icp.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_SemanticIterativeClosestPoint(T) template class pcl_semantic::SemanticIterativeClosestPoint<T, float>;
PCL_INSTANTIATE(SemanticIterativeClosestPoint, PCL_SEMANTIC_LABELLED_POINT_TYPES)
