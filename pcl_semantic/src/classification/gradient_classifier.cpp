// Explicit instantiations so users of the listed point types never compile the template.
#include <pcl_semantic/classification/impl/gradient_classifier.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#include <pcl/impl/instantiate.hpp>

#define PCL_INSTANTIATE_GradientClassifier(In, Out) template class pcl_semantic::GradientClassifier<In, Out>;

PCL_INSTANTIATE_PRODUCT(GradientClassifier, (PCL_SEMANTIC_CLASSIFIER_INPUT_TYPES)(PCL_SEMANTIC_LABELLED_POINT_TYPES))
