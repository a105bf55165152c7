// PCL base templates that PCL's own libraries instantiate for its point types but not for
// PointXYZSemantic; our classes derive from them.
#include <pcl_semantic/point_types.h>

#include <pcl/search/search.h>
#include <pcl/search/impl/search.hpp>

template class pcl::search::Search<pcl_semantic::PointXYZSemantic>;
