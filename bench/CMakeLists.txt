# Benchmark programs: print tables, never run as tests. Each bench_<name>.cpp is a program;
# bench_support (timing, formatting, tables) and the peers (other libraries' registration and
# search, each optional) are shared by all of them.

# Optional peers: found when installed (Debian libopen3d-dev, libnanoflann-dev); without one
# the benches print a row "not built: ... not found" in its place.
find_package(Open3D QUIET)
find_package(nanoflann QUIET)
if(Open3D_FOUND)
  message(STATUS "bench: Open3D ${Open3D_VERSION} found (peer rows in bench_registration, bench_real_pairs)")
else()
  message(STATUS "bench: Open3D not found, its peer rows say \"not built\"")
endif()
if(nanoflann_FOUND)
  message(STATUS "bench: nanoflann ${nanoflann_VERSION} found (peer rows in bench_kdtree)")
else()
  message(STATUS "bench: nanoflann not found, its peer rows say \"not built\"")
endif()

add_library(pcl_semantic_bench_support STATIC bench_support.cpp peers/open3d_icp.cpp)
target_include_directories(pcl_semantic_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pcl_semantic_bench_support PUBLIC pcl_semantic::pcl_semantic OpenMP::OpenMP_CXX)
if(Open3D_FOUND)
  # Open3D's headers only in peers/open3d_icp.cpp (a translation unit of its own).
  target_link_libraries(pcl_semantic_bench_support PRIVATE Open3D::Open3D)
  target_compile_definitions(pcl_semantic_bench_support PUBLIC PCL_SEMANTIC_HAVE_OPEN3D)
endif()
if(nanoflann_FOUND)
  target_link_libraries(pcl_semantic_bench_support PUBLIC nanoflann::nanoflann)
  target_compile_definitions(pcl_semantic_bench_support PUBLIC PCL_SEMANTIC_HAVE_NANOFLANN)
endif()

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
list(REMOVE_ITEM BENCH_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench_support.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_semantic_bench_support pcl_semantic_tool_support
    pcl_semantic::pcl_semantic_simulation pcl_semantic::pcl_semantic_visualization OpenMP::OpenMP_CXX)
  target_compile_definitions(${name} PRIVATE PCL_SEMANTIC_DATA_DIR="${PCL_SEMANTIC_DATA_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
# Only bench_scaling counts its heap: heap_meter.cpp replaces malloc in the program that links it.
target_sources(bench_scaling PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/heap_meter.cpp)

# Not a bench (no timing): the sequence evaluator docs/bench/run_sequences.sh calls per row.
add_executable(evaluate_sequence ${CMAKE_CURRENT_SOURCE_DIR}/evaluate_sequence.cpp)
target_link_libraries(evaluate_sequence PRIVATE pcl_semantic_bench_support pcl_semantic_tool_support)
set_target_properties(evaluate_sequence PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
