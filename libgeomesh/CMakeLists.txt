add_library(geomesh
  src/core/error.cpp
  src/core/model.cpp
  src/core/links.cpp
  src/core/assemble.cpp
  src/core/analysis.cpp
  src/core/topology_ops.cpp
  src/core/checks.cpp
  src/core/spatial_index.cpp
  src/core/predicates.cpp
  src/core/volume.cpp
  src/io/text_reader.cpp
  src/io/io.cpp
  src/io/inp.cpp
  src/io/obj.cpp
  src/io/off_stl_ply.cpp
  src/io/gocad.cpp
  src/io/irap.cpp
  src/io/vtu_msh.cpp
  src/io/exodus.cpp
  src/io/simulators.cpp
  src/io/puml.cpp
  src/io/cube.cpp
  src/quality/hausdorff.cpp
  src/quality/quality.cpp
  src/quality/self_intersection.cpp
  src/quality/svg.cpp
  src/sizing/sizing.cpp
  src/remesh/certify.cpp
  src/remesh/collapse.cpp
  src/remesh/crossings.cpp
  src/remesh/flip.cpp
  src/remesh/guard.cpp
  src/remesh/reference.cpp
  src/remesh/remesh.cpp
  src/remesh/remesher.cpp
  src/remesh/smooth.cpp
  src/remesh/split.cpp
  src/tet/isolated.cpp
  src/tet/tet.cpp
  src/tet/engine_common.cpp
  src/tet/tetgen_engine.cpp
  src/tet/hxt_engine.cpp
  src/tet/optimise.cpp
  src/tet/split.cpp
  src/intersect/corefine.cpp
  src/intersect/intersect.cpp
  src/intersect/trim.cpp
  src/intersect/stratigraphy.cpp
  src/intersect/regions.cpp
  src/intersect/snap.cpp
  src/intersect/polygon.cpp
  src/extract/extract.cpp
  src/extract/cleanup.cpp
  src/extract/staircase.cpp
  src/extract/smooth.cpp
  src/triangulate/picks.cpp
  src/triangulate/triangulate.cpp
  src/extend/extend.cpp
  src/view/render.cpp
  src/view/font.cpp
  src/view/png.cpp
  src/view/deviation.cpp
)
add_library(geomesh::geomesh ALIAS geomesh)
target_include_directories(geomesh
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(geomesh
  PUBLIC OpenMeshCore nlohmann_json::nlohmann_json
  PRIVATE CGAL::CGAL Eigen3::Eigen geomesh_warnings geomesh_sanitize)
target_compile_definitions(geomesh PUBLIC _USE_MATH_DEFINES)
# gm-view: PNG through libpng, text through FreeType.
target_link_libraries(geomesh PRIVATE PNG::PNG Freetype::Freetype)
# TetGen (AGPL-3.0): only src/tet/tetgen_engine.cpp includes its header.
target_include_directories(geomesh SYSTEM PRIVATE ${TETGEN_INCLUDE_DIR})
# segyio (LGPL-3.0): SEG-Y headers, in src/io/cube.cpp only.
target_include_directories(geomesh SYSTEM PRIVATE ${SEGYIO_INCLUDE_DIR})
target_link_libraries(geomesh PRIVATE ${SEGYIO_LIBRARY})
target_link_libraries(geomesh PRIVATE ${TETGEN_LIBRARY})
# Exodus II (BSD-3-Clause) over netCDF: src/io/exodus.cpp only.
target_include_directories(geomesh SYSTEM PRIVATE ${EXODUS_INCLUDE_DIR})
target_link_libraries(geomesh PRIVATE ${EXODUS_LIBRARY} ${NETCDF_LIBRARY})
# HDF5 (BSD-style) for SeisSol's PUML: src/io/puml.cpp only.
target_include_directories(geomesh SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(geomesh PRIVATE ${HDF5_C_LIBRARIES})
# Gmsh (GPL-2.0+) for the hxt engine: its C header only; the library is dlopen()ed by the engine
# process (src/tet/hxt_engine.cpp says why).
target_include_directories(geomesh SYSTEM PRIVATE ${GMSH_INCLUDE_DIR})
target_link_libraries(geomesh PRIVATE ${CMAKE_DL_LIBS})
if(GEOMESH_EXPENSIVE_CHECKS)
  target_compile_definitions(geomesh PUBLIC GEOMESH_EXPENSIVE_CHECKS)
endif()
target_compile_definitions(geomesh PRIVATE GEOMESH_VERSION="${PROJECT_VERSION}")
# OpenMesh and CGAL headers are third-party: no warnings from them.
get_target_property(_om_inc OpenMeshCore INTERFACE_INCLUDE_DIRECTORIES)
if(_om_inc)
  target_include_directories(geomesh SYSTEM PUBLIC ${_om_inc})
endif()
