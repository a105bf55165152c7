# Each apps/<name>.cpp becomes the tool pcl_semantic_<name>.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${APP_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(pcl_semantic_${name} ${src})
  target_link_libraries(pcl_semantic_${name} PRIVATE pcl_semantic::pcl_semantic)
  set_target_properties(pcl_semantic_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
