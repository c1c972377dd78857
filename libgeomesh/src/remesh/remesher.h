#pragma once
// Internal to the surface remesher (remesh.h; paper sec. 4 and Algorithm 3): the reference
// geometry and the Remesher. Its operators live one per file: split.cpp, collapse.cpp,
// flip.cpp (swaps), smooth.cpp (moves), guard.cpp (the Hausdorff guard), crossings.cpp (the
// exact intersection checks); remesher.cpp runs them, remesh.cpp is the public entry. No CGAL
// header here: reference.cpp holds the AABB trees.
//
// The working model is changed only through topology_ops (so linked nodes and shared curves
// change in every surface at once). A copy of the input is the reference geometry: new and
// moved nodes are projected back onto it, interior nodes onto their surface's triangles, curve
// nodes onto the reference polyline of their own curve. The reference's nodes, face centroids
// and points along its long edges are also the samples of the Hausdorff guard (keeps_close),
// which every operation that changes the geometry must pass.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "geomesh/core/geometry.h"
#include "geomesh/core/model.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/remesh.h"
#include "geomesh/sizing.h"

namespace geomesh::remesh_detail {

constexpr double kHi = std::numbers::sqrt2;        // split above
constexpr double kLo = 1.0 / std::numbers::sqrt2;  // collapse below
constexpr std::uint8_t kFeature = kEdgeRidge | kEdgeCurve | kEdgeBoundary;
constexpr unsigned kMaxValence = 16;  // of a node made by a collapse
// A collapse may leave edges up to this long (normalised); the next split pass halves them
// where the guard allows it, so that collapse and split together move a node where a collapse
// alone would be refused.
constexpr double kCollapseLong = 2.0;
// Smallest angle a move made for the edge lengths may leave (see spring_move).
constexpr double kGoodAngle = 35.0;
// Smallest angle a collapse may create where its neighbourhood had none as small.
constexpr double kPoorAngle = 10.0;
// A split may leave a face whose smallest angle is below kPoorAngle only when that is at
// least this share of the smallest angle of the face it replaces. Halving the longest edge
// of a face seldom costs much of its smallest angle (a cap and a needle keep theirs; at worst
// it is halved, and then the split waits for the collapses and swaps); halving a
// shorter edge of a poor face, when its longest edge could not be split, halves the face's
// height over the longest edge, and again at every split after it: without this the split
// pass drives a node onto that edge in some fifty splits and leaves faces of 1e-14 deg.
constexpr double kSplitKeepsAngle = 0.75;

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double l2 = ab.sqrnorm();
    const double t = l2 > 0.0 ? std::clamp(OpenMesh::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    return a + t * ab;
}

inline double min_angle_deg(const Vec3& a, const Vec3& b, const Vec3& c) {
    // The smallest angle is opposite the shortest edge: one atan2.
    const Vec3 ab = b - a, bc = c - b, ca = a - c;
    const double lab = ab.sqrnorm(), lbc = bc.sqrnorm(), lca = ca.sqrnorm();
    Vec3 u, v;
    if (lab <= lbc && lab <= lca) {
        u = a - c, v = b - c;
    } else if (lbc <= lca) {
        u = b - a, v = c - a;
    } else {
        u = c - b, v = a - b;
    }
    return std::atan2(OpenMesh::cross(u, v).norm(), OpenMesh::dot(u, v)) * 180.0 / std::numbers::pi;
}

inline Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
    Vec3 n = OpenMesh::cross(b - a, c - a);
    const double l = n.norm();
    return l > 0.0 ? n / l : n;
}

// The input geometry, kept for projection and the Hausdorff distance.
class Reference {
public:
    // `step(s, p)`: the largest gap between samples of surface s near p (infinite: nodes and
    // centroids only).
    Reference(const Model& m,
              const std::map<std::uint64_t, int>& curve_of_pair,
              const std::function<double(int, const Vec3&)>& step);
    ~Reference();
    Reference(const Reference&) = delete;
    Reference& operator=(const Reference&) = delete;

    Vec3 onto_surface(int s, const Vec3& p) const;

