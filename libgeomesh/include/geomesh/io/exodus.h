#pragma once
/// \file exodus.h
/// Exodus II output of a tetrahedral mesh (PyLith, MOOSE, Cubit/Trelis users): element blocks
/// per region, side sets per surface side, node sets per surface and per free edge. The layout
/// is computed apart from the writing so that it can be checked without the library.

#include <string>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh {

/// What write_exodus writes, in Exodus' numbering (elements, nodes and sides from 1).
struct ExodusLayout {
    struct Block {
        int id = 0;                     ///< the region id + block_id_offset
        std::string name;               ///< the region name
        std::vector<std::size_t> tets;  ///< model.volume.tets, in order; numbered block by block
    };
    /// The faces of a surface seen from one side: element and local side (Exodus TETRA: side 1
    /// = corners 1 2 4, 2 = 2 3 4, 3 = 1 4 3, 4 = 1 3 2, each with the normal pointing out).
    struct SideSet {
        std::string name;  ///< `<surface>_front` / `<surface>_back`, or `<surface>` if one-sided
        int surface = 0;
        bool front = true;  ///< the tets on the side the surface's normal points to
        std::vector<int> elements, sides;
    };
    struct NodeSet {
        std::string name;  ///< `<surface>` (its nodes) or `<surface>_edge` (its free edges)
        int surface = 0;
        std::vector<int> nodes;
    };
    std::vector<Block> blocks;  ///< by region id
    /// Added to every region id to make the block ids positive: 0 unless a region id is <= 0.
    int block_id_offset = 0;
    std::vector<SideSet> side_sets;
    std::vector<NodeSet> node_sets;
};

/// The Exodus layout of the model's volume mesh. \throws InvalidInput when there is no tet or a
/// surface triangle is not a face of the volume mesh (naming it).
ExodusLayout exodus_layout(const Model& model);

/// Writes the model's volume mesh as Exodus II (netCDF, 64-bit reals, 32-bit ints) at `path`,
/// through a temporary file renamed on success. Info records state the length unit, the
/// coordinate system and the z axis. \throws IoError, InvalidInput (exodus_layout; `-`).
void write_exodus(const Model& model, const std::string& path);

}  // namespace geomesh
