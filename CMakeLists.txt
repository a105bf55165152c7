cmake_minimum_required(VERSION 3.16)
project(pcl_semantic VERSION 0.5.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Install layout (lib/, include/, bin/ under the prefix); installed tools find the installed
# library relative to themselves, so the prefix can be moved.
include(GNUInstallDirs)
if(NOT DEFINED CMAKE_INSTALL_RPATH)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

option(PCL_SEMANTIC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PCL_SEMANTIC_BUILD_APPS "Build the pcl_semantic_* command-line tools" ON)
option(PCL_SEMANTIC_BUILD_EXAMPLES "Build the example programs" ON)
option(PCL_SEMANTIC_BUILD_BENCH "Build the benchmark programs" ON)
option(PCL_SEMANTIC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

if(PCL_SEMANTIC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Build time (CI builds from scratch on 2 cores, see .ci/run): link with lld when the compiler
# accepts it (about 1.4 s -> 0.3 s per test program here, 50 programs); precompiled headers
# for the library and the tests (cmake/pch/; -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON turns them
# off, e.g. to check that every file includes what it uses).
option(PCL_SEMANTIC_USE_LLD "Link with lld (-fuse-ld=lld) when the compiler supports it" ON)
if(PCL_SEMANTIC_USE_LLD)
  include(CheckLinkerFlag)
  check_linker_flag(CXX -fuse-ld=lld PCL_SEMANTIC_HAVE_LLD)
  if(PCL_SEMANTIC_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
endif()

# We need none of VTK's headers (pcl_io links it internally), and Debian 12's VTK 9.1 config
# fails without MPI's CMake targets: keep PCL's optional VTK look-up from running at all.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
# Only the PCL modules we use: keeps configure time and link lines short.
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search filters registration)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# Ceres (Debian libceres-dev): the pose graph that closes loops (mapping/pose_graph.h); private to
# libpcl_semantic, so a user of the installed package does not need it.
find_package(Ceres REQUIRED)

# Where the shared real scans live (never copied into the project).
set(PCL_SEMANTIC_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the real sample scans (3dtk_dat/, pcl_room_scans/)")

add_subdirectory(pcl_semantic)
if(PCL_SEMANTIC_BUILD_APPS)
  add_subdirectory(apps)
  # The pcl_semantic_* tools are installed and exported with the library
  # (pcl_semantic::pcl_semantic_map, ...), so a user's CMake can run them too.
  get_property(PCL_SEMANTIC_APP_TARGETS DIRECTORY apps PROPERTY BUILDSYSTEM_TARGETS)
  list(REMOVE_ITEM PCL_SEMANTIC_APP_TARGETS pcl_semantic_tool_support) # the tools' helpers: not installed
  install(TARGETS ${PCL_SEMANTIC_APP_TARGETS} EXPORT pcl_semanticTargets
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(PCL_SEMANTIC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(PCL_SEMANTIC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PCL_SEMANTIC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Package for find_package(pcl_semantic): targets, config (finds PCL and OpenMP for the user)
# and a version file: before 1.0 only the same major.minor is compatible, from 1.0 on the
# same major.
include(CMakePackageConfigHelpers)
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(PCL_SEMANTIC_COMPATIBILITY SameMinorVersion)
else()
  set(PCL_SEMANTIC_COMPATIBILITY SameMajorVersion)
endif()
set(PCL_SEMANTIC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_semantic)
install(EXPORT pcl_semanticTargets NAMESPACE pcl_semantic:: DESTINATION ${PCL_SEMANTIC_CMAKE_DIR})
configure_package_config_file(cmake/pcl_semanticConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pcl_semanticConfig.cmake
  INSTALL_DESTINATION ${PCL_SEMANTIC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pcl_semanticConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY ${PCL_SEMANTIC_COMPATIBILITY})
install(FILES ${PROJECT_BINARY_DIR}/pcl_semanticConfig.cmake ${PROJECT_BINARY_DIR}/pcl_semanticConfigVersion.cmake
  DESTINATION ${PCL_SEMANTIC_CMAKE_DIR})
install(FILES LICENSE CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The settings file that gives what --paper gives (README, "Settings files").
install(FILES examples/paper.conf DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
