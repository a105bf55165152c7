// Explicit instantiations for the labelled point types.
#include <pcl_semantic/registration/impl/label_aware_normals.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_LabelAwareNormals(T) template class pcl_semantic::LabelAwareNormals<T>;
PCL_INSTANTIATE(LabelAwareNormals, PCL_SEMANTIC_LABELLED_POINT_TYPES)
