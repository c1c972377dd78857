#pragma once
/// \file remesh.h
/// Surface remeshing (paper sec. 4, Algorithm 3) on non-manifold multi-surface models: edge
/// split, collapse, swap and tangential smoothing driven by the normalised edge length against
/// a sizing field (sizing.h). Boundaries, ridges, corners and every curve shared by several
/// surfaces are preserved and remeshed once for all the surfaces that hold them (the link
/// layer), so a conforming model stays conforming.

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "geomesh/core/model.h"
#include "geomesh/params.h"
#include "geomesh/sizing.h"

namespace geomesh {

struct RemeshParams {
    SizingParams sizing;             ///< the requested spacing (sec. 4.1)
    double ridge_angle_deg = 60.0;   ///< (0,180): dihedral turn beyond which an edge is a ridge
    double corner_angle_deg = 60.0;  ///< (0,180): turn of a curve beyond which a node is a corner
    int iterations = 0;              ///< refinement/coarsening loops; 0 = from the initial
                                     ///< lengths as in Algorithm 3 (capped at 30)
    int smooth_iterations = 10;      ///< final loops of smoothing, split/collapse and swaps
    double relaxation = 0.5;         ///< (0,1]: fraction of the way to the smoothed position
    double max_normal_change_deg = 30.0;  ///< (0,90]: largest turn of a face normal that a
                                          ///< collapse, swap or move may cause
    bool check_intersections = true;      ///< refuse every split, collapse, swap and move
                                          ///< that would make faces meet beyond their shared
                                          ///< nodes (triangle search tree, exact predicates)
    double max_deviation_rel = 0.05;      ///< >= 0: the Hausdorff guard. No collapse, swap,
                                          ///< move or split may leave a node or face
                                          ///< centroid of the input farther than this fraction
                                          ///< of the spacing from the result, nor a new face
                                          ///< centroid from the input; with `certify`, every
                                          ///< point, proven at the end; 0 = off
    bool certify = true;                  ///< with the guard: the last pass proves the
                                          ///< deviation at every point, both ways, and mends
                                          ///< where it is beyond (RemeshReport::deviation_*);
                                          ///< false: the guard's samples only (faster)
    bool relax_mends = true;              ///< with `certify`: the nodes the mends made or
                                          ///< moved, and their neighbours, then smoothed,
                                          ///< swapped and collapsed where that improves
                                          ///< them and is proven too; false: as mended
    int threads = 0;                      ///< >= 0: threads of the last pass, which proves
                                          ///< the deviation at every point (0: one per
                                          ///< core); the result does not depend on it
    bool check_every_operation = false;   ///< diagnosis: after every operation, test the
                                          ///< changed faces exactly against every face near
                                          ///< them and count the operations that made a
                                          ///< crossing, by operator (slow; off by default)
};
void validate(const RemeshParams& params);

/// JSON/CLI keys of RemeshParams (the sizing keys included).
const std::vector<ParamField<RemeshParams>>& remesh_fields();
nlohmann::ordered_json to_json(const RemeshParams& p);
/// \throws InvalidInput for an unknown key or a wrong type.
void remesh_from_json(RemeshParams& p, const nlohmann::json& j);

struct RemeshReport {
    std::size_t input_triangles = 0, output_triangles = 0;
    int iterations = 0;
    std::size_t splits = 0, collapses = 0, flips = 0, moves = 0;
    std::size_t refused_collapses = 0;  ///< by topology, geometry or intersection checks
    std::size_t refused_by_intersection = 0;
    /// The same by operator: "split" (a projected split point), "collapse", "flip", "move".
    std::map<std::string, std::size_t> refused_by_intersection_by_operator;
    /// The same by what the new faces would have met: one another ("new faces of two
    /// surfaces": the fans of a shared node), or a face of the same or another surface, apart
    /// or sharing a node or an edge with them.
    std::map<std::string, std::size_t> refused_by_intersection_by_kind;
    /// Split points refused (the projected one and the mid-point each count) because a new
    /// face would be poorer than 10 deg and than 3/4 of the smallest angle of the face it
    /// replaces (a shorter edge of a poor face)
    std::size_t refused_splits_by_angle = 0;
    std::size_t refused_by_deviation = 0;  ///< Hausdorff-guard checks refused (a collapse is
                                           ///< checked once per candidate position)
    std::size_t feature_edges = 0, corners = 0, curves = 0;
    std::size_t below_15_at_features = 0;  ///< triangles under 15 deg with a feature node
    std::size_t below_15_interior = 0;     ///< triangles under 15 deg away from features
    /// A triangle of the result below 10 degrees and why it stays. Its reason is
    /// - "close_curves": its nodes lie on two curves `width` apart, one of its edges on one of
    ///   them: a triangle between them whose curve edge is in the band ([1/sqrt2, sqrt2] of the
    ///   spacing) cannot have all its angles above atan(2 width / (spacing / sqrt2)), and that is
    ///   below 10 deg (forced while the curve edges stay in the band);
    /// - "short_curve": its shortest edge is a whole curve between two corners, `width` long,
    ///   and an angle opposite it with both other edges in the band is at most
    ///   2 asin(width / (2 spacing / sqrt2)), below 10 deg (forced in the same sense);
    /// - "sharp_corner": its smallest angle is at a corner between two of its edges that lie on
    ///   curves (or borders): it alone fills the sector between two curves meeting there at
    ///   that angle, which no mesh of those curves can widen (`best_angle_deg`);
    /// - "not_forced": none of these checks shows it forced.
    struct PoorTriangle {
        std::string surface;
        Vec3 at{0.0, 0.0, 0.0};  ///< centroid
        double min_angle_deg = 0.0;
        std::string reason;
        double width = 0.0;           ///< [model units] see the reasons
        double best_angle_deg = 0.0;  ///< the bound of the reason's check (0 for "not_forced")
    };
    /// Triangles below 10 deg by reason, and the first few of them (the smallest angles first).
    std::map<std::string, std::size_t> below_10_by_reason;
    std::vector<PoorTriangle> below_10_examples;
    double max_spacing_ratio = 1.0;  ///< largest spacing ratio between neighbours (gradation)
    /// The thickness control (SizingParams::thickness; zero when off): the input points where
    /// it measured the thickness, those where it lowered the spacing, the smallest spacing it
    /// set [model units] and where ("SURFACE facing OTHER at (x, y, z)"), and its seconds.
    std::size_t thickness_samples = 0, thickness_limited = 0;
    double thickness_min_spacing = 0.0, thickness_seconds = 0.0;
    std::string thickness_thinnest;
    double hausdorff = 0.0;  ///< [model units] symmetric, sampled at nodes and centroids
    /// The last pass (with the guard on): every point of the result and of the input proven
    /// within the tolerance of the other (1% more: the bound of a point just within it may not
    /// settle), surface by surface (branch and bound, as hausdorff_sample's `upper`); where a
    /// point beyond it was found, a node put onto the input there (or an edge swapped).
    bool deviation_certified = false;
    std::size_t deviation_repairs = 0;  ///< splits, swaps and corner moves made by that pass
    std::size_t deviation_moves = 0;    ///< of those, corners moved onto the input (no new node)
    std::size_t deviation_relax_moves = 0;      ///< then, moves of those nodes and their neighbours
    std::size_t deviation_relax_flips = 0;      ///< and swaps of their edges, each proven
    std::size_t deviation_relax_collapses = 0;  ///< and collapses of their short edges
    std::size_t deviation_left = 0;             ///< places still not proven within the tolerance
    double deviation_left_max = 0.0;  ///< the largest distance found at those [model units]
    /// [model units] no point of the result is farther from the input, nor of the input from
    /// the result (certified, surface by surface, the places left included)
    double deviation_bound = 0.0;
    std::vector<std::string> deviation_left_examples;  ///< the first few, with surface and place
    /// Intersecting triangle pairs of the input and of the result, counted exactly on the whole
    /// model (quality.h, count_self_intersections).
    std::size_t input_self_intersecting_pairs = 0, self_intersecting_pairs = 0;
    /// Pairs of the result whose two surfaces (or one surface, for a pair within it) did not
    /// intersect in the input: crossings the remesher made. The operators are checked so that
    /// this stays 0; the tool refuses a result where it is not.
    std::size_t new_crossing_pairs = 0;
    std::vector<std::string> new_crossing_examples;  ///< the first few, with surfaces and place
    /// Wedges around the result's shared edges whose two faces name two regions on the sides
    /// facing them, between patch sides that no such wedge of the input joined: the regions
    /// no longer agree with the geometry (a lens turned inside out, say). The operators keep
    /// the faces' order around shared edges so that this stays 0; the tool refuses a result
    /// where it is not.
    std::size_t new_side_conflicts = 0;
    std::vector<std::string> new_side_conflict_examples;  ///< the first few, with patches and place
    /// With check_every_operation: operations after which a changed face met another face,
    /// by operator and kind ("flip", "move: other surface, 1 shared node", ...).
    std::map<std::string, std::size_t> crossings_after_operation;
    std::vector<std::string> first_crossings;  ///< the first few of those, with the place
    double seconds_setup = 0.0, seconds_refine = 0.0, seconds_optimise = 0.0, seconds_total = 0.0;
    double seconds_certify = 0.0;  ///< the last pass (part of seconds_optimise)
    std::vector<std::string> warnings;
};

/// The report as JSON (gm-remesh's "remesh" object), from one table of keys and fields (a key
/// is the field's name, or says more: below_15_deg_at_features for below_15_at_features; the
/// object "timings" holds the four seconds_*).
nlohmann::ordered_json to_json(const RemeshReport& r);

/// Called with a line of progress after each iteration.
using ProgressFn = std::function<void(const std::string&)>;

/// Remeshes every surface of `model` in place. \throws InvalidInput for bad parameters.
RemeshReport remesh(Model& model, const RemeshParams& params, const ProgressFn& progress = {});

/// Where the largest deviation between two models is: the sample point (a node or a face
/// centroid), the surface it belongs to, and which model it is on.
struct HausdorffSample {
    double distance = 0.0;  ///< the largest distance found, at `at` (a lower bound)
    Vec3 at{0.0, 0.0, 0.0};
    std::string surface;
    bool from_first = true;  ///< the point is on the first model (else on the second)
    /// No point of either model is farther than this from the other (a certified upper bound;
    /// infinite when only sampled). Refinement aims at distance * (1 + rel_tol).
    double upper = std::numeric_limits<double>::infinity();
};
/// Largest distance between the two models' surfaces, both ways, with its place: sampled at the
/// nodes and face centroids of each (density 0), or also over every face and edge on a grid of
/// step median edge / density and then, with rel_tol > 0, faces refined (branch and bound)
/// until the distance is bounded within rel_tol of what was found (`upper`).
HausdorffSample hausdorff_sample(const Model& a,
                                 const Model& b,
                                 int density = 0,
                                 double rel_tol = 0.0);
/// Largest distance between the two models' surfaces, sampled at the nodes and face centroids
/// of each, both ways [model units].
double hausdorff_distance(const Model& a, const Model& b);
/// The same per surface of `a`, against the surface of `b` with the same name (distance -1
/// when `b` has none).
std::vector<HausdorffSample> hausdorff_by_surface(const Model& a,
                                                  const Model& b,
                                                  int density = 0,
                                                  double rel_tol = 0.0);

/// A point of a triangle farther from a surface than a tolerance (points_beyond).
struct FarPoint {
    std::uint32_t triangle = 0;  ///< its index in `from`
    Vec3 at{0.0, 0.0, 0.0};      ///< the farthest point found beyond the tolerance, or (unsettled)
                                 ///< the centre of the piece of largest bound left
    double distance = 0.0;       ///< the largest distance found on the triangle
    double bound = 0.0;          ///< no point of the triangle is farther (within the slack of
                                 ///< `distance` unless the budget ran out)
    bool unsettled = false;      ///< `budget` pieces neither proved it nor found a point beyond
};
class TriangleGrid;
/// The triangles of `from` not proven within their tolerance `tol[i]` (times 1 + `slack`) of the
/// triangles of `to`: each is refined (branch and bound, the bounds of hausdorff_sample) until
/// every piece is bounded within tol[i] (1 + slack), or a point farther than tol[i] is found (then
/// on until the farthest is found within the slack), or `budget` pieces were looked at (for a
/// triangle of area A, up to 8 A / tol[i]^2 pieces, at most 16 budget). A triangle left out is
/// proven: no point of it is farther than tol[i] (1 + slack) from `to`. `upper`, when
/// given, is raised to the largest bound of the pieces settled and of those left when a triangle is
/// unsettled (a triangle with a point beyond its tolerance has its own bound, FarPoint::bound).
/// With `to` empty every triangle is returned, unsettled, its distance and bound infinite.
std::vector<FarPoint> points_beyond(const std::vector<std::array<Vec3, 3>>& from,
                                    const std::vector<double>& tol,
                                    const TriangleGrid& to,
                                    std::size_t budget,
                                    double slack = 0.0,
                                    double* upper = nullptr);

}  // namespace geomesh
