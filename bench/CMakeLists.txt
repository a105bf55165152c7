# Benchmark programs: print tables, never run as tests.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_semantic_tool_support pcl_semantic::pcl_semantic_simulation
    pcl_semantic::pcl_semantic_visualization OpenMP::OpenMP_CXX)
  target_compile_definitions(${name} PRIVATE PCL_SEMANTIC_DATA_DIR="${PCL_SEMANTIC_DATA_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
