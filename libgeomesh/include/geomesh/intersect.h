#pragma once
/// \file intersect.h
/// Surface intersection, domain bounding and region identification (paper sec. 3.1-3.3,
/// Algorithm 1). Separately made surfaces that cross or touch each other without sharing nodes
/// become one conforming non-manifold model: surfaces are inserted one at a time (faults first),
/// each refined exactly along its intersections with the ones before it (CGAL corefinement with
/// exact constructions); the intersection curves become shared edges of the link layer. A box or
/// a vertically extruded polygon bounds the domain: its faces are triangulated at a spacing and
/// inserted like any other surface, and every piece of the other surfaces outside it is removed.
/// The curves split the surfaces into patches; the regions are the connected volumes between
/// patch sides, found by sorting the faces around every shared edge with exact predicates.

#include <array>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geomesh/core/model.h"
#include "geomesh/params.h"

namespace geomesh {

struct IntersectParams {
    std::string box;      ///< "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX": the domain is this box
    std::string polygon;  ///< file of a simple polygon in the horizontal plane (x y [z] lines;
                          ///< Irap/RMS .pol with its 999 terminator), extruded from bottom to top
    double top = 0.0;     ///< with `polygon`: the two z levels of the extrusion (either order)
    double bottom = 0.0;
    double spacing = 0.0;  ///< > 0: edge length of the bounding faces; 0 = the median edge length
                           ///< of the input surfaces
    std::string order;     ///< comma-separated surface names inserted first, in this order; the
                           ///< others follow: faults, then the rest, bounding faces last
    bool repair_self_intersections = false;  ///< resolve a surface's own self-intersections
                                             ///< (CGAL autorefine) instead of refusing it
    bool allow_outside = false;   ///< drop surfaces wholly outside the domain instead of refusing
    double snap_tolerance = 0.0;  ///< >= 0: a vertex closer than this to another surface becomes a
                                  ///< vertex of both before the exact intersection; 0 = 1e-7 of
                                  ///< the model's bounding diagonal. A snap that would make a
                                  ///< degenerate or turned face or a self-intersection is skipped.
    bool cleanup = true;          ///< remove the slivers and tiny edges the intersection leaves
    double sliver_angle_deg = 5.0;  ///< (0,30): cleanup works on triangles below this angle
    double tiny_edge_rel = 0.02;    ///< (0,0.5): and on edges shorter than this fraction of the
                                    ///< surface's median edge length
    /// >= 0: after the intersection, a piece of a horizon between a curve and its own open
    /// edges that lies within this distance of the curve (an extension or overshoot beyond a
    /// fault) is removed; 0 = off
    double trim = 0.0;
    /// Stratigraphic order and rules, youngest first: "NAME[:rule],..." with rule conformable
    /// (default), erode or onlap (JSON: also a list of such strings or {"name", "rule"}
    /// objects); empty = from the input (TSurf STRATIGRAPHIC_POSITION, else elevation); "files"
    /// = the horizons in the order of the input files; "none" = no rules. Where two horizons
    /// cross, the pieces the rules say end are removed.
    std::string stratigraphy;
    /// >= 0: a region whose mean thickness (2 volume / area of its sides) is below this is
    /// merged into the neighbour it shares the most horizon area with; 0 = off
    double min_region_thickness = 0.0;
    /// >= 0: so is a region of less volume than this [model units^3]; 0 = from
    /// min_region_volume_rel
    double min_region_volume = 0.0;
    /// >= 0: without min_region_volume, this fraction of the domain's volume (the lenses
    /// where horizons touch, not a layer); 0 = off
    double min_region_volume_rel = 1e-6;
    /// >= 0: a piece of a layer (the horizons touch and pinch it into pieces) thinner than this
    /// fraction of the layer's largest piece is merged likewise (a lens); 0 = off
    double min_piece_thickness_rel = 0.1;
    /// Surface kinds: "KIND:NAME,...;KIND:NAME" (kind fault or horizon; JSON: also an object
    /// {"NAME": "fault"}), before what the files and the names say
    std::string kind;
    /// Region names by automatic name or id ("between_h1_and_h2" or "3" -> "reservoir"); JSON
    /// key "region_names".
    std::map<std::string, std::string> region_names;
};

void validate(const IntersectParams& params);
const std::vector<ParamField<IntersectParams>>& intersect_fields();
nlohmann::ordered_json to_json(const IntersectParams& p);
/// \throws InvalidInput for an unknown key or a wrong type.
void intersect_from_json(IntersectParams& p, const nlohmann::json& j);
/// The structured spellings of `stratigraphy` (a list of "NAME[:rule]" or {"name", "rule"}) and
/// `kind` (an object {"NAME": "fault"}) in a config object, made into their strings.
/// \throws InvalidInput for a malformed entry.
void normalize_intersect_json(nlohmann::json& j);

/// The domain of interest.
struct Domain {
    enum class Kind { none, box, polygon } kind = Kind::none;
    Vec3 lo{0, 0, 0}, hi{0, 0, 0};               ///< the box; for a polygon its bounding box
    std::vector<std::array<double, 2>> polygon;  ///< counter-clockwise seen from +z, not closed
};

/// The domain named by the parameters (reads the polygon file). \throws InvalidInput for a
/// malformed box, an unreadable polygon file, a polygon that is not simple (the crossing edges
/// are named) or an empty extrusion.
Domain make_domain(const IntersectParams& params);

/// Reads a polygon file (x y [z] per line; '#' comments; a line "999 999 999" ends it).
std::vector<std::array<double, 2>> read_polygon(const std::string& path);

/// The bounding faces of a domain, triangulated at `spacing`, normals pointing into the domain
/// (surfaces "domain_xmin" .. "domain_zmax" for a box; "domain_walls", "domain_zmin",
/// "domain_zmax" for a polygon), as a model of their own (not yet intersected).
Model bounding_surfaces(const Domain& domain, double spacing);

// --- stratigraphic rules and sliver regions ------------------------------------------------

/// What a horizon does where a younger and an older one cross.
enum class StratRule {
    conformable,  ///< they should not cross; where they do, the younger ends on the older
    erode,        ///< it truncates the older horizons it crosses (their pieces above it go)
    onlap,        ///< it ends where it meets an older one (its pieces below that one go)
};
std::string_view to_string(StratRule r);

struct StratUnit {
    std::string name;
    StratRule rule = StratRule::conformable;
};
/// "NAME[:rule],..." (youngest first; rule conformable, erode or onlap). 	hrows InvalidInput.
std::vector<StratUnit> parse_stratigraphy(const std::string& text);

struct StratigraphyReport {
    std::string source;  ///< "given", "files", "STRATIGRAPHIC_POSITION", "elevation", "none"
    std::vector<StratUnit> order;  ///< youngest first
    struct Cut {
        std::string surface, by;  ///< `surface` lost a piece on the wrong side of `by`
        StratRule rule = StratRule::conformable;
        std::size_t triangles = 0;
        double area = 0.0;
        Vec3 at{0, 0, 0};
    };
    std::vector<Cut> cuts;
    std::vector<std::string> warnings;
};
/// On a model whose patches are current (after identify_regions): where a younger and an older
/// horizon share a curve, the pieces the younger one's rule says end are removed (the patches
/// of the cut horizon lying on the wrong side of the other, by vertical rays, exactly). `spec`:
/// "NAME[:rule],..." youngest first; empty = every horizon's TSurf STRATIGRAPHIC_POSITION (its
/// last number is its age) or else elevation (higher is younger), all conformable; "files" =
/// the model's order, all conformable; "none" = off. Garbage-collects the model when it cuts;
/// regions are then to be identified again. 	hrows InvalidInput for a name that is not a horizon
/// of the model or a malformed spec.
StratigraphyReport apply_stratigraphy(Model& model, const std::string& spec);

/// Volume enclosed by a region's patch sides, the area of those sides, and the mean thickness
/// 2 V / A (a layer's two faces against its volume), per region in `model.regions` order.
struct RegionMeasure {
    int id = 0;
    std::string name;
    bool universe = false;
    double volume = 0.0, area = 0.0, mean_thickness = 0.0;
};
std::vector<RegionMeasure> measure_regions(const Model& model);

struct MergeReport {
    struct Merged {
        std::string region, into;  ///< names before the merge
        double volume = 0.0, mean_thickness = 0.0;
        std::size_t triangles = 0;  ///< of the horizon pieces between them, removed
    };
    std::vector<Merged> merged;
    std::vector<std::string> warnings;
};
/// Merges every region thinner (mean thickness) than `min_thickness`, smaller than
/// `min_volume`, or, when a layer comes in pieces (regions of one unit), a piece thinner than
/// `min_piece_thickness_rel` times its largest piece (a lens where the horizons touch; any of
/// them 0 = off) into the neighbour it shares the most horizon area with, by removing the
/// horizon pieces between them, the smallest first; regions identified again after each merge.
MergeReport merge_sliver_regions(Model& model,
                                 double min_thickness,
                                 double min_volume,
                                 double min_piece_thickness_rel,
                                 const std::map<std::string, std::string>& names,
                                 const std::vector<std::string>& order);

/// What intersect() found and did.
struct IntersectReport {
    std::size_t input_surfaces = 0, input_triangles = 0;
    std::size_t output_triangles = 0;
    std::size_t pairs_overlapping = 0, pairs_intersecting = 0;
    double snap_tolerance = 0.0;        ///< used [model units]
    std::size_t snapped_vertices = 0;   ///< vertices made common to two surfaces by snapping
    std::size_t covered_triangles = 0;  ///< dropped: lying exactly on an earlier surface
    /// Surfaces whose own crossings were resolved (repair_self_intersections), and the pieces
    /// free of self-intersections they were corefined as.
    std::size_t repaired_surfaces = 0, repaired_pieces = 0;
    std::size_t removed_outside = 0;  ///< triangles outside the domain, removed
    std::size_t curves = 0;           ///< curves of the link layer (between branch points)
    std::size_t curve_edges = 0;      ///< shared edges
    std::size_t non_manifold_edges = 0;
    std::size_t open_edges = 0;  ///< edges with one face left in the domain (fault tips)
    std::size_t self_intersecting_pairs = 0;  ///< of the result (exact; 0 expected)
    std::size_t micro_collapses = 0;  ///< edges shorter than 1% of the snap tolerance collapsed
    std::size_t collapses = 0, flips = 0;  ///< cleanup
    double min_angle_deg = 0.0;            ///< smallest triangle angle of the result
    std::size_t trimmed_patches = 0, trimmed_triangles = 0;  ///< by `trim`
    std::vector<std::string> trimmed;                        ///< the first few, where
    StratigraphyReport stratigraphy;                         ///< the order used and the pieces cut
    MergeReport merged;                                      ///< sliver regions merged
    std::vector<RegionMeasure> region_measures;              ///< of the result, by region
    std::vector<std::string> insertion_order;
    std::vector<std::string> dropped_surfaces;  ///< wholly outside the domain (allow_outside)
    std::vector<std::string> warnings;
    double seconds_corefine = 0.0, seconds_regions = 0.0, seconds_total = 0.0;
};
nlohmann::ordered_json to_json(const IntersectReport& r, const Model& model);

using IntersectProgress = std::function<void(const std::string&)>;

/// Intersects the surfaces of `model` with each other and with the domain's bounding faces,
/// removes what lies outside the domain, and rebuilds the model's patches and regions (the
/// input's patches and regions are replaced). Surfaces of kind `boundary` in the input bound
/// the domain too (normals into it). \throws InvalidInput naming the surface (and triangle) for
/// a degenerate triangle, a self-intersecting surface (unless repair_self_intersections), a
/// surface wholly outside the domain (unless allow_outside) or nothing inside it.
IntersectReport intersect(Model& model,
                          const IntersectParams& params,
                          const IntersectProgress& progress = {});

/// What trim_overshoots removed.
struct TrimReport {
    std::size_t patches = 0, triangles = 0;
    std::vector<std::string> examples;
};
/// Removes the patches of horizons (not faults, not the domain's faces) that have open edges
/// and lie wholly within `distance` of the curves bounding them (sec. 3.4: the portion between
/// the intersection curve and the extended open edges). Garbage-collects the model; the
/// patches and regions are then to be identified again.
TrimReport trim_overshoots(Model& model, double distance);

/// Region identification alone, on a conforming model (every crossing already a shared curve):
/// recomputes the patches (connected pieces of each surface between shared edges) and the
/// regions (connected volumes between patch sides; id 0 is the universe). Names regions after
/// the horizons above and below them, "between_<upper>_and_<lower>" (or `names`): with a
/// stratigraphic `order` (youngest first) the oldest horizon above and the youngest below (of
/// those facing the region over at least 1% of the largest area), else the largest.
void identify_regions(Model& model,
                      const std::map<std::string, std::string>& names = {},
                      const std::vector<std::string>& order = {});

}  // namespace geomesh
