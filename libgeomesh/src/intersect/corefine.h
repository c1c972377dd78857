#pragma once
// The exact part of gm-intersect (src/intersect/corefine.cpp, the only file of the stage that
// includes CGAL): surfaces as indexed triangle soups in, the same surfaces refined along every
// intersection with each other out. Kept behind this plain interface so that CGAL's headers stay
// in one translation unit.

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh::detail {

/// One surface as an indexed triangle soup (consistently oriented, manifold).
struct SoupSurface {
    std::string name;  ///< for messages
    std::vector<Vec3> points;
    std::vector<std::array<int, 3>> triangles;
    bool autorefine = false;  ///< resolve the surface's own self-intersections too
};

struct CorefineStats {
    std::size_t pairs_overlapping = 0;   ///< pairs of surfaces whose bounding boxes overlap
    std::size_t pairs_intersecting = 0;  ///< pairs that had at least one new intersection edge
    std::size_t covered_triangles = 0;   ///< triangles dropped where a later surface lies exactly
                                         ///< on an earlier one (coplanar overlap)
    std::size_t self_intersecting_surfaces = 0;  ///< surfaces split to resolve their crossings
    std::size_t self_intersecting_pieces = 0;    ///< the pieces they were split into
    double seconds = 0.0;
};

/// Corefines, in order, every surface with every earlier surface whose bounding box overlaps it
/// (CGAL::Polygon_mesh_processing::corefine with exact constructions), so that afterwards the
/// surfaces meet only along common edges and at common vertices. Where a later surface lies
/// exactly on an earlier one, its coinciding triangles are dropped (the earlier surface keeps
/// the overlap). Points are rounded to doubles by a function of their exact value alone: the same
/// value for the same point in every surface. A surface marked `autorefine` is first split into
/// pieces free of self-intersections, which are corefined with each other like separate
/// surfaces and joined again in the output. \throws InvalidInput naming the surfaces when CGAL
/// finds a self-intersection or fails.
void corefine_all(std::vector<SoupSurface>& surfaces,
                  CorefineStats* stats,
                  const std::function<void(const std::string&)>& progress);

}  // namespace geomesh::detail

namespace geomesh::detail {

/// Triangulates a simple counter-clockwise polygon whose boundary points are all given in order
/// (kept as they are: no point is added on the boundary) together with interior points, by a
/// constrained Delaunay triangulation. Indices: boundary points, then interior points; the
/// triangles are counter-clockwise seen from +z.
std::vector<std::array<int, 3>> triangulate_polygon(
    const std::vector<std::array<double, 2>>& boundary,
    const std::vector<std::array<double, 2>>& interior);

/// The first pair of edges (i, j), i < j, of the closed polygon that cross or touch where they
/// should not (exact predicates); {-1, -1} when the polygon is simple. Edge i runs from point i
/// to point i+1.
std::array<int, 2> polygon_crossing(const std::vector<std::array<double, 2>>& polygon);

/// Exact sign of the polygon's orientation (+1 counter-clockwise, -1 clockwise, 0 degenerate).
/// \pre the polygon is simple.
int polygon_orientation(const std::vector<std::array<double, 2>>& polygon);

}  // namespace geomesh::detail
