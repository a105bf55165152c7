cmake_minimum_required(VERSION 3.16)
project(pcl_semantic VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(PCL_SEMANTIC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PCL_SEMANTIC_BUILD_APPS "Build the pcl_semantic_* command-line tools" ON)
option(PCL_SEMANTIC_BUILD_EXAMPLES "Build the example programs" ON)
option(PCL_SEMANTIC_BUILD_BENCH "Build the benchmark programs" ON)
option(PCL_SEMANTIC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

if(PCL_SEMANTIC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# We need none of VTK's headers (pcl_io links it internally), and Debian 12's VTK 9.1 config
# fails without MPI's CMake targets: keep PCL's optional VTK look-up from running at all.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
# Only the PCL modules we use: keeps configure time and link lines short.
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search filters registration)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Where the shared real scans live (never copied into the project).
set(PCL_SEMANTIC_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the real sample scans (3dtk_dat/, pcl_room_scans/)")

add_subdirectory(pcl_semantic)
if(PCL_SEMANTIC_BUILD_APPS)
  add_subdirectory(apps)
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