    // Whether p is within `tol` of surface s of the input.
    bool near_surface(int s, const Vec3& p, double tol) const {
        if (tri_corners_[static_cast<std::size_t>(s)].empty()) return true;
        const double tol2 = tol * tol;
        bool near = false;
        for_triangles(s, p, tol, [&](const std::array<Vec3, 3>& t, const Box3& b) {
            near = box_distance2(b, p) <= tol2 &&
                   (closest_on_triangle(p, t[0], t[1], t[2]).point - p).sqrnorm() <= tol2;
            return near;
        });
        return near;
    }

    // The distance from p to surface s of the input when it is below r, else r (0 for a
    // surface without triangles).
    double distance_below(int s, const Vec3& p, double r) const {
        if (tri_corners_[static_cast<std::size_t>(s)].empty()) return 0.0;
        double best2 = r * r;
        for_triangles(s, p, r, [&](const std::array<Vec3, 3>& t, const Box3& b) {
            if (box_distance2(b, p) > best2) return false;  // farther than the nearest
            best2 = std::min(best2, (closest_on_triangle(p, t[0], t[1], t[2]).point - p).sqrnorm());
            return best2 == 0.0;
        });
        return std::sqrt(best2);
    }

    // Calls f(corners) for the input triangles of surface s whose box may overlap `box`.
    template <class F>
    void for_triangles_in(int s, const Box3& box, F f) const {
        const auto& corners = tri_corners_[static_cast<std::size_t>(s)];
        tri_tree_[static_cast<std::size_t>(s)].visit_slots(box, [&](std::uint32_t slot) {
            f(corners[slot]);
            return false;
        });
    }

    // Closest point on the reference polyline of curve `curve`; `p` itself when none is near.
    Vec3 onto_curve(int curve, const Vec3& p, double radius) const;

    std::size_t sample_count() const { return samples_.size(); }

    // The input's triangles of surface s (in the search tree's order).
    const std::vector<std::array<Vec3, 3>>& triangles(int s) const {
        return tri_corners_[static_cast<std::size_t>(s)];
    }

    // Calls f(id, point) for the samples of surface `s` (its input nodes, face centroids and
    // points along long edges) inside `box`, in a fixed order.
    template <class F>
    void for_samples(int s, const Box3& box, F f) const {
        const std::uint32_t first = first_sample_[static_cast<std::size_t>(s)];
        sample_tree_[static_cast<std::size_t>(s)].visit_slots(box, [&](std::uint32_t slot) {
            const std::uint32_t id = first + slot;
            if (box.contains(samples_[id].at)) f(id, samples_[id].at);
            return false;
        });
    }

private:
    // Calls f(corners, closest_point_box) for the input triangles of surface s whose box may be
    // within r of p, until f returns true.
    template <class F>
    void for_triangles(int s, const Vec3& p, double r, F f) const {
        const auto& corners = tri_corners_[static_cast<std::size_t>(s)];
        const auto& boxes = tri_boxes_[static_cast<std::size_t>(s)];
        Box3 box;
        box.extend(p);
        box.inflate(r);
        tri_tree_[static_cast<std::size_t>(s)].visit_slots(
            box, [&](std::uint32_t slot) { return f(corners[slot], boxes[slot]); });
    }

    struct Seg {
        Vec3 a, b;
        int curve;
    };
    struct Sample {
        Vec3 at;
        std::size_t surface;
    };
    // Search trees over each surface's samples and triangles; both put in the trees' order
    // (a search reads them in sequence).
    void index_samples();
    std::vector<std::vector<std::array<Vec3, 3>>> tri_corners_;  // per surface
    std::vector<std::vector<Box3>> tri_boxes_;  // closest_point_box() of each, the same order
    std::vector<Sample> samples_;
    std::vector<std::uint32_t> first_sample_;      // per surface: its samples from there on
    std::vector<BoxTree> sample_tree_, tri_tree_;  // per surface
    struct Trees;                                  // reference.cpp: CGAL's AABB trees
    std::unique_ptr<Trees> cgal_;                  // per surface
    std::vector<Seg> segs_;
    double seg_cell_ = 1.0;
    std::unique_ptr<BoxIndex> seg_index_;
};

// Chains every feature edge of the model (by node pair) into curves between corners and sets
// `e:curve` on every surface; corners get kVertexCorner in every surface holding them.
std::map<std::uint64_t, int> assign_curves(Model& m, std::size_t* n_curves);

// A face around an edge (u, v): its surface, whether it runs u -> v, and its third corner.
struct FanFace {
    int surface;
    bool forward;
    Vec3 c;
    int patch = -1;
};

