// Explicit instantiations for the labelled point types.
#include <pcl_semantic/registration/impl/same_label_pairing.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_SameLabelPairing(T) template class pcl_semantic::SameLabelPairing<T>;
PCL_INSTANTIATE(SameLabelPairing, PCL_SEMANTIC_LABELLED_POINT_TYPES)
