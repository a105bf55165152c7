// Explicit instantiations of the align loop.
#include <pcl_semantic/registration/impl/icp_core.hpp>

template class pcl_semantic::IcpCore<float>;
template class pcl_semantic::IcpCore<double>;
