// The remesher's loop (Algorithm 3) and its bookkeeping: features, curves, spacing, the face index.

#include "remesh/remesher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "geomesh/core/analysis.h"
#include "geomesh/core/checks.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/topology_ops.h"

namespace geomesh::remesh_detail {

// Chains every feature edge of the model (by node pair) into curves between corners and sets
// `e:curve` on every surface; corners get kVertexCorner in every surface holding them.
std::map<std::uint64_t, int> assign_curves(Model& m, std::size_t* n_curves) {
    std::map<std::uint64_t, int> curve_of;  // ordered: deterministic ids
    std::map<int, std::vector<std::uint64_t>> at_node;
    std::set<int> corner;
    for (const Surface& s : m.surfaces) {
        for (auto e : s.mesh.edges()) {
            if (!(s.mesh.property(s.prop.edge_flags, e) & kFeature)) continue;
            auto h = s.mesh.halfedge_handle(e, 0);
            const NodePair p =
                NodePair::make(s.mesh.property(s.prop.node, s.mesh.from_vertex_handle(h)),
                               s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(h)));
            if (curve_of.emplace(p.key(), 0).second) {
                at_node[p.a].push_back(p.key());
                at_node[p.b].push_back(p.key());
            }
        }
        for (auto v : s.mesh.vertices()) {
            if (s.mesh.property(s.prop.vertex_flags, v) & (kVertexCorner | kVertexLocked)) {
                corner.insert(s.mesh.property(s.prop.node, v));
            }
        }
    }
    for (const auto& [node, keys] : at_node) {
        if (keys.size() != 2) corner.insert(node);
    }
    int next = 1;
    auto walk = [&](int start, std::uint64_t first) {
        const int id = next++;
        int node = start;
        std::uint64_t key = first;
        while (curve_of[key] == 0) {
            curve_of[key] = id;
            const NodePair p{static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)};
            node = p.a == node ? p.b : p.a;
            if (corner.count(node)) break;
            const auto& inc = at_node[node];
            key = inc[0] == key ? inc[1] : inc[0];
        }
    };
    for (int c : corner) {
        auto it = at_node.find(c);
        if (it == at_node.end()) continue;
        std::vector<std::uint64_t> keys = it->second;
        std::sort(keys.begin(), keys.end());
        for (std::uint64_t k : keys) {
            if (curve_of[k] == 0) walk(c, k);
        }
    }
    for (auto& [key, id] : curve_of) {  // closed loops without corners
        if (id == 0) walk(static_cast<int>(key >> 32), key);
    }
    *n_curves = static_cast<std::size_t>(next - 1);
    for (Surface& s : m.surfaces) {
        for (auto e : s.mesh.edges()) {
            auto h = s.mesh.halfedge_handle(e, 0);
            const NodePair p =
                NodePair::make(s.mesh.property(s.prop.node, s.mesh.from_vertex_handle(h)),
                               s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(h)));
            auto it = curve_of.find(p.key());
            s.mesh.property(s.prop.curve, e) = it == curve_of.end() ? 0 : it->second;
        }
        for (auto v : s.mesh.vertices()) {
            if (corner.count(s.mesh.property(s.prop.node, v))) {
                s.mesh.property(s.prop.vertex_flags, v) |= kVertexCorner;
            }
        }
    }
    return curve_of;
}

