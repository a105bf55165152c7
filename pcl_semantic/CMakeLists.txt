# One shared library. Templates are explicitly instantiated in src/ for the common point
# types, so users of those types never compile the heavy PCL registration templates.
file(GLOB PCL_SEMANTIC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(pcl_semantic SHARED ${PCL_SEMANTIC_SOURCES})
add_library(pcl_semantic::pcl_semantic ALIAS pcl_semantic)
target_include_directories(pcl_semantic PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_include_directories(pcl_semantic SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(pcl_semantic PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(pcl_semantic PUBLIC ${PCL_LIBRARIES} PRIVATE OpenMP::OpenMP_CXX)
target_compile_options(pcl_semantic PRIVATE -Wall -Wextra)
set_target_properties(pcl_semantic PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
