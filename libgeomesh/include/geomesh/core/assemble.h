#pragma once
/// \file assemble.h
/// Turning raw indexed triangles (what every reader parses) into a Model: coincident vertices are
/// welded (GOCAD TFACE parts and SCEC GFM shells repeat border vertices; separate surfaces that
/// share a curve repeat its nodes), degenerate and duplicate triangles are removed, orientation
/// is made consistent, each surface becomes an OpenMesh mesh, and vertices that cannot be merged
/// without a non-manifold vertex stay separate but linked. Every repair is counted and named.

#include <array>
#include <string>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh {

/// One surface as read: triangles index RawModel::points.
struct RawSurface {
    std::string name;
    std::string source;  ///< file it came from, when several files are merged (messages)
    SurfaceKind kind = SurfaceKind::unknown;
    int id = -1;  ///< surface id from the file; -1 = assign
    std::map<std::string, std::string> info;
    std::vector<std::array<int, 3>> triangles;
    std::vector<int> triangle_patch;           ///< per triangle: index into RawModel::patches
    std::vector<std::size_t> triangle_line;    ///< per triangle: source line (0 = unknown)
    std::vector<std::string> attribute_names;  ///< per-vertex attributes, values in RawModel
};

struct RawPatch {
    int id = -1;  ///< patch id from the file; -1 = assign
    std::string name;
};

/// Everything a reader found, before repair.
struct RawModel {
    std::string source;  ///< file name for messages
    std::vector<Vec3> points;
    /// Per-point attribute values, by name (size of points when present).
    std::map<std::string, std::vector<double>> point_attributes;
    std::vector<RawSurface> surfaces;
    std::vector<RawPatch> patches;
    std::vector<Region> regions;  ///< sides refer to indices into `patches`
    ModelMetadata meta;
    VolumeMesh volume;  ///< tetrahedra read (e.g. C3D4); points index `points`
    /// True when points are shared by index across surfaces already (e.g. .inp): coincident but
    /// distinct points of one surface are then duplicate nodes (a defect), not structure.
    bool indexed_nodes = true;
};

/// Options of assemble().
struct AssembleOptions {
    bool strict = false;         ///< refuse (InvalidInput) instead of repairing defects
    bool weld = true;            ///< merge vertices at identical coordinates
    bool orient = true;          ///< make each surface's orientation consistent
    std::size_t max_named = 10;  ///< how many defective elements to name in each warning
};

/// What assemble() repaired.
struct AssembleReport {
    std::size_t welded_vertices = 0;       ///< coincident vertices merged (structural, no warning)
    std::size_t duplicate_nodes = 0;       ///< coincident distinct nodes in one patch (a defect)
    std::size_t degenerate_triangles = 0;  ///< repeated-vertex triangles removed
    std::size_t zero_area_triangles = 0;   ///< collinear triangles kept (gm-remesh repairs them)
    std::size_t duplicate_triangles = 0;   ///< triangles with the vertex set of another, removed
    std::size_t reoriented_triangles = 0;  ///< flipped to agree with their neighbours
    std::size_t split_vertices = 0;        ///< kept apart (linked) to stay manifold
    std::size_t unused_points = 0;         ///< points no triangle uses (dropped)
    std::vector<std::string> warnings;
};

/// Builds the model. \throws InvalidInput for an index out of range, a non-finite coordinate,
/// an empty surface, or (with `strict`) any repair.
Model assemble(RawModel raw, const AssembleOptions& options = {}, AssembleReport* report = nullptr);

}  // namespace geomesh