void Remesher::run() {
    const auto t0 = std::chrono::steady_clock::now();
    FeatureParams fp;
    fp.ridge_angle_deg = p_.ridge_angle_deg;
    fp.corner_angle_deg = p_.corner_angle_deg;
    const SizingField::ThicknessSummary thick = field_.thickness_summary();
    rep_.thickness_samples = thick.samples;
    rep_.thickness_limited = thick.limited;
    rep_.thickness_min_spacing = thick.min_spacing;
    rep_.thickness_seconds = thick.seconds;
    if (thick.limited > 0) {
        rep_.thickness_thinnest =
            "'" + thick.surface + "' facing '" + thick.facing + "' at " + format_point(thick.at);
    }
    const FeatureReport fr = detect_features(m_, fp);
    rep_.feature_edges = fr.boundary_edges + fr.ridge_edges + fr.shared_edges;
    std::size_t n_curves = 0;
    const auto curve_of = assign_curves(m_, &n_curves);
    rep_.curves = n_curves;
    for (const Surface& s : m_.surfaces) {
        for (auto v : s.mesh.vertices()) {
            rep_.corners += (s.mesh.property(s.prop.vertex_flags, v) & kVertexCorner) != 0;
        }
    }
    if (field_.uses_curvature()) {
        for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
            compute_curvature(m_, static_cast<int>(si));
        }
    }
    // The input's samples are at most this far apart: twice the deviation tolerance.
    const auto step = [this](int s, const Vec3& q) {
        const double g = 2.0 * deviation_tolerance(field_.at(s, q, 0.0));
        return g > 0.0 ? g : std::numeric_limits<double>::infinity();
    };
    ref_ = std::make_unique<Reference>(m_, curve_of, step);
    bound_.assign(ref_->sample_count(), 0.0);  // the samples lie on the input
    refresh_spacing();
    rebuild_index();
    int n_iter = p_.iterations;
    if (n_iter == 0) {
        double max_l = 0.0, min_l = std::numeric_limits<double>::infinity();
        for_each_edge([&](int s, EdgeHandle e) {
            const double l = nlen(s, e);
            max_l = std::max(max_l, l);
            min_l = std::min(min_l, l);
        });
        // Algorithm 3, line 5.
        n_iter =
            static_cast<int>(std::max(max_l / kHi, std::isfinite(min_l) ? min_l * kHi : 0.0)) + 1;
        n_iter = std::clamp(n_iter, 3, 30);
    }
    rep_.seconds_setup = seconds_since(t0);

    const auto t1 = std::chrono::steady_clock::now();
    for (int it = 0; it < n_iter; ++it) {
        const std::size_t before = rep_.splits + rep_.collapses;
        const std::size_t s0 = rep_.splits, c0 = rep_.collapses;
        split_pass();
        collapse_pass();
        flip_pass(false);
        smooth_pass();
        next_iteration();
        ++rep_.iterations;
        if (progress_) {
            progress_("refine " + std::to_string(it + 1) + "/" + std::to_string(n_iter) + ": " +
                      std::to_string(rep_.splits - s0) + " splits, " +
                      std::to_string(rep_.collapses - c0) + " collapses, " +
                      std::to_string(m_.face_count()) + " triangles");
        }
        // Stop when the sizes have converged: almost nothing is split or collapsed any more.
        std::size_t edges = 0;
        for (const Surface& sf : m_.surfaces) edges += sf.mesh.n_edges();
        if (it >= 2 && (rep_.splits + rep_.collapses - before) * 1000 < edges) break;
    }
    rep_.seconds_refine = seconds_since(t1);
    const auto t2 = std::chrono::steady_clock::now();
    for (int it = 0; it < p_.smooth_iterations; ++it) {
        const std::size_t m0 = rep_.moves, t0c = rep_.splits + rep_.collapses + rep_.flips;
        smooth_pass();
        split_pass();
        collapse_pass();
        flip_pass(true);
        next_iteration();
        std::size_t nodes = 0;
        for (const Surface& sf : m_.surfaces) nodes += sf.mesh.n_vertices();
        const std::size_t moved = rep_.moves - m0;
        const std::size_t changed = rep_.splits + rep_.collapses + rep_.flips - t0c;
        if (progress_) {
            progress_("optimise " + std::to_string(it + 1) + "/" +
                      std::to_string(p_.smooth_iterations) + ": " + std::to_string(moved) +
                      " moves, " + std::to_string(changed) + " splits, collapses and swaps");
        }
        // Converged: hardly any node still moves and the topology no longer changes.
        if (changed == 0 && moved * 100 < nodes) break;
    }
    // The last collapses may have left edges above the band (those the guard lets be split).
    split_pass();
    next_iteration();
    // Then the deviation proven at every point (the guard checks samples), mended where not.
    certify_pass();
    rep_.seconds_optimise = seconds_since(t2);
}

void Remesher::refused_by_intersection(const char* op) {
    ++rep_.refused_by_intersection;
    ++rep_.refused_by_intersection_by_operator[op];
    ++rep_.refused_by_intersection_by_kind[refusal_kind_];
}

