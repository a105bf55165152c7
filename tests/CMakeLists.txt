# One GoogleTest executable per tests/test_<name>.cpp, registered with ctest.
find_package(GTest REQUIRED)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_semantic::pcl_semantic_simulation
    pcl_semantic::pcl_semantic_visualization GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PCL_SEMANTIC_DATA_DIR="${PCL_SEMANTIC_DATA_DIR}"
    PCL_SEMANTIC_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
    PCL_SEMANTIC_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 900)
endforeach()
