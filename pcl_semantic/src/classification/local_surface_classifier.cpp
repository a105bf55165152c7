// Explicit instantiations so users of the listed point types never compile the template.
#include <pcl_semantic/classification/impl/local_surface_classifier.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#include <pcl/impl/instantiate.hpp>

#define PCL_INSTANTIATE_LocalSurfaceClassifier(In, Out) template class pcl_semantic::LocalSurfaceClassifier<In, Out>;

PCL_INSTANTIATE_PRODUCT(LocalSurfaceClassifier, (PCL_SEMANTIC_CLASSIFIER_INPUT_TYPES)(PCL_SEMANTIC_LABELLED_POINT_TYPES))
