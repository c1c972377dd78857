#pragma once
/// \file extract.h
/// Extraction of a conforming multi-region surface model from a cube of cell values (paper
/// sec. 2): cells are classified into strata by value ranges or by integer label, and the faces
/// between cells of different strata (and the cube's outer faces) become the stair case: two
/// triangles per face, nodes shared, every face with its two region sides, one surface per pair
/// of regions that touch, and the edges where three or more regions meet as curves of the link
/// layer. Each surface is made manifold where cells of one region touch along an edge or at a
/// corner only: a node gets one vertex per sheet through it (the face-connected groups of cells
/// around the corner tell the sheets apart), all linked as one node, so the model is valid as it
/// is: gm-tet can fill it without remeshing.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "geomesh/core/model.h"
#include "geomesh/io/cube.h"

namespace geomesh {

/// One stratum: the values in [lo, hi).
struct Stratum {
    double lo = 0.0, hi = 0.0;
    std::string name;  ///< empty: "stratum_<i>" (from 1, in the order of the ranges)
};

/// How regions of one class that touch only along an edge or at a corner are separated (paper
/// sec. 2).
enum class Separation {
    none,      ///< kept touching: each sheet gets its own vertex, all linked as one node
    discard,   ///< one cell at the contact joins the neighbouring class it shares most faces
               ///< with (the paper's choice for its example)
    duplicate  ///< the contact's points are duplicated, one per side, and moved inward by the
               ///< separation offset; where more than two classes meet there, a cell is discarded
};
const char* to_string(Separation s);
/// "none", "discard", "duplicate". \throws InvalidInput.
Separation parse_separation(const std::string& text);

/// Progress of a long extraction: the phase and its fraction done (0..1).
using ExtractProgressFn = std::function<void(const std::string& phase, double fraction)>;

struct ExtractParams {
    std::string property;         ///< the cube property to classify; empty = the cube's only one
    bool labels = false;          ///< each distinct integer value is its own region (else `strata`)
    std::vector<Stratum> strata;  ///< increasing, disjoint ranges (sec. 2's velocity ranges)
    std::map<long long, std::string> label_names;  ///< label -> region name ("label_<v>" else)
    std::int64_t slab_layers = 16;                 ///< >= 1: w-layers read at a time
    /// >= 1 each: cells merged along u, v, w into one (values averaged, labels by majority,
    /// ties to the lower label); a last partial block is merged from the cells it has.
    std::array<std::int64_t, 3> merge{1, 1, 1};
    /// >= 0: a face-connected piece of fewer cells than this (a small feature, an outside
    /// feature or an internal hole alike, paper sec. 6.1) is given to the neighbouring class it
    /// shares most faces with (ties: the lower class; the cube's outside is no neighbour, so a
    /// cube whose every cell is selected keeps every cell in some region); 0 or 1 = off.
    std::int64_t min_cells = 2;
    /// >= 1 each: a piece whose longest run of cells along u (v, w) is shorter than this is
    /// given away like a small one (a run across the whole cube always passes); 1 = off.
    std::array<std::int64_t, 3> min_thickness{1, 1, 1};
    /// A cell with exactly one face-neighbour of its class (a one-face wart) joins the class it
    /// shares most of its other faces with; not when its piece is only two cells (removing it
    /// would split the piece).
    bool remove_warts = true;
    Separation separate = Separation::discard;
    /// duplicate: distance the duplicated points move inward [model units]; 0 = a tenth of the
    /// shortest cell step.
    double separation_offset = 0.0;
    /// Rounds of each iterated cleanup rule (pieces, separation) at most.
    int max_rounds = 32;
    /// Dip/azimuth smoothing: iterations (0 = the stair case as it is).
    int smooth_iterations = 0;
    /// Properties holding dip and azimuth (degrees; azimuth of the dip direction, clockwise
    /// from +v = north); empty: estimated from the classified cells (structure tensor).
    std::string dip_property, azimuth_property;
    ExtractProgressFn progress;  ///< optional
    /// When set, receives the final class of every (merged) cell, u fastest: the region id, 0
    /// outside the model.
    std::vector<std::uint16_t>* classes_out = nullptr;
};
/// \throws InvalidInput: neither labels nor strata, both, ranges not increasing, a slab of no
/// layer.
void validate(const ExtractParams& params);

/// Strata from range bounds V0 < V1 < ... < Vn (n strata). \throws InvalidInput naming the first
/// bound that does not increase, or fewer than two bounds.
std::vector<Stratum> strata_from_bounds(const std::vector<double>& bounds);
/// Strata from a config value: an array of bounds, or a tree of
/// `{"range": [lo, hi], "name": ..., "split": [ ... ]}` whose leaves are the strata (the paper's
/// nested sub-ranges). \throws InvalidInput naming what is wrong.
std::vector<Stratum> strata_from_json(const nlohmann::json& ranges);
/// Region names by label from a JSON file's content: a flat object {"7": "name"} or an array of
/// objects with "name" and an id ("domain_id", "id", "label" or "value"), at the top or one level
/// down (SCEC's gfm_region.json). \throws InvalidInput.
std::map<long long, std::string> label_names_from_json(const nlohmann::json& j);

/// One extracted region.
struct ExtractRegion {
    int id = 0;  ///< model region id (1 ..; 0 is the universe)
    std::string name;
    bool is_label = false;
    long long label = 0;        ///< with labels
    double lo = 0.0, hi = 0.0;  ///< with strata
    std::uint64_t cells = 0;
    std::uint64_t pieces = 0;  ///< face-connected pieces of its cells (a stratum may have several)
    double volume = 0.0;       ///< cells x cell volume [model units^3]
};

/// What one cleanup rule did.
struct CleanupRule {
    std::string rule;                   ///< "min_cells", "min_thickness", "warts", "separation"
    std::uint64_t applied = 0;          ///< pieces given away, warts removed, contacts separated
    std::uint64_t cells = 0;            ///< cells that changed class
    std::vector<std::string> examples;  ///< the first few, with their cells and positions
};

struct ExtractReport {
    std::array<std::int64_t, 3> dims{0, 0, 0};  ///< after merging
    std::array<std::int64_t, 3> input_dims{0, 0, 0};
    double cell_volume = 0.0;
    std::vector<ExtractRegion> regions;
    std::uint64_t outside_cells = 0;  ///< no data or in no range: outside the model
    std::vector<CleanupRule> cleanup;
    Separation separation = Separation::discard;
    std::uint64_t duplicated_points = 0;  ///< duplicate: points made at contacts
    CubeReadStats read;
    std::size_t surfaces = 0, triangles = 0, nodes = 0;
    std::size_t curves = 0;          ///< link-layer edges where three or more regions meet
    std::size_t split_nodes = 0;     ///< nodes with several vertices in one surface (sheets that
                                     ///< touch along an edge or at a corner, left linked)
    std::size_t isolated_faces = 0;  ///< faces given vertices of their own where a fan could not
                                     ///< be a disk (linked to their neighbours by node)
    /// Smoothing: iterations run, nodes moved, moves refused (a flipped face, a crossing), the
    /// area-weighted mean angle [deg] between interface normals and the layer normal before and
    /// after.
    int smooth_iterations = 0;
    std::size_t smooth_moved = 0, smooth_refused = 0;
    double misfit_before = 0.0, misfit_after = 0.0;
    /// Seconds per phase (`write` is the tool's).
    double seconds_read = 0.0, seconds_classify = 0.0, seconds_cleanup = 0.0,
           seconds_staircase = 0.0, seconds_smooth = 0.0, seconds_write = 0.0;
    std::vector<std::string> warnings;
};

/// Classifies the cube and builds the stair-case model in `model` (replaced).
/// \throws InvalidInput (bad parameters, nothing selected, a labels cube with a value that is not
/// an integer, naming the cell), IoError (unreadable values).
ExtractReport extract_staircase(const CubeHeader& cube, const ExtractParams& params, Model& model);

nlohmann::json to_json(const ExtractReport& report);

}  // namespace geomesh
