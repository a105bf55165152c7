// Precompiled header shared by every tests/test_*.cpp (built once, REUSE_FROM by the others):
// GoogleTest, the PCL registration headers and the library headers most tests include.
// Build-time only. Switch off with -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/simulation/scan_simulator.h>
