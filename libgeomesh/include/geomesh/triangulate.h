#pragma once
/// \file triangulate.h
/// Horizons from seismic picks (issue 14): point sets read from CSV/XYZ text, GOCAD VSets or
/// Irap points, triangulated by a 2.5-D Delaunay triangulation in their best-fit plane. The
/// border follows the data (triangles with an edge longer than the maximum edge length are
/// peeled from the outside in), holes in the data are bridged unless larger than a given area,
/// and no triangle crosses a given fault (exact test): a cut fault leaves a border on each side,
/// for gm-extend.

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh {

/// One set of picks: one future surface.
struct PickSet {
    std::string name;
    std::string source;  ///< file (and line range) it came from, for messages
    std::vector<Vec3> points;
};

/// Reads picks. CSV/XYZ text (`.csv`, `.txt`, `.xyz`, `.dat`; delimiter `;`, `,`, tab or blanks,
/// detected; a header naming X, Y, Z, else the first three columns), GOCAD VSet/PointSet (`.vs`,
/// VRTX/PVRTX lines) and Irap RMS points (`.irap`, `.poi`; x y z per line, 999 separators
/// skipped). With `split_by` (a header column), one set per distinct value, named
/// `<file stem>_<value>` (just the stem when there is one value); empty = split by `Strati`
/// when that column exists; "-" = never split. \throws IoError (unreadable) or InvalidInput (no
/// X/Y/Z, a value that is not a number or NaN: names the file and line).
std::vector<PickSet> read_picks(const std::string& path, const std::string& split_by = {});

struct TriangulateParams {
    double max_edge = 0.0;     ///< > 0: longest edge of a border triangle; 0 = 3 x the median
                               ///< Delaunay edge length of the picks
    double keep_holes = -1.0;  ///< >= 0: holes inside the data larger than this area stay holes;
                               ///< < 0 = every hole bridged
};

/// What triangulating one set did.
struct TriangulateReport {
    std::string name;
    std::size_t picks = 0, duplicates_merged = 0, triangles = 0;
    std::size_t removed_border = 0;  ///< long triangles peeled from the outside
    std::size_t removed_fault = 0;   ///< triangles that crossed a fault
    std::size_t holes_kept = 0, hole_triangles = 0;
    std::size_t holes_bridged = 0;
    std::size_t dropped_bowtie = 0;  ///< faces OpenMesh cannot hold (two fans at one pick)
    double max_edge = 0.0;
    double area = 0.0;
};

/// Triangulates `picks` into a new horizon surface of `model` (node ids fresh). Faults: every
/// face of `faults` is a barrier. \throws InvalidInput: fewer than 3 picks, all collinear, NaN.
TriangulateReport triangulate_picks(const PickSet& picks,
                                    const Model& faults,
                                    const TriangulateParams& params,
                                    Model& model);

nlohmann::json to_json(const TriangulateReport& report);

}  // namespace geomesh
