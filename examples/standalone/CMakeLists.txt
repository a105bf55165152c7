# A project of its own that uses an installed pcl_semantic, as a user's would:
#   cmake -S examples/standalone -B build-standalone -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build build-standalone
# .ci/run builds it against a fresh `cmake --install` to prove the package works.
cmake_minimum_required(VERSION 3.16)
project(pcl_semantic_standalone_example LANGUAGES CXX)

# Brings PCL (common io kdtree search filters registration) and OpenMP along.
find_package(pcl_semantic 0.5 REQUIRED)

add_executable(label_scan ${CMAKE_CURRENT_SOURCE_DIR}/../label_scan.cpp)
target_link_libraries(label_scan PRIVATE pcl_semantic::pcl_semantic)

# PCL's own algorithms on PointXYZSemantic, without PCL_NO_PRECOMPILE.
add_executable(pcl_pipeline_on_semantic_points ${CMAKE_CURRENT_SOURCE_DIR}/../pcl_pipeline_on_semantic_points.cpp)
target_link_libraries(pcl_pipeline_on_semantic_points PRIVATE pcl_semantic::pcl_semantic)