// Whether the faces of `after` around the edge (pu, pv) stand, by their surfaces and
// orientations, in the cyclic order in which those of `before` stand around (qu, qv) (the same
// edge, or the one it came from): sorted about the edge with exact orientation predicates. True
// when the fans differ in size or the order before is not decided (two faces in one
// half-plane); false when the order after is not decided.
bool fan_order_kept(std::vector<FanFace> before,
                    const Vec3& qu,
                    const Vec3& qv,
                    std::vector<FanFace> after,
                    const Vec3& pu,
                    const Vec3& pv);

// A wedge between two faces around an edge of several surfaces (or patches) whose sides facing
// it name two regions: the model's regions disagree with its geometry there.
struct SideConflict {
    std::array<std::pair<int, bool>, 2> sides;  // (patch, front), the smaller first
    std::array<int, 2> surfaces;                // of the two patches, in that order
    Vec3 at;                                    // the edge's midpoint
};
// Every such wedge of `m` (none when it has no regions), the faces around each shared edge
// sorted with exact orientation predicates (as identify_regions joins the sides).
std::vector<SideConflict> side_conflicts(const Model& m);

// Remeshes a model in place (run(): Algorithm 3's refinement loop, then its optimisation loop),
// every change checked by the guard and the crossing checks before it is made.
class Remesher {
public:
    /// `crossing` holds the pairs of surfaces (s <= t; s == t for a surface crossing itself)
    /// that intersect in the input.
    Remesher(Model& m,
             const RemeshParams& p,
             RemeshReport& rep,
             const ProgressFn& progress,
             std::set<std::pair<int, int>> crossing)
        : m_(m),
          p_(p),
          rep_(rep),
          progress_(progress),
          field_(p.sizing, m),
          cos_normal_(std::cos(p.max_normal_change_deg * std::numbers::pi / 180.0)),
          input_crossing_(std::move(crossing)) {}

    void run();

private:
    // -- helpers ---------------------------------------------------------------------------
    // Whether surfaces s and t (s == t: a surface and itself) intersect in the input.
    bool crossed_in_input(int s, int t) const {
        return input_crossing_.count({std::min(s, t), std::max(s, t)}) != 0;
    }

    // Counts a refusal by intersects(), by operator and by what the new faces would meet.
    void refused_by_intersection(const char* op);

    // Whether a change may be made: the Hausdorff guard (keeps_close, with tolerance `tol` and
    // displacement bound `delta`), then the exact crossing check (intersects), for the new faces
    // (corners, node ids, surfaces) replacing the old ones whose keys are `replaced` (sorted).
    // On a refusal nothing stays staged; `op` names the change in the report.
    bool change_allowed(const char* op,
                        const std::vector<std::array<Vec3, 3>>& old_tris,
                        const std::vector<std::array<int, 3>>& old_nodes,
                        const std::vector<int>& old_surface,
                        const std::vector<std::array<Vec3, 3>>& new_tris,
                        const std::vector<std::array<int, 3>>& new_nodes,
                        const std::vector<int>& new_surface,
                        const std::vector<std::uint64_t>& replaced,
                        double tol,
                        double delta = std::numeric_limits<double>::infinity(),
                        const std::vector<std::pair<int, int>>& stand_in = {});

    // Corners and node ids of face f of surface s.
    std::array<Vec3, 3> corners(int s, FaceHandle f, std::array<int, 3>* nodes = nullptr);

    // Diagnosis (RemeshParams::check_every_operation): the faces around the nodes an operation
    // changed are tested exactly against every face near them. An operation after which one of
    // them meets another face beyond their shared nodes, where the input had no crossing
    // between those surfaces, is counted by operator and kind, the first few with the place.
    void audit(const char* op, std::initializer_list<int> changed);

    Surface& S(int s) { return m_.surfaces[static_cast<std::size_t>(s)]; }
    int node(int s, VertexHandle v) { return S(s).mesh.property(S(s).prop.node, v); }
    std::uint8_t vflags(int s, VertexHandle v) {
        return S(s).mesh.property(S(s).prop.vertex_flags, v);
    }
    bool is_corner(int s, VertexHandle v) { return vflags(s, v) & (kVertexCorner | kVertexLocked); }
    bool is_feature_vertex(int s, VertexHandle v);
    int curve(int s, EdgeHandle e) { return S(s).mesh.property(S(s).prop.curve, e); }
    bool is_feature_edge(int s, EdgeHandle e);

