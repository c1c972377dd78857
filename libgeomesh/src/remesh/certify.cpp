// The last pass: the deviation certified at every point, both ways (issue 17, part 2).
//
// The guard (guard.cpp) checks each change at the input's samples, the new faces' centroids and
// along their new edges; between those points a face may still pass farther from the input
// than the tolerance (over a fold of the input, inside a face), and a point of the input between
// its samples farther from the result (on a long input edge). So once the remeshing is done,
// every face of the result and every triangle of the input is proven within the tolerance (1%
// more) by branch and bound (points_beyond: the distance is 1-Lipschitz, and convex to any one
// triangle), or a point beyond it is found. There a node is put on the input: a point of the
// input beyond the tolerance becomes a node itself; for a point of the result, the input's
// point closest to it. Within a quarter of the spacing of a corner of the face (an interior
// node of its surface), that corner moves there, where a split would leave an edge that short
// (the Claudius horizons at 100 m: 18 places left instead of 29, the shortest edge 5.5 m instead
// of 2.3; CFM at 1000 m: the same 9 places, 98.15% of the edges in band instead of 98.01).
// Else the node splits the face, or the face's edge when the point lies near one (on a curve or
// border edge the node goes onto that curve; failing the point itself, a point nearer the middle of
// the edge), or that edge is swapped. Each change passes the exact crossing check and the guard,
// whose tolerance there is the distance found (the change may not leave the place's samples farther
// than it is), and makes no face below 15 deg (10 deg once the first rounds have done what they
// can) unless the face it replaces was. Then the faces the changes made, and the input near them,
// are looked at again, until nothing is beyond the tolerance, a round changes nothing, or three
// rounds leave as many places; what is left is reported (RemeshReport::deviation_*).
// Then the mends' nodes and their neighbours are relaxed (relax_mends): smoothed, their edges
// swapped and their short edges collapsed where that betters the angles or lengths, each change
// proven like the pass itself (proven_change), so the proof still holds (CFM at 1000 m: 98.6%
// of the edges and 99.2% of the angles in band instead of 98.15% and 98.3%).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <numbers>
#include <system_error>
#include <thread>

#include "geomesh/core/geometry.h"
#include "geomesh/core/topology_ops.h"
#include "remesh/remesher.h"

