add_library(geomesh_tools_common STATIC common/cli.cpp common/model_io.cpp)
target_link_libraries(geomesh_tools_common PUBLIC geomesh::geomesh CLI11::CLI11
  nlohmann_json::nlohmann_json PRIVATE geomesh_warnings geomesh_sanitize)
target_include_directories(geomesh_tools_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)

foreach(tool gm-convert gm-quality gm-remesh gm-tet gm-intersect gm-extract gm-triangulate gm-extend gm-view)
  add_executable(${tool} ${tool}/main.cpp)
  target_link_libraries(${tool} PRIVATE geomesh_tools_common geomesh_warnings geomesh_sanitize)
endforeach()
