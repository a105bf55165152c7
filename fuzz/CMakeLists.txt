# libFuzzer targets for the file parsers (3DTK .3d / .pose reader, TUM pose parser, .pcd loading).
# A separate project because libFuzzer needs clang, while the library is built with the
# system compiler; the parsers' sources are compiled here with coverage instrumentation,
# AddressSanitizer and UndefinedBehaviorSanitizer.
#
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build-fuzz -j2
#   build-fuzz/fuzz_uos_scan -max_total_time=60 build-fuzz/corpus/uos_scan fuzz/corpus/uos_scan
#
# (scripts/run_fuzz.sh does this for every target; .ci/run calls it.)
cmake_minimum_required(VERSION 3.16)
project(pcl_semantic_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Same VTK workaround as the top-level CMakeLists (Debian 12's VTK config needs MPI).
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)

set(PCL_SEMANTIC_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

# The parsers under test, instrumented for coverage (fuzzer-no-link) and sanitizers.
add_library(fuzzed_parsers STATIC
  ${PCL_SEMANTIC_ROOT}/pcl_semantic/src/io/uos_reader.cpp
  ${PCL_SEMANTIC_ROOT}/pcl_semantic/src/io/tum_pose_file.cpp
  ${PCL_SEMANTIC_ROOT}/pcl_semantic/src/io/atomic_file.cpp
  ${PCL_SEMANTIC_ROOT}/pcl_semantic/src/io/sequence_io.cpp
  ${PCL_SEMANTIC_ROOT}/pcl_semantic/src/io/pcd_header_check.cpp
  ${PCL_SEMANTIC_ROOT}/pcl_semantic/src/io/pcd_field_reader.cpp
  ${PCL_SEMANTIC_ROOT}/pcl_semantic/src/common/point_types.cpp)
target_include_directories(fuzzed_parsers PUBLIC ${PCL_SEMANTIC_ROOT}/pcl_semantic/include)
target_compile_options(fuzzed_parsers PRIVATE -fsanitize=fuzzer-no-link ${SANITIZERS})
target_link_libraries(fuzzed_parsers PUBLIC pcl_common pcl_io)

foreach(name fuzz_uos_scan fuzz_uos_pose fuzz_tum_poses fuzz_load_scan)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${SANITIZERS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${SANITIZERS})
  target_link_libraries(${name} PRIVATE fuzzed_parsers)
endforeach()
