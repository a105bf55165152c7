// Precompiled header of the library's own translation units (pcl_semantic, _simulation,
// _visualization): the PCL and Eigen headers most of src/ includes, parsed once per build
// instead of once per .cpp. Build-time only: not installed, never seen by users. Nothing here
// depends on PCL_NO_PRECOMPILE (no project file defines it) or on a macro a .cpp sets first.
// Switch off with -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON (e.g. to check each file's includes).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/common/transforms.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/registration.h>