bool Remesher::change_allowed(const char* op,
                              const std::vector<std::array<Vec3, 3>>& old_tris,
                              const std::vector<std::array<int, 3>>& old_nodes,
                              const std::vector<int>& old_surface,
                              const std::vector<std::array<Vec3, 3>>& new_tris,
                              const std::vector<std::array<int, 3>>& new_nodes,
                              const std::vector<int>& new_surface,
                              const std::vector<std::uint64_t>& replaced,
                              double tol,
                              double delta,
                              const std::vector<std::pair<int, int>>& stand_in) {
    if (!keeps_close(old_tris, old_surface, new_tris, new_surface, replaced, tol, delta)) {
        return false;
    }
    if (p_.check_intersections &&
        intersects(new_tris, new_nodes, new_surface, old_tris, old_nodes, replaced)) {
        refused_by_intersection(op);
        staged_.clear();  // the bounds staged by keeps_close are not for an executed change
        return false;
    }
    if (p_.check_intersections && !keeps_fans(old_tris, old_nodes, old_surface, new_tris, new_nodes,
                                              new_surface, replaced, stand_in)) {
        refusal_kind_ = "faces turned past each other around a shared edge";
        refused_by_intersection(op);
        staged_.clear();
        return false;
    }
    return true;
}

std::array<Vec3, 3> Remesher::corners(int s, FaceHandle f, std::array<int, 3>* nodes) {
    const TriMesh& mesh = S(s).mesh;
    std::array<Vec3, 3> o;
    int k = 0;
    for (auto v : mesh.fv_range(f)) {
        o[static_cast<std::size_t>(k)] = mesh.point(v);
        if (nodes) (*nodes)[static_cast<std::size_t>(k)] = node(s, v);
        ++k;
    }
    return o;
}

bool Remesher::is_feature_vertex(int s, VertexHandle v) {
    // A node linked to another surface lies on a shared curve even when this surface's
    // edges there are not flagged (e.g. a touching point): treat it as a feature.
    return (vflags(s, v) & kVertexRidge) || m_.links.is_linked(node(s, v));
}

bool Remesher::is_feature_edge(int s, EdgeHandle e) {
    return S(s).mesh.property(S(s).prop.edge_flags, e) & kFeature;
}

double Remesher::nlen(int s, EdgeHandle e) {
    const TriMesh& mesh = S(s).mesh;
    auto h = mesh.halfedge_handle(e, 0);
    const VertexHandle a = mesh.from_vertex_handle(h), b = mesh.to_vertex_handle(h);
    const double h_ab = 0.5 * (spacing(s, a) + spacing(s, b));
    return (mesh.point(a) - mesh.point(b)).norm() / h_ab;
}

void Remesher::refresh_spacing() {
    rep_.max_spacing_ratio =
        assign_spacing(m_, field_, p_.sizing.gradation, p_.sizing.gradation_passes);
}

void Remesher::rebuild_index() {
    double total = 0.0;
    std::size_t n = 0;
    for (const Surface& s : m_.surfaces) {
        for (auto v : s.mesh.vertices()) {
            total += s.mesh.property(s.prop.spacing, v);
            ++n;
        }
    }
    const double cell = n ? std::max(1e-12, 2.0 * total / static_cast<double>(n)) : 1.0;
    index_ = std::make_unique<BoxIndex>(cell);
    slack_ = 0.1 * cell;
    for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
        for (auto f : m_.surfaces[si].mesh.faces()) store(static_cast<int>(si), f);
    }
}

void Remesher::store(int s, FaceHandle f) {
    Box3 b = face_box(S(s).mesh, f);
    b.inflate(slack_);
    index_->insert(face_key(s, f), b);
}

void Remesher::refresh(int s, FaceHandle f) {
    const Box3 b = face_box(S(s).mesh, f);
    if (!index_->contains_box(face_key(s, f), b)) store(s, f);
}

void Remesher::touch_node(int nd) {
    for (const NodeRef& r : m_.links.occurrences(nd)) {
        for (auto f : S(r.surface).mesh.vf_range(r.vertex)) refresh(r.surface, f);
    }
}

void Remesher::next_iteration() {
    const std::size_t changes = rep_.splits + rep_.collapses + rep_.flips;
    if (changes == changes_at_last_rebuild_ && !field_.uses_curvature()) {
        return;  // positions moved only: spacing is uniform per surface, the index is lazy
    }
    changes_at_last_rebuild_ = changes;
    m_.garbage_collection();
    refresh_spacing();
    rebuild_index();
}

}  // namespace geomesh::remesh_detail
