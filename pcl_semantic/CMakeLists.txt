# Three shared libraries, one folder per module (see docs/DESIGN.md):
#   pcl_semantic                common io classification filters search registration mapping
#   pcl_semantic_simulation     simulation (scenes, scanner and robot models, ground truth)
#   pcl_semantic_visualization  visualization (label pictures)
# The core never includes simulation/ or visualization/. Templates are explicitly instantiated
# in src/ for the point types of common/detail/point_type_lists.h, so users of those types never
# compile the heavy PCL registration templates.
set(PCL_SEMANTIC_CORE_MODULES common io classification filters search registration mapping)
set(PCL_SEMANTIC_SOURCES)
foreach(module ${PCL_SEMANTIC_CORE_MODULES})
  file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/*.cpp)
  list(APPEND PCL_SEMANTIC_SOURCES ${module_sources})
endforeach()
add_library(pcl_semantic SHARED ${PCL_SEMANTIC_SOURCES})
add_library(pcl_semantic::pcl_semantic ALIAS pcl_semantic)

file(GLOB PCL_SEMANTIC_SIMULATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/simulation/*.cpp)
add_library(pcl_semantic_simulation SHARED ${PCL_SEMANTIC_SIMULATION_SOURCES})
add_library(pcl_semantic::pcl_semantic_simulation ALIAS pcl_semantic_simulation)
target_link_libraries(pcl_semantic_simulation PUBLIC pcl_semantic)

file(GLOB PCL_SEMANTIC_VISUALIZATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/visualization/*.cpp)
add_library(pcl_semantic_visualization SHARED ${PCL_SEMANTIC_VISUALIZATION_SOURCES})
add_library(pcl_semantic::pcl_semantic_visualization ALIAS pcl_semantic_visualization)
target_link_libraries(pcl_semantic_visualization PUBLIC pcl_semantic)

# pcl_semantic/version.h (PCL_SEMANTIC_VERSION_*), generated from project(... VERSION).
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in
  ${PROJECT_BINARY_DIR}/include/pcl_semantic/version.h @ONLY)

target_include_directories(pcl_semantic PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# PCL_LIBRARIES holds PCL's imported targets (pcl_common, ..., FLANN::FLANN, Boost::*) plus a
# few absolute library paths: all exportable as they are, because the installed config runs
# find_dependency(PCL) with the same components, which re-creates those targets for the user.
# The targets carry PCL's include directories (as system includes) and definitions, so no
# ${PCL_INCLUDE_DIRS} here: that would bake this machine's paths into the installed package.
# OpenMP is public: impl/semantic_icp.hpp (compiled by users with their own point types)
# includes <omp.h> and calls omp_get_max_threads().
target_link_libraries(pcl_semantic PUBLIC ${PCL_LIBRARIES} OpenMP::OpenMP_CXX)
target_link_libraries(pcl_semantic PRIVATE Ceres::ceres)
target_compile_features(pcl_semantic PUBLIC cxx_std_17)
foreach(lib pcl_semantic pcl_semantic_simulation pcl_semantic_visualization)
  target_compile_options(${lib} PRIVATE -Wall -Wextra)
endforeach()
# Build time only (PRIVATE: never exported): the heavy PCL/Eigen headers parsed once for the
# core's 32 files, see cmake/pch/library_pch.h (measured: their compile time -12 %). Not for
# simulation/ and visualization/: a shared library's PCH is valid only in its own target
# (<target>_EXPORTS differs) and their 7 light files gain less than a PCH of their own costs.
target_precompile_headers(pcl_semantic PRIVATE ${PROJECT_SOURCE_DIR}/cmake/pch/library_pch.h)
# Before 1.0 a minor release may break the ABI (semantic versioning), so the soname carries
# major.minor; the package version file uses the same rule (see the top-level CMakeLists).
set_target_properties(pcl_semantic pcl_semantic_simulation pcl_semantic_visualization PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

install(TARGETS pcl_semantic pcl_semantic_simulation pcl_semantic_visualization EXPORT pcl_semanticTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/pcl_semantic DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/include/pcl_semantic/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pcl_semantic)