namespace geomesh::remesh_detail {

namespace {

// Pieces one triangle may be cut into before it counts as unsettled.
constexpr std::size_t kPieceBudget = 65536;
constexpr int kRounds = 16;
// Rounds without fewer places beyond, after which the pass stops (repairs there only move them).
constexpr int kStalled = 3;
// A point closer than this (barycentric) to an edge of its face splits that edge instead of the
// face: a face split there would make a needle.
constexpr double kNearEdge = 0.2;
// A target closer than this (of the spacing) to a corner of its face moves that corner onto
// it, where a split would leave an edge that short.
constexpr double kMoveCorner = 0.25;
// A piece counts as proven within the tolerance when its bound is below this much more (the
// bound of a point found just within the tolerance would otherwise never settle).
constexpr double kSlack = 0.01;
// How far a face made by a repair may lie from the input's orientation near it (more than the
// operators' limit: the node goes onto the input where the result cuts across a fold or a
// curved border, and the face it splits may itself lie across the input).
const double kRepairCosNormal = std::cos(75.0 * std::numbers::pi / 180.0);
// The smallest angle a repair's new face may have, unless the face it replaces had a smaller
// one: 15 deg in the first rounds, then (for the places those could not mend) 10 deg.
constexpr double kRepairAngle = 15.0, kRepairAngleLast = 10.0;
constexpr int kRoundsAt15 = 4;  // at most

bool degenerate(const std::array<Vec3, 3>& t) {
    return !(OpenMesh::cross(t[1] - t[0], t[2] - t[0]).sqrnorm() > 0.0);
}

// Barycentric coordinates of x (a point of triangle t, or near it) in t.
std::array<double, 3> barycentric(const std::array<Vec3, 3>& t, const Vec3& x) {
    const Vec3 n = OpenMesh::cross(t[1] - t[0], t[2] - t[0]);
    const double a = n.sqrnorm();
    if (!(a > 0.0)) return {1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0};
    const double u = OpenMesh::dot(OpenMesh::cross(t[2] - t[1], x - t[1]), n) / a;
    const double v = OpenMesh::dot(OpenMesh::cross(t[0] - t[2], x - t[2]), n) / a;
    return {u, v, 1.0 - u - v};
}

}  // namespace

std::vector<Remesher::Beyond> Remesher::find_beyond(const std::vector<std::vector<Box3>>* dirty) {
    const std::size_t n = m_.surfaces.size();
    if (input_grids_.size() != n) {
        input_grids_.clear();
        for (std::size_t si = 0; si < n; ++si) {
            std::vector<std::array<Vec3, 3>> tris;
            for (const auto& t : ref_->triangles(static_cast<int>(si))) {
                if (!degenerate(t)) tris.push_back(t);
            }
            input_grids_.push_back(std::make_unique<TriangleGrid>(std::move(tris)));
        }
    }
    // What each surface checks: its faces (with their tolerance) against its input, and its
    // input's triangles against its faces.
    struct Work {
        std::vector<std::array<Vec3, 3>> tris, live, in;
        std::vector<FaceHandle> faces, live_faces;
        std::vector<double> tol, in_tol;
        std::unique_ptr<TriangleGrid> result;
    };
    std::vector<Work> work(n);
    for (std::size_t si = 0; si < n; ++si) {
        const int s = static_cast<int>(si);
        const TriMesh& mesh = S(s).mesh;
        // A surface with no triangles on one side cannot be near the other: its triangles
        // come back unsettled (points_beyond with nothing to be near), never proven.
        if (mesh.n_faces() == 0 && ref_->triangles(s).empty()) continue;
        // After the first round only what the repairs changed is looked at again: the faces
        // they made, and the input's triangles whose distance they may have changed (within the
        // tolerance of those faces). Other proofs still hold: the input does not change, and
        // the faces near those triangles did not.
        const std::vector<Box3>* boxes = dirty ? &(*dirty)[si] : nullptr;
        if (boxes && boxes->empty()) continue;
        const BoxTree changed = boxes ? BoxTree(*boxes) : BoxTree();
        auto near_change = [&](const std::array<Vec3, 3>& t, double r) {
            if (!boxes) return true;
            Box3 b;
            for (const Vec3& q : t) b.extend(q);
            b.inflate(r);
            return changed.visit(b, [&](std::uint32_t i) { return (*boxes)[i].overlaps(b); });
        };
        Work& w = work[si];
        for (auto f : mesh.faces()) {
            if (mesh.status(f).deleted()) continue;
            double h = 0.0;
            for (auto v : mesh.fv_range(f)) h = std::max(h, spacing(s, v));
            const std::array<Vec3, 3> t = corners(s, f);
            if (!degenerate(t)) w.live.push_back(t), w.live_faces.push_back(f);
            if (!near_change(t, 0.0)) continue;
            w.tris.push_back(t);
            w.faces.push_back(f);
            w.tol.push_back(deviation_tolerance(h));
        }
        w.result = std::make_unique<TriangleGrid>(w.live);
        if (input_tol_max_.size() != n) input_tol_max_.assign(n, 0.0);
        for (const auto& t : ref_->triangles(s)) {
            const double r = deviation_tolerance(field_.at(s, (t[0] + t[1] + t[2]) / 3.0, 0.0));
            input_tol_max_[si] = std::max(input_tol_max_[si], r);
            if (!near_change(t, r * (1.0 + kSlack))) continue;
            w.in.push_back(t);
            w.in_tol.push_back(r);
        }
    }
    // Pieces of that work on as many threads as asked, each into its own list, put together
    // in order: the result does not depend on the number of threads.
    struct Task {
        std::size_t surface;
        bool from_input;
        std::size_t begin, end;
        std::vector<FarPoint> far;
        double upper = 0.0;
        std::exception_ptr error;
    };
    constexpr std::size_t kChunk = 2048;
    std::vector<Task> tasks;
    for (std::size_t si = 0; si < n; ++si) {
        for (bool from_input : {false, true}) {
            const std::size_t size = from_input ? work[si].in.size() : work[si].tris.size();
            for (std::size_t b = 0; b < size; b += kChunk) {
                tasks.push_back({si, from_input, b, std::min(size, b + kChunk), {}, 0.0, {}});
            }
        }
    }
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
        for (std::size_t k; (k = next.fetch_add(1)) < tasks.size();) {
            Task& t = tasks[k];
            try {
                const Work& w = work[t.surface];
                const auto& from = t.from_input ? w.in : w.tris;
                const auto& tol = t.from_input ? w.in_tol : w.tol;
                const TriangleGrid& to = t.from_input ? *w.result : *input_grids_[t.surface];
                const auto b = static_cast<std::ptrdiff_t>(t.begin),
                           e = static_cast<std::ptrdiff_t>(t.end);
                t.far = points_beyond({from.begin() + b, from.begin() + e},
                                      {tol.begin() + b, tol.begin() + e}, to, kPieceBudget, kSlack,
                                      &t.upper);
            } catch (...) {
                t.error = std::current_exception();
            }
        }
    };
    std::size_t threads = p_.threads > 0
                              ? static_cast<std::size_t>(p_.threads)
                              : std::max<std::size_t>(1, std::thread::hardware_concurrency());
    threads = std::min(threads, tasks.size());
    std::vector<std::thread> pool;
    for (std::size_t i = 1; i < threads; ++i) {
        try {
            pool.emplace_back(worker);
        } catch (...) {
            break;  // no more threads to be had: fewer do the same work
        }
    }
    worker();
    for (std::thread& t : pool) t.join();
    std::vector<Beyond> out;
    for (const Task& t : tasks) {
        if (t.error) std::rethrow_exception(t.error);
        rep_.deviation_bound = std::max(rep_.deviation_bound, t.upper);
        const Work& w = work[t.surface];
        const int s = static_cast<int>(t.surface);
        for (const FarPoint& p : t.far) {
            const std::size_t i = t.begin + p.triangle;
            if (!t.from_input) {
                // The result's point beyond the input: the input's point nearest to it goes in.
                out.push_back({s, w.faces[i], w.tris[i], p.at, ref_->onto_surface(s, p.at),
                               p.distance, p.bound, p.unsettled, false});
            } else {
                // The input's point beyond the result: it goes in, splitting the nearest face.
                if (w.live.empty()) {  // nothing to split (unsettled: not mended)
                    out.push_back(
                        {s, FaceHandle(), {}, p.at, p.at, p.distance, p.bound, true, true});
                    continue;
                }
                const TriangleGrid::Hit h = w.result->closest(p.at);
                out.push_back({s, w.live_faces[h.triangle], w.live[h.triangle], h.point, p.at,
                               p.distance, p.bound, p.unsettled, true});
            }
        }
    }
    return out;
}

