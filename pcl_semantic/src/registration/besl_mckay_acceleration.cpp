// Explicit instantiations (see the header for why these stay out of line).
#include <pcl_semantic/registration/impl/besl_mckay_acceleration.hpp>

template class pcl_semantic::BeslMcKayAcceleration<float>;
template class pcl_semantic::BeslMcKayAcceleration<double>;
