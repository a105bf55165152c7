// Explicit instantiations for the labelled point types.
#include <pcl_semantic/registration/impl/prepared_target.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_PreparedTarget(T) template class pcl_semantic::PreparedTarget<T>;
PCL_INSTANTIATE(PreparedTarget, PCL_SEMANTIC_LABELLED_POINT_TYPES)