int Remesher::repair_beyond(const Beyond& b) {
    TriMesh& mesh = S(b.surface).mesh;
    if (mesh.status(b.face).deleted() || corners(b.surface, b.face) != b.corners) {
        return -1;  // an earlier repair of this round changed the face
    }
    const int s = b.surface;
    std::array<VertexHandle, 3> v;
    {
        int k = 0;
        for (auto w : mesh.fv_range(b.face)) v[static_cast<std::size_t>(k++)] = w;
    }
    // Splits edge e at the first of these points that every check passes: the target (on its
    // curve for a curve or border edge), then, toward it, a point of the middle of the edge
    // projected onto the input, then the projected midpoint. Near an end of the edge the target
    // would make a small face turn steeply; a split nearer the middle still halves the faces
    // that deviate, and the next round looks again.
    const ShapeCheck shape_ok = [this](int sf, const std::array<Vec3, 3>& t,
                                       const std::array<Vec3, 3>& old) {
        return turn_ok(sf, t, old);
    };
    auto split_toward = [&](EdgeHandle e) -> int {
        auto hh = mesh.halfedge_handle(e, 0);
        const Vec3 pa = mesh.point(mesh.from_vertex_handle(hh)),
                   pb = mesh.point(mesh.to_vertex_handle(hh));
        const Vec3 ab = pb - pa;
        const double len = ab.norm();
        const int c = curve(s, e);
        const double t0 = OpenMesh::dot(b.target - pa, ab) / std::max(ab.sqrnorm(), 1e-300);
        std::array<Vec3, 3> tries;
        tries[0] = c > 0 ? ref_->onto_curve(c, b.target, len) : b.target;
        tries[1] = project_split(s, e, pa + std::clamp(t0, 0.3, 0.7) * ab, 0.5 * len);
        tries[2] = project_split(s, e, pa + 0.5 * ab, 0.5 * len);
        for (std::size_t i = 0; i < tries.size(); ++i) {
            const Vec3& at = tries[i];
            if (i > 0 && at == tries[i - 1]) continue;
            // Not at (or beyond) an end of the edge: that would make a degenerate face.
            const double t = OpenMesh::dot(at - pa, ab) / std::max(ab.sqrnorm(), 1e-300);
            if (!(t > 0.05 && t < 0.95)) continue;
            staged_.clear();
            if (!split_allowed(s, e, at, b.distance, shape_ok)) continue;
            const int nd = split_edge(m_, s, e, at);
            commit_bounds();
            audit("certify", {nd});
            return nd;
        }
        return -1;
    };
    // The edge swapped, when no split of it passes (the point on an edge between a face lying
    // across the input and its neighbour: a node put on the input would turn the first over).
    auto swap = [&](EdgeHandle e) -> int {
        if (is_feature_edge(s, e) || !can_flip(m_, s, e)) return -1;
        const FlipQuad f = flip_quad(s, e);
        if (!turn_ok(s, f.t0, f.o0) || !turn_ok(s, f.t1, f.o1)) return -1;
        if (!flip_allowed(s, f, std::max(deviation_tolerance(f.h), b.distance))) return -1;
        flip_edge(m_, s, e);
        commit_bounds();
        audit("certify", {node(s, f.c)});
        return node(s, f.c);
    };
    // A corner of the face near the target moved onto it, where a split would leave a short
    // edge: an interior node of its surface (on no curve, linked to no other surface).
    auto move_corner = [&]() -> int {
        std::size_t c = 0;
        for (std::size_t i = 1; i < 3; ++i) {
            if ((b.corners[i] - b.target).sqrnorm() < (b.corners[c] - b.target).sqrnorm()) c = i;
        }
        const VertexHandle x = v[c];
        const double h = spacing(s, x);
        const double moved = (b.corners[c] - b.target).norm();
        const int nd = node(s, x);
        if (!(moved < kMoveCorner * h) || is_corner(s, x) || is_feature_vertex(s, x) ||
            m_.links.is_linked(nd)) {
            return -1;
        }
        const MovedStar star = moved_star(nd, b.target);
        for (std::size_t i = 0; i < star.old_tris.size(); ++i) {
            if (!turn_ok(s, star.new_tris[i], star.old_tris[i])) return -1;
        }
        if (!change_allowed("certify", star.old_tris, star.nodes, star.surfaces, star.new_tris,
                            star.nodes, star.surfaces, star.replaced,
                            std::max(deviation_tolerance(h), b.distance), moved)) {
            return -1;
        }
        move_node(m_, nd, b.target);
        commit_bounds();
        audit("certify", {nd});
        ++rep_.deviation_moves;
        return nd;
    };
    {
        const int nd = move_corner();
        if (nd >= 0) return nd;
    }
    const std::array<double, 3> w = barycentric(b.corners, b.at);
    const auto k = static_cast<std::size_t>(std::min_element(w.begin(), w.end()) - w.begin());
    if (w[k] < kNearEdge) {
        // The edge opposite corner k.
        const VertexHandle p = v[(k + 1) % 3], q = v[(k + 2) % 3];
        HalfedgeHandle he;
        for (auto g : mesh.fh_range(b.face)) {
            if (mesh.from_vertex_handle(g) == p && mesh.to_vertex_handle(g) == q) he = g;
        }
        if (!he.is_valid()) return -1;
        int nd = split_toward(mesh.edge_handle(he));
        if (nd < 0) nd = swap(mesh.edge_handle(he));
        if (nd >= 0) return nd;
    }
    // A face split at the target (a point away from its edges).
    auto split_at_target = [&]() -> int {
        const std::array<Vec3, 3>& o = b.corners;
        std::vector<std::array<Vec3, 3>> old_tris{o}, new_tris;
        std::vector<std::array<int, 3>> old_nodes, new_nodes;
        std::vector<int> old_surface{s}, new_surface(3, s);
        std::array<int, 3> on{};
        for (std::size_t i = 0; i < 3; ++i) on[i] = node(s, v[i]);
        old_nodes.push_back(on);
        constexpr int kNewNode = -1;
        for (std::size_t i = 0; i < 3; ++i) {
            const std::size_t j = (i + 1) % 3;
            const std::array<Vec3, 3> t{o[i], o[j], b.target};
            if (!turn_ok(s, t, o)) return -1;
            new_tris.push_back(t);
            new_nodes.push_back({on[i], on[j], kNewNode});
        }
        double h = 0.0;
        for (auto x : v) h = std::max(h, spacing(s, x));
        const std::vector<std::uint64_t> replaced{face_key(s, b.face)};
        if (!change_allowed("certify", old_tris, old_nodes, old_surface, new_tris, new_nodes,
                            new_surface, replaced, std::max(deviation_tolerance(h), b.distance),
                            (b.target - b.at).norm())) {
            return -1;
        }
        const int nd = split_face(m_, s, b.face, b.target);
        commit_bounds();
        audit("certify", {nd});
        return nd;
    };
    if (!(w[k] < kNearEdge)) {
        const int nd = split_at_target();
        if (nd >= 0) return nd;
    }
    // Else the face's edges, longest first, split toward the target.
    std::vector<std::pair<double, EdgeHandle>> edges;
    for (auto g : mesh.fh_range(b.face)) {
        const double l =
            (mesh.point(mesh.to_vertex_handle(g)) - mesh.point(mesh.from_vertex_handle(g))).norm();
        edges.emplace_back(-l, mesh.edge_handle(g));
    }
    std::sort(edges.begin(), edges.end(),
              [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& [l, e] : edges) {
        const int nd = split_toward(e);
        if (nd >= 0) return nd;
    }
    return -1;
}

bool Remesher::turn_ok(int s, const std::array<Vec3, 3>& t, const std::array<Vec3, 3>& old) {
    if (degenerate(t)) return false;
    // No needle where the old face had none.
    if (min_angle_deg(t[0], t[1], t[2]) <
        std::min(repair_angle_, min_angle_deg(old[0], old[1], old[2]))) {
        return false;
    }
    const Vec3 n = unit_normal(t[0], t[1], t[2]), n_old = unit_normal(old[0], old[1], old[2]);
    if (!(OpenMesh::dot(n, n_old) > 0.0)) return false;  // turned over
    const TriangleGrid& input = *input_grids_[static_cast<std::size_t>(s)];
    if (input.size() == 0) return true;
    auto across = [&](const std::array<Vec3, 3>& f, const Vec3& nf) {  // |cos| to the input
        const auto& o = input.triangle(input.closest((f[0] + f[1] + f[2]) / 3.0).triangle);
        return std::abs(OpenMesh::dot(nf, unit_normal(o[0], o[1], o[2])));
    };
    // Within the limit of the input's orientation, or no farther from it than the old face.
    return across(t, n) >= std::min(kRepairCosNormal, across(old, n_old));
}

void Remesher::certify_pass() {
    if (!(p_.max_deviation_rel > 0.0) || !p_.certify) {  // nothing is proven
        rep_.deviation_bound = std::numeric_limits<double>::infinity();
        return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    struct Timer {  // the pass's seconds, whichever way it ends
        const std::chrono::steady_clock::time_point t0;
        double& out;
        ~Timer() { out = seconds_since(t0); }
    } timer{t0, rep_.seconds_certify};
    std::vector<int> mended;
    certify_rounds(mended);
    relax_mends(mended);
}

void Remesher::certify_rounds(std::vector<int>& mended) {
    std::vector<std::vector<Box3>> dirty;
    std::size_t fewest = std::numeric_limits<std::size_t>::max();
    int stalled = 0;         // rounds since the places beyond last became fewer
    bool low_floor = false;  // repairs at kRepairAngleLast
    for (int round = 0;; ++round) {
        const std::vector<Beyond> beyond = find_beyond(round == 0 ? nullptr : &dirty);
        if (progress_) {
            progress_("certify " + std::to_string(round + 1) + ": " +
                      std::to_string(beyond.size()) + " places beyond the tolerance");
        }
        if (beyond.empty()) {
            rep_.deviation_certified = true;
            return;
        }
        dirty.assign(m_.surfaces.size(), {});
        std::size_t repaired = 0;
        stalled = beyond.size() < fewest ? 0 : stalled + 1;
        fewest = std::min(fewest, beyond.size());
        if (!low_floor && (round >= kRoundsAt15 || stalled >= kStalled)) {
            low_floor = true;  // on to the lower floor for what is left
            stalled = 0;
        }
        repair_angle_ = low_floor ? kRepairAngleLast : kRepairAngle;
        if (round < kRounds && stalled < kStalled) {
            for (const Beyond& b : beyond) {
                // Unsettled, no point beyond found: nothing known to mend (it is reported).
                const int nd = b.unsettled ? -1 : repair_beyond(b);
                if (nd < 0) {
                    // Looked at again next round (with anything a later repair changes there).
                    Box3 box;
                    if (b.face.is_valid()) {
                        for (const Vec3& q : b.corners) box.extend(q);
                    }
                    box.extend(b.target);
                    dirty[static_cast<std::size_t>(b.surface)].push_back(box);
                    continue;
                }
                ++repaired;
                mended.push_back(nd);
                // The faces around the node, as one box: it holds the faces the change
                // replaced too (their corners are the new faces' corners), which no single new
                // face's box may (the old face's centroid, for a face split off its plane).
                // For a corner moved, the old face's corners as well: they hold where it was.
                for (const NodeRef& r : m_.links.occurrences(nd)) {
                    const TriMesh& mesh = S(r.surface).mesh;
                    Box3 around;
                    for (auto f : mesh.vf_range(r.vertex)) {
                        store(r.surface, f);
                        around.extend(face_box(mesh, f));
                    }
                    if (r.surface == b.surface && b.face.is_valid()) {
                        for (const Vec3& q : b.corners) around.extend(q);
                    }
                    dirty[static_cast<std::size_t>(r.surface)].push_back(around);
                }
            }
            rep_.deviation_repairs += repaired;
        }
        if (repaired == 0 && !low_floor) {
            low_floor = true;  // on to the lower floor for what is left
            stalled = 0;
            continue;
        }
        if (repaired == 0) {
            rep_.deviation_left = beyond.size();
            std::vector<Vec3> listed;
            for (const Beyond& b : beyond) {
                rep_.deviation_left_max = std::max(rep_.deviation_left_max, b.distance);
                rep_.deviation_bound = std::max(rep_.deviation_bound, b.bound);
                const Vec3& x = b.from_input ? b.target : b.at;
                left_places_.push_back(x);
                if (b.face.is_valid()) {
                    for (const Vec3& q : b.corners) left_places_.push_back(q);
                }
                if (listed.size() == 5 ||
                    std::find(listed.begin(), listed.end(), x) != listed.end()) {
                    continue;  // the same point from two faces
                }
                listed.push_back(x);
                char where[192];
                std::snprintf(where, sizeof where, "%s at (%.3f, %.3f, %.3f), %.3f from the %s",
                              b.from_input ? "a point of the input" : "a point of the result", x[0],
                              x[1], x[2], b.distance, b.from_input ? "result" : "input");
                std::string text = where;
                if (b.unsettled) text += " (not settled: no bound within the tolerance found)";
                rep_.deviation_left_examples.push_back("surface '" + S(b.surface).name +
                                                       "': " + text);
            }
            return;
        }
    }
}

namespace {

// Triangle t clipped to box b (Sutherland-Hodgman against its six planes), as a fan of
// triangles appended to `out`: the part of t inside b, up to rounding at its planes.
void clip_to_box(const std::array<Vec3, 3>& t,
                 const Box3& b,
                 std::vector<std::array<Vec3, 3>>& out) {
    std::vector<Vec3> poly(t.begin(), t.end()), next;
    for (int axis = 0; axis < 3 && !poly.empty(); ++axis) {
        for (int side = 0; side < 2 && !poly.empty(); ++side) {
            const double lim = side == 0 ? b.lo[axis] : b.hi[axis];
            auto inside = [&](const Vec3& q) {
                return side == 0 ? q[axis] >= lim : q[axis] <= lim;
            };
            next.clear();
            for (std::size_t i = 0; i < poly.size(); ++i) {
                const Vec3& p = poly[i];
                const Vec3& q = poly[(i + 1) % poly.size()];
                const bool pin = inside(p), qin = inside(q);
                if (pin) next.push_back(p);
                if (pin != qin) {
                    const double u = (lim - p[axis]) / (q[axis] - p[axis]);
                    Vec3 x = p + u * (q - p);
                    x[axis] = lim;
                    next.push_back(x);
                }
            }
            poly.swap(next);
        }
    }
    for (std::size_t i = 2; i < poly.size(); ++i) {
        const std::array<Vec3, 3> piece{poly[0], poly[i - 1], poly[i]};
        if (!degenerate(piece)) out.push_back(piece);
    }
}

}  // namespace

bool Remesher::proven_change(int s,
                             const std::vector<std::array<Vec3, 3>>& old_tris,
                             const std::vector<std::array<Vec3, 3>>& new_tris,
                             const std::vector<double>& new_tol,
                             const std::vector<std::uint64_t>& replaced) {
    const TriangleGrid& input = *input_grids_[static_cast<std::size_t>(s)];
    if (input.size() == 0) return false;
    double upper = 0.0;
    // The new faces, against the input.
    if (!points_beyond(new_tris, new_tol, input, kPieceBudget, kSlack, &upper).empty()) {
        return false;
    }
    // The input's points whose distance may have grown: those within the tolerance of the old
    // faces (a point farther from them had its nearest point of the result elsewhere, which is
    // still there). Their parts inside that box, against the faces of the result near it.
    Box3 old_box;
    for (const auto& t : old_tris) {
        for (const Vec3& q : t) old_box.extend(q);
    }
    double tol_max = 0.0;
    for (double t : new_tol) tol_max = std::max(tol_max, t);
    // Every input triangle whose own tolerance box may overlap it (the largest tolerance of
    // the surface's input, from find_beyond's first round).
    Box3 near = old_box;
    near.inflate(input_tol_max_[static_cast<std::size_t>(s)] * (1.0 + kSlack));
    std::vector<std::array<Vec3, 3>> pieces;
    std::vector<double> piece_tol;
    Box3 reach;  // where the pieces' nearest points of the result may be
    ref_->for_triangles_in(s, near, [&](const std::array<Vec3, 3>& t) {
        if (degenerate(t)) return;
        const double r = deviation_tolerance(field_.at(s, (t[0] + t[1] + t[2]) / 3.0, 0.0));
        Box3 in = old_box;
        in.inflate(r * (1.0 + kSlack));
        const std::size_t first = pieces.size();
        clip_to_box(t, in, pieces);
        piece_tol.resize(pieces.size(), r);
        for (std::size_t i = first; i < pieces.size(); ++i) {
            for (const Vec3& q : pieces[i]) reach.extend(q);
        }
        tol_max = std::max(tol_max, r);
    });
    if (!pieces.empty()) {
        reach.inflate(tol_max * (1.0 + kSlack));
        std::vector<std::array<Vec3, 3>> local(new_tris.begin(), new_tris.end());
        const TriMesh& mesh = S(s).mesh;
        for (std::uint64_t id : index_->query(reach)) {
            if (static_cast<int>(id >> 32) != s ||
                std::binary_search(replaced.begin(), replaced.end(), id)) {
                continue;
            }
            const FaceHandle f(static_cast<int>(id & 0xffffffffu));
            if (mesh.status(f).deleted()) continue;
            const std::array<Vec3, 3> t = corners(s, f);
            if (!degenerate(t)) local.push_back(t);
        }
        const TriangleGrid result(std::move(local));
        if (!points_beyond(pieces, piece_tol, result, kPieceBudget, kSlack, &upper).empty()) {
            return false;
        }
    }
    relax_bound_ = std::max(relax_bound_, upper);
    return true;
}

bool Remesher::proven_fan(const std::vector<std::array<Vec3, 3>>& old_tris,
                          const std::vector<int>& old_surface,
                          const std::vector<std::array<Vec3, 3>>& new_tris,
                          const std::vector<std::array<int, 3>>& new_nodes,
                          const std::vector<int>& new_surface,
                          const std::vector<std::uint64_t>& replaced) {
    std::vector<int> surfaces(old_surface.begin(), old_surface.end());
    std::sort(surfaces.begin(), surfaces.end());
    surfaces.erase(std::unique(surfaces.begin(), surfaces.end()), surfaces.end());
    for (int s : surfaces) {
        std::vector<std::array<Vec3, 3>> olds, news;
        std::vector<double> tol;
        for (std::size_t i = 0; i < old_tris.size(); ++i) {
            if (old_surface[i] == s) olds.push_back(old_tris[i]);
        }
        for (std::size_t i = 0; i < new_tris.size(); ++i) {
            if (new_surface[i] != s) continue;
            news.push_back(new_tris[i]);
            double h = 0.0;
            for (int nd : new_nodes[i]) {
                for (const NodeRef& r : m_.links.occurrences(nd)) {
                    if (r.surface == s) h = std::max(h, spacing(s, r.vertex));
                }
            }
            tol.push_back(deviation_tolerance(h));
        }
        if (!proven_change(s, olds, news, tol, replaced)) return false;
    }
    return true;
}

bool Remesher::relax_node(int nd) {
    const auto& refs = m_.links.occurrences(nd);
    if (refs.size() != 1) return false;  // a node of one surface only
    const int s = refs[0].surface;
    const VertexHandle v = refs[0].vertex;
    TriMesh& mesh = S(s).mesh;
    if (is_corner(s, v) || is_feature_vertex(s, v) || mesh.is_boundary(v)) return false;
    const Vec3 p = mesh.point(v);
    const double h = spacing(s, v);
    Vec3 target;
    if (!tangent_centroid(s, v, target) || (target - p).norm() < 0.01 * h) return false;
    const Vec3 q = ref_->onto_surface(s, target);
    if (!((q - p).sqrnorm() > 0.0)) return false;
    std::vector<double>& now = angles_now_;
    std::vector<double>& cand = angles_cand_;
    angles_around(nd, p, now);
    angles_around(nd, q, cand);
    const bool lengths = edges_out_of_band(s, v, q) < edges_out_of_band(s, v, p);
    if (!better_angles(cand, now) &&
        !(lengths && cand.front() >= std::min(now.front(), kGoodAngle) - 1e-9)) {
        return false;
    }
    if (!move_improves(nd, q, Accept::angle_or_lengths)) return false;
    const MovedStar star = moved_star(nd, q);
    std::vector<double> tol;  // as find_beyond's: from the largest spacing at a face's corners
    for (auto f : mesh.vf_range(v)) {  // in moved_star's order
        double hh = 0.0;
        for (auto w : mesh.fv_range(f)) hh = std::max(hh, spacing(s, w));
        tol.push_back(deviation_tolerance(hh));
    }
    if (!proven_change(s, star.old_tris, star.new_tris, tol, star.replaced)) {
        staged_.clear();
        return false;
    }
    move_node(m_, nd, q);
    commit_bounds();
    touch_node(nd);
    audit("certify", {nd});
    return true;
}

Remesher::FlipQuad Remesher::flip_quad(int s, EdgeHandle e) {
    const TriMesh& mesh = S(s).mesh;
    FlipQuad f;
    const HalfedgeHandle h = mesh.halfedge_handle(e, 0), o = mesh.opposite_halfedge_handle(h);
    f.a = mesh.from_vertex_handle(h);
    f.b = mesh.to_vertex_handle(h);
    f.c = mesh.to_vertex_handle(mesh.next_halfedge_handle(h));
    f.d = mesh.to_vertex_handle(mesh.next_halfedge_handle(o));
    const Vec3 pa = mesh.point(f.a), pb = mesh.point(f.b), pc = mesh.point(f.c),
               pd = mesh.point(f.d);
    f.o0 = {pa, pb, pc};
    f.o1 = {pb, pa, pd};
    f.t0 = {pa, pd, pc};
    f.t1 = {pb, pc, pd};
    f.replaced = {face_key(s, mesh.face_handle(h)), face_key(s, mesh.face_handle(o))};
    std::sort(f.replaced.begin(), f.replaced.end());
    f.h = 0.25 * (spacing(s, f.a) + spacing(s, f.b) + spacing(s, f.c) + spacing(s, f.d));
    return f;
}

bool Remesher::flip_allowed(int s, const FlipQuad& f, double tol) {
    const int a = node(s, f.a), b = node(s, f.b), c = node(s, f.c), d = node(s, f.d);
    return change_allowed("certify", {f.o0, f.o1}, {{{a, b, c}}, {{b, a, d}}}, {s, s}, {f.t0, f.t1},
                          {{{a, d, c}}, {{b, c, d}}}, {s, s}, f.replaced, tol);
}

bool Remesher::relax_flip(int s, EdgeHandle e) {
    TriMesh& mesh = S(s).mesh;
    if (is_feature_edge(s, e) || !can_flip(m_, s, e)) return false;
    const FlipQuad f = flip_quad(s, e);
    if (degenerate(f.t0) || degenerate(f.t1)) return false;
    auto min_angle = [](const std::array<Vec3, 3>& t) { return min_angle_deg(t[0], t[1], t[2]); };
    const double q_old = std::min(min_angle(f.o0), min_angle(f.o1));
    const double q_new = std::min(min_angle(f.t0), min_angle(f.t1));
    if (!(q_new > q_old + 0.1)) return false;
    auto normal = [](const std::array<Vec3, 3>& t) { return unit_normal(t[0], t[1], t[2]); };
    const Vec3 navg = (normal(f.o0) + normal(f.o1)).normalized();
    if (OpenMesh::dot(normal(f.t0), navg) < cos_normal_ ||
        OpenMesh::dot(normal(f.t1), navg) < cos_normal_) {
        return false;
    }
    if (!flip_allowed(s, f, deviation_tolerance(f.h))) return false;
    const double tol0 =
        deviation_tolerance(std::max({spacing(s, f.a), spacing(s, f.d), spacing(s, f.c)}));
    const double tol1 =
        deviation_tolerance(std::max({spacing(s, f.b), spacing(s, f.c), spacing(s, f.d)}));
    if (!proven_change(s, {f.o0, f.o1}, {f.t0, f.t1}, {tol0, tol1}, f.replaced)) {
        staged_.clear();
        return false;
    }
    flip_edge(m_, s, e);
    commit_bounds();
    for (int k = 0; k < 2; ++k) {
        store(s, mesh.face_handle(mesh.halfedge_handle(e, static_cast<unsigned>(k))));
    }
    audit("certify", {node(s, f.c)});
    return true;
}

bool Remesher::relax_collapse(int nd) {
    for (const NodeRef r : std::vector<NodeRef>(m_.links.occurrences(nd))) {
        TriMesh& mesh = S(r.surface).mesh;
        std::vector<std::pair<double, int>> edges;  // its short edges, shortest first
        for (auto hh : mesh.voh_range(r.vertex)) {
            const double l = nlen(r.surface, mesh.edge_handle(hh));
            if (l < kLo) edges.emplace_back(l, mesh.edge_handle(hh).idx());
        }
        std::sort(edges.begin(), edges.end());
        for (const auto& [l, e] : edges) {
            if (try_collapse(r.surface, EdgeHandle(e))) return true;  // the node's edges changed
        }
    }
    return false;
}

void Remesher::relax_mends(const std::vector<int>& mended) {
    if (mended.empty() || !p_.relax_mends) return;
    relax_bound_ = 0.0;
    // The nodes to relax: the mended ones and their neighbours, in id order.
    std::vector<int> nodes;
    for (int nd : mended) {
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            nodes.push_back(nd);
            for (auto w : S(r.surface).mesh.vv_range(r.vertex)) nodes.push_back(node(r.surface, w));
        }
    }
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    auto near_left = [&](int nd) {  // a place left beyond: not touched, so its report holds
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            const TriMesh& mesh = S(r.surface).mesh;
            Box3 box;
            for (auto f : mesh.vf_range(r.vertex)) box.extend(face_box(mesh, f));
            box.inflate(2.0 * deviation_tolerance(spacing(r.surface, r.vertex)));
            for (const Vec3& x : left_places_) {
                if (box.contains(x)) return true;
            }
        }
        return false;
    };
    const std::size_t refused = rep_.refused_collapses;  // the operators' figure, not this pass's
    constexpr int kSweeps = 3;
    for (int sweep = 0; sweep < kSweeps; ++sweep) {
        std::size_t changed = 0;
        // Moves, then swaps of the nodes' edges, then collapses of their short edges.
        for (int nd : nodes) {
            if (m_.links.occurrences(nd).empty() || near_left(nd)) continue;
            if (relax_node(nd)) {
                ++changed;
                ++rep_.deviation_relax_moves;
            }
        }
        for (int nd : nodes) {
            if (m_.links.occurrences(nd).size() != 1 || near_left(nd)) continue;
            const NodeRef r = m_.links.occurrences(nd)[0];
            TriMesh& mesh = S(r.surface).mesh;
            std::vector<EdgeHandle> edges;
            for (auto hh : mesh.voh_range(r.vertex)) edges.push_back(mesh.edge_handle(hh));
            for (EdgeHandle e : edges) {
                if (relax_flip(r.surface, e)) {
                    ++changed;
                    ++rep_.deviation_relax_flips;
                }
            }
        }
        prove_changes_ = true;
        for (int nd : nodes) {
            if (m_.links.occurrences(nd).empty() || near_left(nd)) continue;
            if (relax_collapse(nd)) {
                ++changed;
                ++rep_.deviation_relax_collapses;
            }
        }
        prove_changes_ = false;
        if (changed == 0) break;
    }
    rep_.refused_collapses = refused;
    rep_.deviation_bound = std::max(rep_.deviation_bound, relax_bound_);
}

}  // namespace geomesh::remesh_detail
