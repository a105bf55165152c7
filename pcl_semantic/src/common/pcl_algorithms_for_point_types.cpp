// PCL templates that PCL's own libraries instantiate for PCL's point types but not for
// PointXYZSemantic: our classes derive from some of them, and a PCL user's own pipeline on
// PointXYZSemantic (NaN removal, voxel grid, pass-through, index extraction, FLANN search)
// links against these without PCL_NO_PRECOMPILE (examples/pcl_pipeline_on_semantic_points.cpp).
#include <pcl_semantic/common/detail/point_type_lists.h>

#include <pcl/impl/instantiate.hpp>
#include <pcl/impl/pcl_base.hpp>
#include <pcl/filters/impl/extract_indices.hpp>
#include <pcl/filters/impl/filter.hpp>
#include <pcl/filters/impl/filter_indices.hpp>
#include <pcl/filters/impl/passthrough.hpp>
#include <pcl/filters/impl/voxel_grid.hpp>
#include <pcl/search/impl/search.hpp>

#define PCL_INSTANTIATE_Filter(T) template class pcl::Filter<T>;

PCL_INSTANTIATE(PCLBase, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(Search, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(Filter, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(FilterIndices, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(removeNaNFromPointCloud, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(removeNanFromPointCloud, PCL_SEMANTIC_OWN_POINT_TYPES) // the indices-only overload
PCL_INSTANTIATE(VoxelGrid, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(getMinMax3D, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(PassThrough, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(ExtractIndices, PCL_SEMANTIC_OWN_POINT_TYPES)
