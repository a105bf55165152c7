// Explicit instantiations for the labelled point types.
#include <pcl_semantic/registration/impl/point_to_plane_estimation.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_PointToPlaneEstimation(T) template class pcl_semantic::PointToPlaneEstimation<T, float>;
PCL_INSTANTIATE(PointToPlaneEstimation, PCL_SEMANTIC_LABELLED_POINT_TYPES)
