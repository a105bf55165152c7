# The tools' own helpers (flag and settings file parsing): a static library, not installed, not part of the API.
add_library(pcl_semantic_tool_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/tool_support/command_line.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tool_support/settings.cpp)
target_include_directories(pcl_semantic_tool_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pcl_semantic_tool_support PUBLIC pcl_semantic::pcl_semantic)

# Each apps/<name>.cpp becomes the tool pcl_semantic_<name>.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${APP_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(pcl_semantic_${name} ${src})
  target_link_libraries(pcl_semantic_${name} PRIVATE pcl_semantic_tool_support
    pcl_semantic::pcl_semantic_simulation pcl_semantic::pcl_semantic_visualization)
  set_target_properties(pcl_semantic_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
