// Explicit instantiations for the labelled point types.
#include <pcl/registration/correspondence_estimation.h>
#include <pcl_semantic/registration/impl/semantic_correspondence_estimation.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_SemanticCorrespondenceEstimation(T) template class pcl_semantic::SemanticCorrespondenceEstimation<T, float>;
PCL_INSTANTIATE(SemanticCorrespondenceEstimation, PCL_SEMANTIC_LABELLED_POINT_TYPES)
