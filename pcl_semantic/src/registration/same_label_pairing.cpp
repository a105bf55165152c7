// Explicit instantiations for the labelled point types.
#include <pcl_semantic/registration/impl/same_label_pairing.hpp>

template class pcl_semantic::SameLabelPairing<pcl_semantic::PointXYZSemantic>;
template class pcl_semantic::SameLabelPairing<pcl::PointXYZL>;
template class pcl_semantic::SameLabelPairing<pcl::PointXYZRGBL>;
