#pragma once
// Internal helpers shared by the quality sources. The exact predicates are implemented with
// CGAL's Exact_predicates_inexact_constructions_kernel in self_intersection.cpp, so that CGAL
// headers stay in one translation unit.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh::detail {

/// True when the three points are collinear (zero area), decided exactly.
bool is_degenerate(const Vec3& a, const Vec3& b, const Vec3& c);

/// A compact model-wide numbering of nodes: vertices with the same `v:node` id get the same key;
/// vertices without a node id (negative) get a key of their own. Keys are 0 .. count-1.
struct NodeKeys {
    std::vector<std::vector<std::uint32_t>> of_vertex;  ///< [surface index][vertex index]
    std::size_t count = 0;
};
NodeKeys node_keys(const Model& model);

}  // namespace geomesh::detail