    template <class F>
    void for_each_edge(F f) {
        for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
            for (auto e : S(static_cast<int>(si)).mesh.edges())
                f(static_cast<int>(si), EdgeHandle(e));
        }
    }

    double spacing(int s, VertexHandle v) { return S(s).mesh.property(S(s).prop.spacing, v); }

    double nlen(int s, EdgeHandle e);

    void refresh_spacing();

    void rebuild_index();

    // Boxes in the search tree are inflated, so that the small moves of smoothing rarely
    // need an update; queries filter with the exact boxes.
    void store(int s, FaceHandle f);
    void refresh(int s, FaceHandle f);
    void touch_node(int nd);

    void next_iteration();

    // Where the split point of edge `e` goes: onto the reference curve of a feature edge, else
    // onto the reference surface.
    Vec3 project_split(int s, EdgeHandle e, const Vec3& p, double radius);

    // -- split -----------------------------------------------------------------------------
    void split_pass();

    // A test of a new face (surface, corners) against the face it replaces (corners).
    using ShapeCheck =
        std::function<bool(int, const std::array<Vec3, 3>&, const std::array<Vec3, 3>&)>;
    // Whether splitting edge `e` of surface `s` at p keeps the input's nodes close (the faces
    // at the edge in every surface that holds it become two each) and makes no intersection;
    // the guard's tolerance at least `tol_floor` (certify_pass: what is already there), and
    // every new face passing `shape` when given (before the guard).
    bool split_allowed(
        int s, EdgeHandle e, const Vec3& p, double tol_floor = 0.0, const ShapeCheck& shape = {});

    // -- collapse --------------------------------------------------------------------------
    struct Candidate {
        HalfedgeHandle h;  // from-node disappears
        Vec3 pos;
    };

    // Faces around the nodes `a` and `b` (all surfaces), each once.
    std::vector<std::pair<int, FaceHandle>> faces_around(int a, int b);

    // Quality after merging nodes a, b at pos: the smallest angle of the surviving faces, or
    // -1 when the result is invalid (flipped or degenerate face, edge too long, a new triangle
    // below kPoorAngle, a sample of the input left too far, intersection). The faces that
    // disappear count for the neighbourhood's worst angle before.
    double evaluate_collapse(
        int a, int b, const Vec3& pos, double h_target, bool with_intersections);

    // Whether the new triangles `tris` (node ids `nodes`, surfaces `surface`), which replace the
    // faces `replaced` (sorted keys; their corners `old_tris`, node ids `old_nodes`), would
    // meet one another or any other face of the model anywhere but in the nodes they share:
    // exact predicates (triangles_meet), for faces of other surfaces and of the same one alike,
    // faces sharing a node or an edge with the changed fan included. A new triangle that is
    // exactly degenerate counts as meeting (nothing could be decided about it).
    // Surfaces that crossed each other (or themselves) in the input, as raw faults before
    // gm-intersect do, may go on crossing: a face of such a surface that the old neighbourhood
    // already crossed in the queried box does not count, the crossing only moves with the
    // nodes. Where surfaces did not cross in the input (above all a conforming model), nothing
    // is excused.
    bool intersects(const std::vector<std::array<Vec3, 3>>& tris,
                    const std::vector<std::array<int, 3>>& nodes,
                    const std::vector<int>& surface,
                    const std::vector<std::array<Vec3, 3>>& old_tris,
                    const std::vector<std::array<int, 3>>& old_nodes,
                    const std::vector<std::uint64_t>& replaced);

    // Whether the change keeps the cyclic order of the faces (by surface and orientation)
    // around every edge of its new faces that more than two faces hold (a curve where surfaces
    // meet). Two surfaces meeting at such an edge cross there when their faces alternate around
    // it; a face turned past another face of the edge meets it in no point but the edge, so
    // intersects() cannot see it, yet the volumes between them change sides (a thin lens between
    // two horizons that touch at its rim turns inside out, and its regions with it). The edge
    // before is the same node pair or, through `stand_in` (new node id, old node id), the one a
    // split halves or a collapse merges. Exact orientation predicates.
    bool keeps_fans(const std::vector<std::array<Vec3, 3>>& old_tris,
                    const std::vector<std::array<int, 3>>& old_nodes,
                    const std::vector<int>& old_surface,
                    const std::vector<std::array<Vec3, 3>>& new_tris,
                    const std::vector<std::array<int, 3>>& new_nodes,
                    const std::vector<int>& new_surface,
                    const std::vector<std::uint64_t>& replaced,
                    const std::vector<std::pair<int, int>>& stand_in);

    // Whether the corners of `b` not in `shared_mask` (bit k: corner k is a node of `a`) all
    // lie strictly on one side of the plane of `a` (exact): then `b` meets that plane, and so
    // `a`, only in the shared nodes (two triangles sharing an edge: they are not coplanar).
    static bool off_plane(const PlaneSide& a, const std::array<Vec3, 3>& b, unsigned shared_mask);

    static bool meet(const std::array<Vec3, 3>& t,
                     const std::array<int, 3>& tn,
                     const std::array<Vec3, 3>& o,
                     const std::array<int, 3>& on);

    // Whether two non-degenerate triangles meet beyond the nodes they share (exact), given their
    // planes. Most pairs are settled by the plane test (the corners of one that it does not
    // share lie strictly on one side of the other's plane) or a floating-point separation test.
    static bool meet(const std::array<Vec3, 3>& t,
                     const std::array<int, 3>& tn,
                     const PlaneSide& tp,
                     const std::array<Vec3, 3>& o,
                     const std::array<int, 3>& on,
                     const PlaneSide& op);

    // The Hausdorff guard: every sample of the input (its nodes, face centroids and points
    // along long edges) stays close to the remeshed surface of its own surface, and the new
    // faces stay close to the input (their centroids and new edges: new_edges_keep_close). An
    // operation replaces the faces `replaced` (corners `old_tris`, of surfaces `old_surface`) by
    // `new_tris` (of `new_surface`); `tol` is its local tolerance. Invariant: every sample is
    // within tol_max_ (the largest tolerance so far) of the mesh; it holds from the start (the
    // samples are on the input). A sample the old faces kept within tol_max_ may end no farther
    // than max(tol, its distance before); others are held by faces that do not change. With uniform
    // spacing the result's Hausdorff distance at the samples is therefore at most the tolerance.
    //
    // Each sample keeps an upper bound of its distance to the mesh (bound_). `delta` bounds how
    // far the operation moves any point of the old faces onto the new ones (a move: the node's
    // displacement; infinite when unknown); a sample whose bound stays within tol after adding
    // it needs no distance computation. The new bounds are staged and kept by commit_bounds()
    // once the operation is done.
    bool keeps_close(const std::vector<std::array<Vec3, 3>>& old_tris,
                     const std::vector<int>& old_surface,
                     const std::vector<std::array<Vec3, 3>>& new_tris,
                     const std::vector<int>& new_surface,
                     const std::vector<std::uint64_t>& replaced,
                     double tol,
                     double delta = std::numeric_limits<double>::infinity());

    // The new edges of an operation's new faces stay close to the input: every point of an
    // edge on the surface's border (held by one new face; the input may be missing beyond it,
    // as over a notch of a jagged border), proven by walking it (the distance is 1-Lipschitz);
    // an inner new edge at its quarter points. An edge of an old face is not new: it was checked
    // when made.
    bool new_edges_keep_close(const std::vector<std::array<Vec3, 3>>& old_tris,
                              const std::vector<int>& old_surface,
                              const std::vector<std::array<Vec3, 3>>& new_tris,
                              const std::vector<int>& new_surface,
                              double tol);

    // Keeps the distance bounds of the samples checked by the last keeps_close() that passed:
    // call once its operation is done.
    void commit_bounds();

    double deviation_tolerance(double h) const { return p_.max_deviation_rel * h; }

    bool try_collapse(int s, EdgeHandle e);

    void collapse_pass();

    // -- the certified deviation (certify.cpp) ---------------------------------------------
    // A point of a face beyond the tolerance from the input, or a point of the input beyond it
    // from the result, and the node that would mend it.
    struct Beyond {
        int surface;
        FaceHandle face;              // of the result
        std::array<Vec3, 3> corners;  // of `face` when found
        Vec3 at;                      // on `face`: the far point, or the closest to `target`
        Vec3 target;                  // on the input: where the new node goes
        double distance;              // the largest found
        double bound;                 // no point farther (FarPoint::bound)
        bool unsettled;               // neither proven nor found beyond (points_beyond)
        bool from_input;              // the far point is the input's (`target`)
    };
    // Every face of the result and every triangle of the input not proven within the tolerance
    // of the other (both surfaces of the same name), surface by surface; with `dirty` (boxes
    // per surface of the faces changed since the last call) only those faces and the input's
    // triangles within the tolerance of them.
    std::vector<Beyond> find_beyond(const std::vector<std::vector<Box3>>* dirty);

    // Splits b's face (or its edge near b.at) at b.target, if the guard and the crossing check
    // allow it and no face turns beyond the limit: the new node's id, or -1.
    int repair_beyond(const Beyond& b);
    // Whether a repair's new face t (replacing face `old`) is not degenerate, not turned over,
    // and within 75 deg of the orientation of the input nearest to it (or no farther from it
    // than `old`).
    bool turn_ok(int s, const std::array<Vec3, 3>& t, const std::array<Vec3, 3>& old);
    // Repairs rounds of find_beyond() until nothing is found or a round repairs nothing.
    void certify_pass();
    // The rounds of certify_pass; the nodes its repairs made or moved go into `mended`.
    void certify_rounds(std::vector<int>& mended);

    // After the proof: the nodes the repairs made or moved, and their neighbours, smoothed and
    // their edges swapped where that improves the angles around them, each change kept only
    // when it is proven to keep every point within the tolerance, both ways (proven_change).
    void relax_mends(const std::vector<int>& mended);
    bool relax_node(int nd);
    bool relax_flip(int s, EdgeHandle e);
    // The swap of edge e of surface s: the corners (a, b on the edge; c, d across), the faces
    // before (o0, o1) and after (t0, t1), the keys of the faces it replaces, the mean spacing.
    struct FlipQuad {
        VertexHandle a, b, c, d;
        std::array<Vec3, 3> o0, o1, t0, t1;
        std::vector<std::uint64_t> replaced;
        double h = 0.0;
    };
    FlipQuad flip_quad(int s, EdgeHandle e);
    // change_allowed for that swap, with deviation tolerance `tol`.
    bool flip_allowed(int s, const FlipQuad& f, double tol);
    bool relax_collapse(int nd);  // its shortest edge below the band that can be collapsed
    // Whether the faces `new_tris` of surface s (tolerances `new_tol`), replacing `old_tris`
    // (keys `replaced`), are proven within their tolerance of the input, and the input near
    // the old faces within its tolerance of the result with the change made.
    bool proven_change(int s,
                       const std::vector<std::array<Vec3, 3>>& old_tris,
                       const std::vector<std::array<Vec3, 3>>& new_tris,
                       const std::vector<double>& new_tol,
                       const std::vector<std::uint64_t>& replaced);
    // proven_change for a change of faces on several surfaces, surface by surface (the new
    // faces' tolerances from their nodes' spacing).
    bool proven_fan(const std::vector<std::array<Vec3, 3>>& old_tris,
                    const std::vector<int>& old_surface,
                    const std::vector<std::array<Vec3, 3>>& new_tris,
                    const std::vector<std::array<int, 3>>& new_nodes,
                    const std::vector<int>& new_surface,
                    const std::vector<std::uint64_t>& replaced);
    bool prove_changes_ = false;     // collapses must pass proven_fan (relax_mends)
    std::vector<Vec3> left_places_;  // certify_pass's places left beyond, not to be relaxed over
    double relax_bound_ = 0.0;       // the largest bound proven by relax_mends' changes
    std::vector<double> input_tol_max_;  // per surface: the largest tolerance of its input

    // -- flips -----------------------------------------------------------------------------
    int valence_target(int s, VertexHandle v);

    void flip_pass(bool valence);

    // -- smoothing -------------------------------------------------------------------------
    void smooth_pass();

    // The area-weighted centroid of the faces around node v of surface s, in their mean
    // tangent plane at v: false when they have no area.
    bool tangent_centroid(int s, VertexHandle v, Vec3& target);

    // The smallest angle of each face around node nd, on every surface it belongs to, with the
    // node at q; ascending, each at most kGoodAngle (angles above it are all good).
    void angles_around(int nd, const Vec3& q, std::vector<double>& out);

    // Whether the angles `a` are better than `b` (both from angles_around, the same faces): the
    // first that differs by more than 0.1 deg is larger.
    static bool better_angles(const std::vector<double>& a, const std::vector<double>& b);

    // A curve node next to a poor triangle. Where two curves run closer than the spacing (the
    // cut-offs of a horizon on both sides of a fault of small throw), the strip between them is
    // one row of triangles whose angles depend on where the nodes of one curve stand against
    // those of the other: nodes face to face make a ladder of right triangles of angle
    // atan(width / length), staggered ones isosceles triangles of twice that tangent. The
    // midpoint of a node's curve neighbours ignores this, and no single move raises a ladder's
    // smallest angle (the triangles of the neighbours keep it). So the node is tried at points
    // along its curve between its neighbours (their curve edges kept within the band's range)
    // and moved to the one whose angles around it are best, the poorest first, then the next
    // (so a ladder can turn into staggered nodes node by node), when that passes move_improves.
    bool curve_angle_move(int nd, int c, const Vec3& p, const Vec3& a, const Vec3& b, Vec3& q);

    // A node with an edge out of the band [kLo, kHi]: springs whose rest length is the spacing
    // pull it toward the position where its edges have that length. The move is kept when it
    // brings edges into the band without making a triangle poor (see move_improves).
    bool spring_move(int s, VertexHandle v, Vec3& q);

    // How many edges of node v of surface s would be out of the band with v at `at`.
    int edges_out_of_band(int s, VertexHandle v, const Vec3& at);

    // What a move must improve: the smallest angle around the node (it may not get worse), or
    // the edge lengths (fewer edges of the node out of the band; nodes of one surface only; the
    // smallest angle may then drop to kGoodAngle), or either.
    enum class Accept { angle, lengths, angle_or_lengths };

    // The move of node `nd` to q is accepted when no face turns by more than the limit, it
    // improves what `accept` asks, and it passes the Hausdorff guard and the intersection check.
    bool move_improves(int nd, const Vec3& q, Accept accept = Accept::angle);

    // The faces around node `nd` on every surface holding it, as they are (old_tris) and with
    // the node at q (new_tris), their nodes and surfaces (the same before and after), and their
    // keys, sorted: what change_allowed() takes for a move.
    struct MovedStar {
        std::vector<std::array<Vec3, 3>> old_tris, new_tris;
        std::vector<std::array<int, 3>> nodes;
        std::vector<int> surfaces;
        std::vector<std::uint64_t> replaced;
    };
    MovedStar moved_star(int nd, const Vec3& q);

    Model& m_;
    const RemeshParams& p_;
    RemeshReport& rep_;
    const ProgressFn& progress_;
    SizingField field_;
    double cos_normal_;
    std::unique_ptr<Reference> ref_;
    std::unique_ptr<BoxIndex> index_;
    std::vector<std::unique_ptr<TriangleGrid>> input_grids_;  // per surface, for certify_pass
    double repair_angle_ = 15.0;  // certify_pass's floor of the new faces' angles this round
    double slack_ = 0.0;
    double tol_max_ = 0.0;       // largest deviation tolerance used so far
    std::vector<double> bound_;  // per input sample: upper bound of its distance to the mesh
    std::vector<std::pair<std::uint32_t, double>> staged_;  // bounds of the pending operation
    struct NewEdge {
        Vec3 a, b;
        int surface, faces;
    };
    std::vector<NewEdge> edge_scratch_;  // new_edges_keep_close's, kept to save allocations
    std::vector<double> angles_now_, angles_best_, angles_cand_;  // curve_angle_move's
    std::size_t changes_at_last_rebuild_ = ~std::size_t(0);
    std::set<std::pair<int, int>> input_crossing_;  // surface pairs that cross in the input
    std::string refusal_kind_;  // what the last refused operation's new faces would meet
    std::vector<std::pair<std::uint64_t, Box3>> candidates_;  // intersects()' query
    // evaluate_collapse's fan before and after: corners, node ids and surfaces of the new and
    // the old faces.
    std::tuple<std::vector<std::array<Vec3, 3>>,
               std::vector<std::array<Vec3, 3>>,
               std::vector<std::array<int, 3>>,
               std::vector<std::array<int, 3>>,
               std::vector<int>,
               std::vector<int>>
        fan_;
};

}  // namespace geomesh::remesh_detail
