#pragma once
/// \file volume.h
/// A tetrahedral mesh with one region label per tetrahedron: what gm-tet produces, what the .inp
/// (C3D4), .vtu and .msh writers write, and what gm-quality measures. Points are shared with
/// the surface model through its node numbering when both are present.

#include <array>
#include <map>
#include <string>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh {

/// Material of a region (the paper's Table 1), written as Abaqus *MATERIAL / *SOLID SECTION.
struct Material {
    std::string name;
    double density = 0.0;         ///< [kg/m^3]; 0 = not given
    double youngs_modulus = 0.0;  ///< [Pa]; 0 = not given
    double poisson_ratio = 0.0;   ///< [-]
    double porosity = -1.0;       ///< [-]; < 0 = not given (kept as a comment)
};

struct VolumeMesh {
    std::vector<Vec3> points;
    std::vector<std::array<int, 4>> tets;  ///< indices into points; positively oriented
    std::vector<int> tet_region;           ///< region id per tet (Model::regions ids)
    /// The first `surface_points` points are the model's nodes in NodeNumbering order (gm-tet's
    /// output): writers then write them once and tie surface and volume together. 0: separate.
    std::size_t surface_points = 0;
    std::map<int, Material> materials;  ///< by region id (optional)
    bool empty() const { return tets.empty(); }
};

}  // namespace geomesh
