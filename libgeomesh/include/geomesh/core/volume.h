#pragma once
/// \file volume.h
/// A tetrahedral mesh with one region label per tetrahedron: what gm-tet produces, what the .inp
/// (C3D4), .vtu and .msh writers write, and what gm-quality measures. Points are shared with
/// the surface model through its node numbering when both are present.

#include <array>
#include <string>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh {

struct VolumeMesh {
    std::vector<Vec3> points;
    std::vector<std::array<int, 4>> tets;  ///< indices into points
    std::vector<int> tet_region;           ///< region id per tet (Model::regions ids)
    bool empty() const { return tets.empty(); }
};

}  // namespace geomesh
