#pragma once
// Internal helpers shared by the quality sources (exact predicates: geomesh/core/predicates.h).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh::detail {

/// A compact model-wide numbering of nodes: vertices with the same `v:node` id get the same key;
/// vertices without a node id (negative) get a key of their own. Keys are 0 .. count-1.
struct NodeKeys {
    std::vector<std::vector<std::uint32_t>> of_vertex;  ///< [surface index][vertex index]
    std::size_t count = 0;
};
NodeKeys node_keys(const Model& model);

}  // namespace geomesh::detail
