# Benchmark programs (bench/*.sh runs them). EXCLUDE_FROM_ALL: compiling CGAL's remeshing takes
# about a minute and 2-3 GB, so neither `make build` nor `make test` builds it; `make bench` and
# bench/remesh.sh ask for the target explicitly.
add_executable(bench_cgal_remesh EXCLUDE_FROM_ALL cgal_remesh.cpp)
target_link_libraries(bench_cgal_remesh PRIVATE geomesh::geomesh CGAL::CGAL CLI11::CLI11
  nlohmann_json::nlohmann_json geomesh_warnings geomesh_sanitize)
# The peer of gm-intersect (bench/intersect.sh): pairwise CGAL corefinement with Epeck.
add_executable(bench_cgal_corefine EXCLUDE_FROM_ALL cgal_corefine.cpp)
target_link_libraries(bench_cgal_corefine PRIVATE geomesh::geomesh CGAL::CGAL CLI11::CLI11
  nlohmann_json::nlohmann_json geomesh_warnings geomesh_sanitize)
# The other candidate of issue 18 (bench/tet_band.sh): CGAL's tetrahedral_isotropic_remeshing.
add_executable(bench_cgal_tet_remesh EXCLUDE_FROM_ALL cgal_tet_remesh.cpp)
target_link_libraries(bench_cgal_tet_remesh PRIVATE CGAL::CGAL CLI11::CLI11
  nlohmann_json::nlohmann_json geomesh_warnings geomesh_sanitize)
