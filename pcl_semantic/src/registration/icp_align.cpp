// Explicit instantiations for the labelled point types.
#include <pcl/registration/transformation_estimation_svd.h>
#include <pcl/registration/impl/transformation_estimation_svd.hpp>
#include <pcl_semantic/registration/impl/icp_align.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_AlignToTarget(T)                                                                              \
  template pcl_semantic::RegistrationResult pcl_semantic::alignToTarget<T, float>(                                     \
      const pcl::PointCloud<T>&, const pcl_semantic::PreparedTarget<T>&, const Eigen::Matrix<float, 4, 4>&,             \
      const pcl_semantic::IcpSettings&, Eigen::Matrix<float, 4, 4>&, const pcl_semantic::IcpHooks<T, float>&);
PCL_INSTANTIATE(AlignToTarget, PCL_SEMANTIC_LABELLED_POINT_TYPES)
