#pragma once
/// \file tet_optimise.h
/// Quality optimisation of a tetrahedral mesh (sliver removal) after the volume engine, in the
/// manner of MMG's and TetGen's optimisers: topological flips (2-3 across faces, edge removal
/// n-to-(2n-4) around interior edges, of which 3-2 is the case n = 3, with the best
/// triangulation of the edge's ring [Shewchuk 2002, "Two discrete optimization algorithms for
/// the topological improvement of tetrahedral meshes"]) and smoothing of the free interior points
/// (non-smooth steepest ascent of the smallest dihedral angle of the point's tetrahedra
/// [Freitag & Ollivier-Gooch 1997] and damped Laplacian moves). Bad tets that these leave, e.g.
/// slivers of four surface points, get an interior edge split at a new free point placed by the
/// same smoothing (as MMG's and TetGen's Steiner points); a bad tet none of whose edges can be
/// split (all on fixed faces, e.g. in a corner of three surface faces) gets its free face split
/// instead, the new point smoothed through it. The surface is kept exactly.

#include <array>
#include <vector>

#include "geomesh/core/volume.h"
#include "geomesh/params.h"

namespace geomesh {

struct TetOptimiseParams {
    double target_dihedral_deg = 30.0;  ///< tets with a smaller minimum dihedral angle are worked
                                        ///< on [deg], (0, 90]
    int passes = 6;                     ///< sweeps of flips + smoothing, >= 0
    bool flips = true;                  ///< 2-3, 3-2 and edge removal n-to-2n-4 flips
    bool smoothing = true;              ///< move free (interior Steiner) points
    int max_edge_ring = 7;  ///< edge removal considers edges with at most this many tets, 3..10
                            ///< (3: 3-2 flips only); the best ring triangulation costs O(n^3)
    double min_gain_deg = 1e-3;  ///< an operation must raise the smallest minimum dihedral angle
                                 ///< of the tets it changes by more than this [deg], >= 0; keeps
                                 ///< the process finite and away from round-off
    bool insertion = true;  ///< when flips and smoothing are done, split an interior edge of each
                            ///< remaining bad tet at a new free point (appended to vm.points,
                            ///< then placed by smoothing), and sweep again; fixes slivers whose
                            ///< four corners are fixed
    bool cavities = true;   ///< with insertion, last: each tet still below 15 deg (on a needle of
                            ///< the surface, say) tries a new free point with its own cavity (the
                            ///< tets of its region around the point whose circumspheres hold
                            ///< it, as a Delaunay insertion), at points around each of its
                            ///< edges; run twice, the second time after a first round that may
                            ///< lower the worst changed tet by 3 deg, and the better result kept
    bool sizing = true;     ///< with a target spacing: split interior edges longer than sqrt(2)
                            ///< of it, collapse free points along edges shorter than 1/sqrt(2)
                            ///< of it, flip away short edges between fixed points, move free
                            ///< points towards the target lengths; then remove slivers, and adapt
                            ///< again without going below the sliver target
    int size_passes = 12;   ///< rounds of size operations per adaptation at most, >= 0
    double size_floor_deg = 15.0;  ///< a split or collapse may lower the smallest minimum
                                   ///< dihedral angle of the tets it changes, but not below
                                   ///< min(their worst before, this) [deg], [0, 60]
    int threads = 0;  ///< threads, each optimising one region at a time (no operation crosses
                      ///< from one region into another); 0: one per core. The result is the
                      ///< same for any number.
};
/// \throws InvalidInput when a field is out of its range.
void validate(const TetOptimiseParams& params);
const std::vector<ParamField<TetOptimiseParams>>& tet_optimise_fields();
nlohmann::ordered_json to_json(const TetOptimiseParams& p);

/// flips_other counts the edge removals of n >= 4 tets (4-4, 5-6, ...); moves counts accepted
/// point moves (a point may move several times); insertions counts the edge splits (new points).
/// splits, collapses and removals count the size adaptation's edge splits, point removals and
/// edge removal flips of short edges.
struct TetOptimiseReport {
    std::size_t flips_23 = 0, flips_32 = 0, flips_other = 0, moves = 0, insertions = 0;
    std::size_t cavity_insertions = 0;  ///< new points of the cavity stage (also in insertions)
    std::size_t splits = 0, collapses = 0, removals = 0;
    /// Share of the mesh's edges within [1/sqrt(2), sqrt(2)] of the target spacing (mean of
    /// the two ends) before and after; -1 without a target.
    double in_band_before = -1.0, in_band_after = -1.0;
    double min_dihedral_before = 0.0, min_dihedral_after = 0.0;  ///< [deg]
    std::size_t below_target_before = 0, below_target_after = 0;
};

/// Improves the tetrahedra of `vm` in place without touching the surface:
/// - points with index < `vm.surface_points` never move (they are surface nodes), and neither do
///   points listed in `fixed_points`;
/// - every triangle in `fixed_faces` (node index triples, any order) stays a face of the mesh;
///   no flip may remove or cross it, and no edge of a fixed face may disappear;
/// - a flip only combines tets of the same `tet_region`; regions keep their volume exactly;
/// - every tet stays positively oriented (exact predicate `geomesh::orientation(a,b,c,d) > 0`
///   from "geomesh/core/predicates.h"; it returns +1 when d lies on the side the normal
///   (b-a)x(c-a) points to);
/// - an operation is accepted only when it increases the smallest minimum dihedral angle among the
///   tets it changes (strictly, by a small margin), so the worst tet never gets worse;
/// - deterministic: same input -> same output (no unordered iteration order influencing results,
///   no randomness without a fixed seed).
/// Tets may be added/removed (flips change the count); `tet_region` stays parallel to `tets`,
/// and the tets come region by region (ascending ids) in the result.
/// Insertion appends free points to `vm.points` (indices >= all existing ones; existing points
/// keep their indices); it splits only edges inside one region that are no edges of fixed faces
/// and not on the boundary.
/// Points whose move could change the surface or a region's volume stay put as well: the
/// vertices of fixed faces, of boundary faces (faces of one tet) and of tets of two regions.
/// With `target_spacing` (one value > 0 per point) and `params.sizing`, edges are adapted to it
/// as well (MMG's operators, restricted as above): interior edges longer than sqrt(2) of the
/// target are split at their midpoint, free points along edges shorter than 1/sqrt(2) of it are
/// removed by collapsing them onto the edge's other end (only when no new edge gets longer than
/// 1.6 times the target), short edges between fixed points go by edge removal, and free points
/// move towards where their edges have the target length; each change is kept only when its
/// worst new tet is not below min(the worst tet it replaces, size_floor_deg). Slivers are then
/// removed, and a second adaptation keeps the floor at max(size_floor_deg,
/// target_dihedral_deg). Only points
/// above every surface point, fixed point and point of a fixed face can be removed: they leave
/// `vm.points` and the later points move down, so every point a caller names keeps its index.
/// `target_spacing` follows `vm.points` (a new point gets the mean of its edge's ends).
/// The regions in `plain_regions` get flips and smoothing only (no insertion, no cavities, no
/// size adaptation): those next to near-degenerate surface triangles, say, where new points do
/// not end well.
/// \pre `vm.tets` is a conforming, positively oriented tet mesh (each face shared by at most two
///      tets), `vm.tet_region.size() == vm.tets.size()`, every fixed face is a face of a tet.
/// Quality is the minimum dihedral angle (as tet_min_dihedral_deg() in quality.h). Run time is
/// about linear in the number of tets (vertex and face adjacency, a worst-first queue per pass).
/// \throws InvalidInput when a precondition does not hold (the message names the tet or face;
///         `vm` is unchanged), InvariantViolation when the result fails the final consistency
///         check (a bug; `vm` is then unspecified).
TetOptimiseReport optimise_tets(VolumeMesh& vm,
                                const std::vector<std::array<int, 3>>& fixed_faces,
                                const TetOptimiseParams& params = {},
                                const std::vector<int>& fixed_points = {},
                                std::vector<double>* target_spacing = nullptr,
                                const std::vector<int>& plain_regions = {});

}  // namespace geomesh
