// Surface remeshing, paper sec. 4 and Algorithm 3. See remesh.h.
//
// The working model is changed only through topology_ops (so linked nodes and shared curves
// change in every surface at once). A copy of the input is the reference geometry: new and
// moved nodes are projected back onto it, interior nodes onto their surface's triangles, curve
// nodes onto the reference polyline of their own curve. The reference's nodes, face centroids
// and points along its long edges are also the samples of the Hausdorff guard (keeps_close),
// which every operation that changes the geometry must pass.

#include "geomesh/remesh.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <queue>
#include <set>
#include <tuple>
#include <unordered_map>

#include "geomesh/core/analysis.h"
#include "geomesh/core/checks.h"
#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/core/topology_ops.h"
#include "geomesh/quality.h"

namespace geomesh {

// ---------------------------------------------------------------------------------------------
// Parameters

void validate(const RemeshParams& p) {
    validate(p.sizing);
    FeatureParams fp;
    fp.ridge_angle_deg = p.ridge_angle_deg;
    fp.corner_angle_deg = p.corner_angle_deg;
    validate(fp);
    if (p.iterations < 0 || p.iterations > 1000) {
        throw InvalidInput("iterations must be in [0, 1000]");
    }
    if (p.smooth_iterations < 0 || p.smooth_iterations > 1000) {
        throw InvalidInput("smooth_iterations must be in [0, 1000]");
    }
    if (!(p.relaxation > 0.0 && p.relaxation <= 1.0)) {
        throw InvalidInput("relaxation must be in (0, 1]");
    }
    if (!(p.max_deviation_rel >= 0.0 && std::isfinite(p.max_deviation_rel))) {
        throw InvalidInput("max_deviation_rel must be >= 0");
    }
    if (!(p.max_normal_change_deg > 0.0 && p.max_normal_change_deg <= 90.0)) {
        throw InvalidInput("max_normal_change_deg must be in (0, 90]");
    }
}

const std::vector<ParamField<RemeshParams>>& remesh_fields() {
    static const std::vector<ParamField<RemeshParams>> kFields = {
        {"ridge_angle_deg", &RemeshParams::ridge_angle_deg,
         "dihedral turn beyond which an edge is a ridge [deg]"},
        {"corner_angle_deg", &RemeshParams::corner_angle_deg,
         "turn of a curve beyond which a node is a corner [deg]"},
        {"iterations", &RemeshParams::iterations,
         "refinement/coarsening loops; 0 = from the initial edge lengths (Algorithm 3)"},
        {"smooth_iterations", &RemeshParams::smooth_iterations,
         "final loops of smoothing, split/collapse and swaps"},
        {"relaxation", &RemeshParams::relaxation, "fraction of the way to the smoothed position"},
        {"max_normal_change_deg", &RemeshParams::max_normal_change_deg,
         "largest face-normal turn an operation may cause [deg]"},
        {"check_intersections", &RemeshParams::check_intersections,
         "refuse every split, collapse, swap and move that would make faces intersect "
         "(exact)"},
        {"max_deviation_rel", &RemeshParams::max_deviation_rel,
         "Hausdorff guard: largest distance between the input (nodes, face centroids) and "
         "the result, as a fraction of the spacing; 0 = off"},
        {"check_every_operation", &RemeshParams::check_every_operation,
         "diagnosis: test the faces each operation changes exactly against the faces near "
         "them and report the operations that made a crossing (slow)"},
    };
    return kFields;
}

nlohmann::ordered_json to_json(const RemeshParams& p) {
    nlohmann::ordered_json j = to_json(p.sizing);
    const nlohmann::ordered_json own = params_to_json(p, remesh_fields());
    for (auto it = own.begin(); it != own.end(); ++it) {
        j[it.key()] = it.value();
    }
    return j;
}

void remesh_from_json(RemeshParams& p, const nlohmann::json& j) {
    std::vector<std::string> sizing_keys = {"surface_spacing", "sources"};
    for (const auto& f : sizing_fields()) sizing_keys.emplace_back(f.key);
    std::vector<std::string> remesh_keys;
    for (const auto& f : remesh_fields()) remesh_keys.emplace_back(f.key);
    sizing_from_json(p.sizing, j, remesh_keys);
    params_from_json(p, remesh_fields(), j, sizing_keys);
}

namespace {

// Projection needs no exact predicates (and CGAL's exact distance comparisons would dominate
// the run time): a plain double kernel for the AABB trees.
using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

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

K::Point_3 P(const Vec3& v) { return K::Point_3(v[0], v[1], v[2]); }
Vec3 V(const K::Point_3& p) { return Vec3(p.x(), p.y(), p.z()); }

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double l2 = ab.sqrnorm();
    const double t = l2 > 0.0 ? std::clamp(OpenMesh::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    return a + t * ab;
}

double min_angle_deg(const Vec3& a, const Vec3& b, const Vec3& c) {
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

Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
    Vec3 n = OpenMesh::cross(b - a, c - a);
    const double l = n.norm();
    return l > 0.0 ? n / l : n;
}

// Separating-axis test in floating point: true when the convex hulls of the point sets a and b
// (segments or triangles) are certainly apart, by more than a small relative margin. Only when
// it cannot prove separation do the callers ask the exact predicates.
bool clearly_separated(const Vec3* a, int na, const Vec3* b, int nb) {
    Vec3 ea[3], eb[3];
    const int ka = na == 3 ? 3 : 1, kb = nb == 3 ? 3 : 1;
    for (int i = 0; i < ka; ++i) ea[i] = a[(i + 1) % na] - a[i];
    for (int i = 0; i < kb; ++i) eb[i] = b[(i + 1) % nb] - b[i];
    double scale2 = 0.0;
    for (int i = 0; i < ka; ++i) scale2 = std::max(scale2, ea[i].sqrnorm());
    for (int j = 0; j < kb; ++j) scale2 = std::max(scale2, eb[j].sqrnorm());
    const double ref =
        std::max({std::abs(a[0][0]), std::abs(a[0][1]), std::abs(a[0][2])}) + std::sqrt(scale2);
    const double margin = 1e-9 * ref;
    // Separated along `ax` (not normalised): the gap between the projections exceeds the margin.
    auto separates = [&](const Vec3& ax) {
        const double len2 = ax.sqrnorm();
        if (len2 <= 1e-24 * scale2 * scale2) return false;
        double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
        for (int i = 0; i < na; ++i) {
            const double d = OpenMesh::dot(a[i], ax);
            amin = std::min(amin, d);
            amax = std::max(amax, d);
        }
        for (int i = 0; i < nb; ++i) {
            const double d = OpenMesh::dot(b[i], ax);
            bmin = std::min(bmin, d);
            bmax = std::max(bmax, d);
        }
        const double gap = std::max(amin - bmax, bmin - amax);
        return gap > 0.0 && gap * gap > margin * margin * len2;
    };
    // Plane normals first (they separate most pairs), then in-plane axes (coplanar neighbours
    // on a flat surface), then the edge-edge axes.
    const Vec3 na_n = na == 3 ? OpenMesh::cross(ea[0], ea[1]) : Vec3(0.0);
    const Vec3 nb_n = nb == 3 ? OpenMesh::cross(eb[0], eb[1]) : Vec3(0.0);
    if (na == 3 && separates(na_n)) return true;
    if (nb == 3 && separates(nb_n)) return true;
    const Vec3 plane = na == 3 ? na_n : nb_n;
    for (int i = 0; i < ka; ++i) {
        if (separates(OpenMesh::cross(plane, ea[i]))) return true;
    }
    for (int j = 0; j < kb; ++j) {
        if (separates(OpenMesh::cross(plane, eb[j]))) return true;
    }
    for (int i = 0; i < ka; ++i) {
        for (int j = 0; j < kb; ++j) {
            if (separates(OpenMesh::cross(ea[i], eb[j]))) return true;
        }
    }
    return false;
}

// The input geometry, kept for projection and the Hausdorff distance.
class Reference {
public:
    // `step(s, p)`: the largest gap between samples of surface s near p (infinite: nodes and
    // centroids only).
    Reference(const Model& m,
              const std::map<std::uint64_t, int>& curve_of_pair,
              const std::function<double(int, const Vec3&)>& step) {
        trees_.resize(m.surfaces.size());
        tris_.resize(m.surfaces.size());
        tri_corners_.resize(m.surfaces.size());
        double total = 0.0;
        std::size_t n = 0;
        std::set<std::uint64_t> seen;  // a shared curve edge is one reference segment
        for (std::size_t si = 0; si < m.surfaces.size(); ++si) {
            const Surface& s = m.surfaces[si];
            for (auto f : s.mesh.faces()) {
                auto it = s.mesh.cfv_iter(f);
                const Vec3 a = s.mesh.point(*it), b = s.mesh.point(*++it), c = s.mesh.point(*++it);
                if (!collinear(a, b, c)) {
                    tris_[si].emplace_back(P(a), P(b), P(c));
                    tri_corners_[si].push_back({a, b, c});
                }
            }
            if (!tris_[si].empty()) {
                trees_[si] = std::make_unique<Tree>(tris_[si].begin(), tris_[si].end());
                trees_[si]->accelerate_distance_queries();
            }
            // Samples of the input: its nodes and face centroids (what the Hausdorff distance
            // of the quality report measures).
            for (auto v : s.mesh.vertices()) samples_.push_back({s.mesh.point(v), si});
            for (auto f : s.mesh.faces()) samples_.push_back({s.mesh.calc_face_centroid(f), si});
            // and points along its long edges, at most `step` apart: the distance between two
            // samples can peak in between, as along a km-long sliver of the input that the
            // result cuts. (Inside a face the input is flat: its far points are at its edges.)
            for (auto e : s.mesh.edges()) {
                auto h = s.mesh.halfedge_handle(e, 0);
                const Vec3 a = s.mesh.point(s.mesh.from_vertex_handle(h)),
                           b = s.mesh.point(s.mesh.to_vertex_handle(h));
                const double g = step(static_cast<int>(si), (a + b) * 0.5);
                // Only edges longer than 10 steps (the spacing, at the default 5% tolerance): on
                // a fine input, samples along every edge cost 40% more time (the 1M-triangle
                // horizon) and find nothing more.
                if (!((b - a).norm() > 10.0 * g)) continue;
                const int k = static_cast<int>(std::min(256.0, std::ceil((b - a).norm() / g)));
                for (int i = 1; i < k; ++i) samples_.push_back({a + (b - a) * (double(i) / k), si});
            }
            for (auto e : s.mesh.edges()) {
                auto h = s.mesh.halfedge_handle(e, 0);
                const int a = s.mesh.property(s.prop.node, s.mesh.from_vertex_handle(h));
                const int b = s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(h));
                auto c = curve_of_pair.find(NodePair::make(a, b).key());
                if (c != curve_of_pair.end() && seen.insert(NodePair::make(a, b).key()).second) {
                    segs_.push_back(Seg{s.mesh.point(s.mesh.from_vertex_handle(h)),
                                        s.mesh.point(s.mesh.to_vertex_handle(h)), c->second});
                    total += s.mesh.calc_edge_length(e);
                    ++n;
                }
            }
        }
        seg_cell_ = n ? std::max(1e-12, 2.0 * total / static_cast<double>(n)) : 1.0;
        index_samples();
        seg_index_ = std::make_unique<BoxIndex>(seg_cell_);
        for (std::size_t i = 0; i < segs_.size(); ++i) {
            Box3 b;
            b.extend(segs_[i].a);
            b.extend(segs_[i].b);
            seg_index_->insert(i, b);
        }
    }

    Vec3 onto_surface(int s, const Vec3& p) const {
        const auto& tree = trees_[static_cast<std::size_t>(s)];
        return tree ? V(tree->closest_point(P(p))) : p;
    }

    // Whether p is within `tol` of surface s of the input.
    bool near_surface(int s, const Vec3& p, double tol) const {
        if (tri_corners_[static_cast<std::size_t>(s)].empty()) return true;
        const double tol2 = tol * tol;
        bool near = false;
        for_triangles(s, p, tol, [&](const std::array<Vec3, 3>& t) {
            near = (closest_on_triangle(p, t[0], t[1], t[2]).point - p).sqrnorm() <= tol2;
            return near;
        });
        return near;
    }

    // The distance from p to surface s of the input when it is below r, else r (0 for a
    // surface without triangles).
    double distance_below(int s, const Vec3& p, double r) const {
        if (tri_corners_[static_cast<std::size_t>(s)].empty()) return 0.0;
        double best2 = r * r;
        for_triangles(s, p, r, [&](const std::array<Vec3, 3>& t) {
            best2 = std::min(best2, (closest_on_triangle(p, t[0], t[1], t[2]).point - p).sqrnorm());
            return best2 == 0.0;
        });
        return std::sqrt(best2);
    }

    // Closest point on the reference polyline of curve `curve`; `p` itself when none is near.
    Vec3 onto_curve(int curve, const Vec3& p, double radius) const {
        double r = std::max(radius, seg_cell_);
        for (int tries = 0; tries < 6; ++tries, r *= 4.0) {
            Box3 q;
            q.extend(p);
            q.inflate(r);
            double best = std::numeric_limits<double>::infinity();
            Vec3 out = p;
            for (std::uint64_t id : seg_index_->query(q)) {
                const Seg& sg = segs_[id];
                if (sg.curve != curve) continue;
                const Vec3 c = closest_on_segment(p, sg.a, sg.b);
                const double d = (c - p).sqrnorm();
                if (d < best) {
                    best = d;
                    out = c;
                }
            }
            if (std::isfinite(best)) return out;
        }
        return p;
    }

    std::size_t sample_count() const { return samples_.size(); }

    // Calls f(id, point) for the samples of surface `s` (its input nodes, face centroids and
    // points along long edges) inside `box`, in a fixed order.
    template <class F>
    void for_samples(int s, const Box3& box, F f) const {
        const auto& ids = surface_samples_[static_cast<std::size_t>(s)];
        sample_tree_[static_cast<std::size_t>(s)].visit(box, [&](std::uint32_t i) {
            const std::uint32_t id = ids[i];
            if (box.contains(samples_[id].at)) f(id, samples_[id].at);
            return false;
        });
    }

private:
    // Calls f(corners) for the input triangles of surface s whose box may be within r of p,
    // until f returns true.
    template <class F>
    void for_triangles(int s, const Vec3& p, double r, F f) const {
        const auto& corners = tri_corners_[static_cast<std::size_t>(s)];
        Box3 box;
        box.extend(p);
        box.inflate(r);
        tri_tree_[static_cast<std::size_t>(s)].visit(
            box, [&](std::uint32_t i) { return f(corners[i]); });
    }

    struct Seg {
        Vec3 a, b;
        int curve;
    };
    struct Sample {
        Vec3 at;
        std::size_t surface;
    };
    // Search trees over each surface's samples and triangles.
    void index_samples() {
        const std::size_t n = tri_corners_.size();
        surface_samples_.assign(n, {});
        for (std::size_t i = 0; i < samples_.size(); ++i) {
            surface_samples_[samples_[i].surface].push_back(static_cast<std::uint32_t>(i));
        }
        sample_tree_.resize(n);
        tri_tree_.resize(n);
        std::vector<Box3> boxes;
        for (std::size_t si = 0; si < n; ++si) {
            boxes.assign(surface_samples_[si].size(), Box3());
            for (std::size_t i = 0; i < boxes.size(); ++i) {
                boxes[i].extend(samples_[surface_samples_[si][i]].at);
            }
            sample_tree_[si] = BoxTree(boxes);
            boxes.assign(tri_corners_[si].size(), Box3());
            for (std::size_t t = 0; t < boxes.size(); ++t) {
                for (const Vec3& q : tri_corners_[si][t]) boxes[t].extend(q);
            }
            tri_tree_[si] = BoxTree(boxes);
        }
    }
    std::vector<std::vector<std::array<Vec3, 3>>> tri_corners_;  // per surface
    std::vector<Sample> samples_;
    std::vector<std::vector<std::uint32_t>> surface_samples_;  // ids into samples_, per surface
    std::vector<BoxTree> sample_tree_, tri_tree_;              // per surface
    std::vector<std::vector<Triangle>> tris_;
    std::vector<std::unique_ptr<Tree>> trees_;
    std::vector<Seg> segs_;
    double seg_cell_ = 1.0;
    std::unique_ptr<BoxIndex> seg_index_;
};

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

    void run() {
        const auto t0 = std::chrono::steady_clock::now();
        FeatureParams fp;
        fp.ridge_angle_deg = p_.ridge_angle_deg;
        fp.corner_angle_deg = p_.corner_angle_deg;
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
                static_cast<int>(std::max(max_l / kHi, std::isfinite(min_l) ? min_l * kHi : 0.0)) +
                1;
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
        rep_.seconds_optimise = seconds_since(t2);
    }

private:
    // -- helpers ---------------------------------------------------------------------------
    // Whether surfaces s and t (s == t: a surface and itself) intersect in the input.
    bool crossed_in_input(int s, int t) const {
        return input_crossing_.count({std::min(s, t), std::max(s, t)}) != 0;
    }

    // Counts a refusal by intersects(), by operator and by what the new faces would meet.
    void refused_by_intersection(const char* op) {
        ++rep_.refused_by_intersection;
        ++rep_.refused_by_intersection_by_operator[op];
        ++rep_.refused_by_intersection_by_kind[refusal_kind_];
    }

    // Corners and node ids of face f of surface s.
    std::array<Vec3, 3> corners(int s, FaceHandle f, std::array<int, 3>* nodes = nullptr) {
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

    // Diagnosis (RemeshParams::check_every_operation): the faces around the nodes an operation
    // changed are tested exactly against every face near them. An operation after which one of
    // them meets another face beyond their shared nodes, where the input had no crossing
    // between those surfaces, is counted by operator and kind, the first few with the place.
    void audit(const char* op, std::initializer_list<int> changed) {
        if (!p_.check_every_operation) return;
        std::vector<std::pair<int, FaceHandle>> fan;
        std::set<std::uint64_t> in_fan;
        for (int nd : changed) {
            for (const NodeRef& r : m_.links.occurrences(nd)) {
                for (auto f : S(r.surface).mesh.vf_range(r.vertex)) {
                    if (in_fan.insert(face_key(r.surface, f)).second)
                        fan.emplace_back(r.surface, f);
                }
            }
        }
        for (const auto& [s, f] : fan) {
            std::array<int, 3> tn;
            const std::array<Vec3, 3> t = corners(s, f, &tn);
            if (collinear(t[0], t[1], t[2])) continue;
            Box3 box;
            for (const Vec3& q : t) box.extend(q);
            for (std::uint64_t id : index_->query(box)) {
                const int os = static_cast<int>(id >> 32);
                const FaceHandle of(static_cast<int>(id & 0xffffffffu));
                if (id == face_key(s, f) || S(os).mesh.status(of).deleted()) continue;
                if (crossed_in_input(s, os)) continue;
                std::array<int, 3> on;
                const std::array<Vec3, 3> o = corners(os, of, &on);
                if (collinear(o[0], o[1], o[2]) || !triangles_meet(t, tn, o, on)) continue;
                int shared = 0;
                for (int a : tn) shared += std::count(on.begin(), on.end(), a);
                const std::string kind = std::string(op) + ": " +
                                         (s == os ? "same surface" : "other surface") + ", " +
                                         (in_fan.count(id) ? "both changed" : "one changed") +
                                         ", " + std::to_string(shared) + " shared nodes";
                if (rep_.first_crossings.size() < 20) {
                    const Vec3 c = (t[0] + t[1] + t[2]) / 3.0;
                    char where[128];
                    std::snprintf(where, sizeof where, " at (%.3f, %.3f, %.3f)", c[0], c[1], c[2]);
                    rep_.first_crossings.push_back(kind + " (" + S(s).name + " / " + S(os).name +
                                                   ")" + where);
                }
                ++rep_.crossings_after_operation[kind];
                return;
            }
        }
    }

    Surface& S(int s) { return m_.surfaces[static_cast<std::size_t>(s)]; }
    int node(int s, VertexHandle v) { return S(s).mesh.property(S(s).prop.node, v); }
    std::uint8_t vflags(int s, VertexHandle v) {
        return S(s).mesh.property(S(s).prop.vertex_flags, v);
    }
    bool is_corner(int s, VertexHandle v) { return vflags(s, v) & (kVertexCorner | kVertexLocked); }
    bool is_feature_vertex(int s, VertexHandle v) {
        // A node linked to another surface lies on a shared curve even when this surface's
        // edges there are not flagged (e.g. a touching point): treat it as a feature.
        return (vflags(s, v) & kVertexRidge) || m_.links.is_linked(node(s, v));
    }
    int curve(int s, EdgeHandle e) { return S(s).mesh.property(S(s).prop.curve, e); }
    bool is_feature_edge(int s, EdgeHandle e) {
        return S(s).mesh.property(S(s).prop.edge_flags, e) & kFeature;
    }

    template <class F>
    void for_each_edge(F f) {
        for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
            for (auto e : S(static_cast<int>(si)).mesh.edges())
                f(static_cast<int>(si), EdgeHandle(e));
        }
    }

    double spacing(int s, VertexHandle v) { return S(s).mesh.property(S(s).prop.spacing, v); }

    double nlen(int s, EdgeHandle e) {
        const TriMesh& mesh = S(s).mesh;
        auto h = mesh.halfedge_handle(e, 0);
        const VertexHandle a = mesh.from_vertex_handle(h), b = mesh.to_vertex_handle(h);
        const double h_ab = 0.5 * (spacing(s, a) + spacing(s, b));
        return (mesh.point(a) - mesh.point(b)).norm() / h_ab;
    }

    void refresh_spacing() {
        rep_.max_spacing_ratio =
            assign_spacing(m_, field_, p_.sizing.gradation, p_.sizing.gradation_passes);
    }

    void rebuild_index() {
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

    // Boxes in the search tree are inflated, so that the small moves of smoothing rarely
    // need an update; queries filter with the exact boxes.
    void store(int s, FaceHandle f) {
        Box3 b = face_box(S(s).mesh, f);
        b.inflate(slack_);
        index_->insert(face_key(s, f), b);
    }
    void refresh(int s, FaceHandle f) {
        const Box3 b = face_box(S(s).mesh, f);
        if (!index_->contains_box(face_key(s, f), b)) store(s, f);
    }
    void touch_node(int nd) {
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            for (auto f : S(r.surface).mesh.vf_range(r.vertex)) refresh(r.surface, f);
        }
    }

    void next_iteration() {
        const std::size_t changes = rep_.splits + rep_.collapses + rep_.flips;
        if (changes == changes_at_last_rebuild_ && !field_.uses_curvature()) {
            return;  // positions moved only: spacing is uniform per surface, the index is lazy
        }
        changes_at_last_rebuild_ = changes;
        m_.garbage_collection();
        refresh_spacing();
        rebuild_index();
    }

    // Where the split point of edge `e` goes: onto the reference curve of a feature edge, else
    // onto the reference surface.
    Vec3 project_split(int s, EdgeHandle e, const Vec3& p, double radius) {
        const int c = curve(s, e);
        return c > 0 ? ref_->onto_curve(c, p, radius) : ref_->onto_surface(s, p);
    }

    // -- split -----------------------------------------------------------------------------
    void split_pass() {
        using Item = std::tuple<double, int, int>;  // normalised length, surface, edge
        std::priority_queue<Item> queue;
        for_each_edge([&](int s, EdgeHandle e) {
            const double l = nlen(s, e);
            if (l > kHi) queue.emplace(l, s, e.idx());
        });
        std::size_t guard = 0;
        while (!queue.empty() && guard++ < 20'000'000) {
            auto [l0, s, ei] = queue.top();
            queue.pop();
            const EdgeHandle e(ei);
            TriMesh& mesh = S(s).mesh;
            if (mesh.status(e).deleted()) continue;
            const double l = nlen(s, e);
            if (l <= kHi) continue;
            if (std::abs(l - l0) > 1e-12 * l0) {  // the edge changed since it was queued
                queue.emplace(l, s, ei);
                continue;
            }
            auto h = mesh.halfedge_handle(e, 0);
            const Vec3 a = mesh.point(mesh.from_vertex_handle(h)),
                       b = mesh.point(mesh.to_vertex_handle(h));
            const Vec3 mid = 0.5 * (a + b);
            Vec3 p = project_split(s, e, mid, 0.5 * (a - b).norm());
            if ((p - mid).norm() > 0.25 * (a - b).norm()) p = mid;  // projection went astray
            staged_.clear();
            if (p != mid && !split_allowed(s, e, p)) p = mid;
            // The mid-point keeps the geometry and every distance bound, but the new node and
            // the centroids of the halves must still be close to the input; and the rounded
            // mid-point may lie off the edge by a rounding error, so it is checked too.
            if (p == mid && !split_allowed(s, e, p)) continue;
            const int nd = split_edge(m_, s, e, p);
            commit_bounds();
            ++rep_.splits;
            for (const NodeRef& r : m_.links.occurrences(nd)) {
                const TriMesh& mm = S(r.surface).mesh;
                for (auto f : mm.vf_range(r.vertex)) store(r.surface, f);
                for (auto g : mm.voh_range(r.vertex)) {
                    const double lg = nlen(r.surface, g.edge());
                    if (lg > kHi) queue.emplace(lg, r.surface, g.edge().idx());
                }
            }
            audit("split", {nd});
        }
    }

    // Whether splitting edge `e` of surface `s` at p keeps the input's nodes close (the faces
    // at the edge in every surface that holds it become two each) and makes no intersection.
    bool split_allowed(int s, EdgeHandle e, const Vec3& p) {
        const TriMesh& mesh = S(s).mesh;
        auto h = mesh.halfedge_handle(e, 0);
        const int na = node(s, mesh.from_vertex_handle(h)), nb = node(s, mesh.to_vertex_handle(h));
        constexpr int kNewNode = -1;  // no node has this id
        std::vector<std::array<Vec3, 3>> old_tris, new_tris;
        std::vector<std::array<int, 3>> new_nodes, old_nodes;
        std::vector<int> old_surface, new_surface;
        std::vector<std::uint64_t> replaced;
        double hh = 0.0;
        for (const NodeRef& r : m_.links.occurrences(na)) {
            const TriMesh& mm = S(r.surface).mesh;
            hh = std::max(hh, spacing(r.surface, r.vertex));
            for (auto f : mm.vf_range(r.vertex)) {
                std::array<Vec3, 3> o;
                std::array<int, 3> nn;
                int k = 0;
                for (auto v : mm.fv_range(f)) {
                    o[static_cast<std::size_t>(k)] = mm.point(v);
                    nn[static_cast<std::size_t>(k++)] = node(r.surface, v);
                }
                if (std::find(nn.begin(), nn.end(), nb) == nn.end()) continue;
                old_tris.push_back(o);
                old_nodes.push_back(nn);
                old_surface.push_back(r.surface);
                replaced.push_back(face_key(r.surface, f));
                for (int drop : {na, nb}) {
                    std::array<Vec3, 3> t = o;
                    std::array<int, 3> tn = nn;
                    for (int i = 0; i < 3; ++i) {
                        if (nn[static_cast<std::size_t>(i)] == drop) {
                            t[static_cast<std::size_t>(i)] = p;
                            tn[static_cast<std::size_t>(i)] = kNewNode;
                        }
                    }
                    new_tris.push_back(t);
                    new_nodes.push_back(tn);
                    new_surface.push_back(r.surface);
                }
            }
        }
        std::sort(replaced.begin(), replaced.end());
        const Vec3 mid =
            0.5 * (mesh.point(mesh.from_vertex_handle(h)) + mesh.point(mesh.to_vertex_handle(h)));
        if (p_.max_deviation_rel > 0.0 && !ref_->near_surface(s, p, deviation_tolerance(hh))) {
            ++rep_.refused_by_deviation;
            return false;
        }
        if (!keeps_close(old_tris, old_surface, new_tris, new_surface, replaced,
                         deviation_tolerance(hh), (p - mid).norm())) {
            return false;
        }
        if (p_.check_intersections &&
            intersects(new_tris, new_nodes, new_surface, old_tris, old_nodes, replaced)) {
            refused_by_intersection("split");
            staged_.clear();  // the bounds staged by keeps_close are not for an executed split
            return false;
        }
        return true;
    }

    // -- collapse --------------------------------------------------------------------------
    struct Candidate {
        HalfedgeHandle h;  // from-node disappears
        Vec3 pos;
    };

    // Faces around the nodes `a` and `b` (all surfaces), each once.
    std::vector<std::pair<int, FaceHandle>> faces_around(int a, int b) {
        std::vector<std::pair<int, FaceHandle>> out;
        for (int nd : {a, b}) {
            for (const NodeRef& r : m_.links.occurrences(nd)) {
                for (auto f : S(r.surface).mesh.vf_range(r.vertex)) {
                    const std::pair<int, FaceHandle> x(r.surface, f);
                    // A fan is small: a linear search beats a set.
                    if (std::find(out.begin(), out.end(), x) == out.end()) out.push_back(x);
                }
            }
        }
        return out;
    }

    // Quality after merging nodes a, b at pos: the smallest angle of the surviving faces, or
    // -1 when the result is invalid (flipped or degenerate face, edge too long, a new triangle
    // below kPoorAngle, a sample of the input left too far, intersection). The faces that
    // disappear count for the neighbourhood's worst angle before.
    double evaluate_collapse(
        int a, int b, const Vec3& pos, double h_target, bool with_intersections) {
        double worst = 180.0, worst_old = 180.0;
        const auto faces = faces_around(a, b);
        // Buffers kept between calls (no allocation per candidate).
        auto& [new_tris, old_tris, new_nodes, old_nodes, new_surface, old_surface] = fan_;
        new_tris.clear();
        old_tris.clear();
        new_nodes.clear();
        old_nodes.clear();
        new_surface.clear();
        old_surface.clear();
        for (const auto& [s, f] : faces) {
            const TriMesh& mesh = S(s).mesh;
            old_surface.push_back(s);
            std::array<Vec3, 3> q, o;
            std::array<int, 3> nn, on;
            int k = 0, hits = 0;
            for (auto v : mesh.fv_range(f)) {
                const int n = node(s, v);
                o[static_cast<std::size_t>(k)] = mesh.point(v);
                on[static_cast<std::size_t>(k)] = n;
                if (n == a || n == b) {
                    q[static_cast<std::size_t>(k)] = pos;
                    nn[static_cast<std::size_t>(k)] = b;
                    ++hits;
                } else {
                    q[static_cast<std::size_t>(k)] = mesh.point(v);
                    nn[static_cast<std::size_t>(k)] = n;
                }
                ++k;
            }
            old_tris.push_back(o);
            old_nodes.push_back(on);
            worst_old = std::min(worst_old, min_angle_deg(o[0], o[1], o[2]));
            if (hits >= 2) continue;  // the face disappears
            const Vec3 n_old = unit_normal(o[0], o[1], o[2]);
            const Vec3 n_new = unit_normal(q[0], q[1], q[2]);
            if (n_new.sqrnorm() == 0.0 || OpenMesh::dot(n_old, n_new) < cos_normal_) return -1.0;
            for (int i = 0; i < 3; ++i) {
                if (nn[static_cast<std::size_t>(i)] == b) {
                    for (int j = 0; j < 3; ++j) {
                        if (j != i && (q[static_cast<std::size_t>(j)] - pos).norm() >
                                          kCollapseLong * h_target)
                            return -1.0;
                    }
                }
            }
            worst = std::min(worst, min_angle_deg(q[0], q[1], q[2]));
            new_tris.push_back(q);
            new_nodes.push_back(nn);
            new_surface.push_back(s);
        }
        // No sliver where there was none: a collapse may leave a poor triangle only where the
        // neighbourhood already had one as poor.
        if (worst < 1e-3 || worst < std::min(worst_old, kPoorAngle)) return -1.0;
        if (!with_intersections) return worst;
        std::vector<std::uint64_t> replaced;
        for (const auto& [fs, f] : faces) replaced.push_back(face_key(fs, f));
        std::sort(replaced.begin(), replaced.end());
        if (!keeps_close(old_tris, old_surface, new_tris, new_surface, replaced,
                         deviation_tolerance(h_target))) {
            return -1.0;
        }
        if (p_.check_intersections &&
            intersects(new_tris, new_nodes, new_surface, old_tris, old_nodes, replaced)) {
            refused_by_intersection("collapse");
            staged_.clear();  // the bounds staged by keeps_close are not for an executed change
            return -1.0;
        }
        return worst;
    }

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
                    const std::vector<std::uint64_t>& replaced) {
        for (const auto& t : tris) {
            if (collinear(t[0], t[1], t[2])) {
                refusal_kind_ = "a degenerate new face";
                return true;
            }
        }
        // One query for the whole neighbourhood, then each candidate against each new triangle.
        Box3 all;
        std::vector<Box3> boxes(tris.size());
        std::vector<PlaneSide> planes(tris.size());
        for (std::size_t t = 0; t < tris.size(); ++t) {
            for (const Vec3& q : tris[t]) boxes[t].extend(q);
            all.extend(boxes[t]);
            planes[t] = PlaneSide(tris[t][0], tris[t][1], tris[t][2]);
        }
        // The candidates with their stored boxes (inflated by slack_): a candidate whose stored
        // box touches no new triangle's box is settled before its corners are looked up.
        std::vector<std::pair<std::uint64_t, Box3>>& ids = candidates_;
        index_->query(all, ids);
        auto crossed_before = [&](const std::array<Vec3, 3>& o, const std::array<int, 3>& on) {
            for (std::size_t t = 0; t < old_tris.size(); ++t) {
                const auto& q = old_tris[t];
                if (!collinear(q[0], q[1], q[2]) && meet(q, old_nodes[t], o, on)) return true;
            }
            return false;
        };
        std::map<int, bool> crossed_here;  // surface -> the old neighbourhood crosses it
        auto excused = [&](int s, int other) {
            if (!crossed_in_input(s, other)) return false;
            auto [it, fresh] = crossed_here.emplace(other, false);
            if (!fresh) return it->second;
            for (const auto& [id, stored] : ids) {
                if (static_cast<int>(id >> 32) != other ||
                    std::binary_search(replaced.begin(), replaced.end(), id)) {
                    continue;
                }
                const FaceHandle f(static_cast<int>(id & 0xffffffffu));
                if (S(other).mesh.status(f).deleted()) continue;
                std::array<int, 3> on;
                const std::array<Vec3, 3> o = corners(other, f, &on);
                if (!collinear(o[0], o[1], o[2]) && crossed_before(o, on)) {
                    return it->second = true;
                }
            }
            return false;
        };
        // The new triangles among themselves: the fans of a linked node in two surfaces change
        // together.
        for (std::size_t t = 0; t < tris.size(); ++t) {
            for (std::size_t u = t + 1; u < tris.size(); ++u) {
                if (!boxes[t].overlaps(boxes[u])) continue;
                if (meet(tris[t], nodes[t], planes[t], tris[u], nodes[u], planes[u]) &&
                    !excused(surface[t], surface[u])) {
                    refusal_kind_ = "new faces of two surfaces";
                    if (surface[t] == surface[u]) refusal_kind_ = "new faces of one surface";
                    return true;
                }
            }
        }
        for (const auto& [id, stored] : ids) {
            bool maybe = false;
            for (std::size_t t = 0; t < tris.size() && !maybe; ++t)
                maybe = boxes[t].overlaps(stored);
            if (!maybe) continue;
            if (std::binary_search(replaced.begin(), replaced.end(), id)) continue;
            const int s = static_cast<int>(id >> 32);
            const FaceHandle f(static_cast<int>(id & 0xffffffffu));
            if (S(s).mesh.status(f).deleted()) continue;
            std::array<int, 3> on;
            const std::array<Vec3, 3> o = corners(s, f, &on);
            Box3 obox;
            for (const Vec3& q : o) obox.extend(q);
            // The boxes first (most candidates of the neighbourhood's box touch no new face).
            bool near = false;
            for (std::size_t t = 0; t < tris.size() && !near; ++t) near = boxes[t].overlaps(obox);
            if (!near) continue;
            if (collinear(o[0], o[1], o[2])) continue;  // counted as degenerate, not decidable
            const PlaneSide oplane(o[0], o[1], o[2]);
            for (std::size_t t = 0; t < tris.size(); ++t) {
                if (!boxes[t].overlaps(obox)) continue;
                if (meet(tris[t], nodes[t], planes[t], o, on, oplane) && !excused(surface[t], s)) {
                    int shared = 0;
                    for (int a : nodes[t])
                        shared += static_cast<int>(std::count(on.begin(), on.end(), a));
                    refusal_kind_ = std::string(s == surface[t] ? "a face of the same surface"
                                                                : "a face of another surface") +
                                    (shared == 0   ? ""
                                     : shared == 1 ? " sharing a node"
                                                   : " sharing an edge");
                    return true;
                }
            }
        }
        return false;
    }

    // Whether the corners of `b` not in `shared_mask` (bit k: corner k is a node of `a`) all
    // lie strictly on one side of the plane of `a` (exact): then `b` meets that plane, and so
    // `a`, only in the shared nodes (two triangles sharing an edge: they are not coplanar).
    static bool off_plane(const PlaneSide& a, const std::array<Vec3, 3>& b, unsigned shared_mask) {
        int side = 0;
        for (std::size_t k = 0; k < 3; ++k) {
            if (shared_mask & (1u << k)) continue;
            const int o = a(b[k]);
            if (o == 0 || (side != 0 && o != side)) return false;
            side = o;
        }
        return side != 0;
    }

    static bool meet(const std::array<Vec3, 3>& t,
                     const std::array<int, 3>& tn,
                     const std::array<Vec3, 3>& o,
                     const std::array<int, 3>& on) {
        return meet(t, tn, PlaneSide(t[0], t[1], t[2]), o, on, PlaneSide(o[0], o[1], o[2]));
    }

    // Whether two non-degenerate triangles meet beyond the nodes they share (exact), given their
    // planes. Most pairs are settled by the plane test (the corners of one that it does not
    // share lie strictly on one side of the other's plane) or a floating-point separation test.
    static bool meet(const std::array<Vec3, 3>& t,
                     const std::array<int, 3>& tn,
                     const PlaneSide& tp,
                     const std::array<Vec3, 3>& o,
                     const std::array<int, 3>& on,
                     const PlaneSide& op) {
        int shared = 0, si = -1, sj = -1;
        unsigned tmask = 0, omask = 0;
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                if (tn[static_cast<std::size_t>(i)] == on[static_cast<std::size_t>(j)]) {
                    ++shared;
                    si = i;
                    sj = j;
                    tmask |= 1u << i;
                    omask |= 1u << j;
                }
            }
        }
        if (shared < 3 && (off_plane(tp, o, omask) || off_plane(op, t, tmask))) return false;
        if (shared == 0 && clearly_separated(t.data(), 3, o.data(), 3)) return false;
        if (shared == 1) {
            // They meet beyond the shared node iff an edge opposite it touches the other.
            const Vec3 seg_t[2] = {t[static_cast<std::size_t>((si + 1) % 3)],
                                   t[static_cast<std::size_t>((si + 2) % 3)]};
            const Vec3 seg_o[2] = {o[static_cast<std::size_t>((sj + 1) % 3)],
                                   o[static_cast<std::size_t>((sj + 2) % 3)]};
            if (clearly_separated(seg_t, 2, o.data(), 3) &&
                clearly_separated(seg_o, 2, t.data(), 3)) {
                return false;
            }
        }
        return triangles_meet(t, tn, o, on);
    }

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
                     double delta = std::numeric_limits<double>::infinity()) {
        staged_.clear();
        if (!(tol > 0.0)) return true;
        for (std::size_t t = 0; t < new_tris.size(); ++t) {
            const auto& q = new_tris[t];
            if (!ref_->near_surface(new_surface[t], (q[0] + q[1] + q[2]) / 3.0, tol)) {
                ++rep_.refused_by_deviation;
                return false;
            }
        }
        if (!new_edges_keep_close(old_tris, old_surface, new_tris, new_surface, tol)) {
            ++rep_.refused_by_deviation;
            return false;
        }
        tol_max_ = std::max(tol_max_, tol);
        const double held2 = tol_max_ * tol_max_, tol2 = tol * tol;
        std::vector<Box3> old_boxes(old_tris.size());  // within tol_max_ of each old face
        for (std::size_t t = 0; t < old_tris.size(); ++t) {
            for (const Vec3& q : old_tris[t]) old_boxes[t].extend(q);
            old_boxes[t].inflate(tol_max_);
        }
        std::vector<Box3> new_boxes(new_tris.size());  // within tol of each new face
        for (std::size_t t = 0; t < new_tris.size(); ++t) {
            for (const Vec3& q : new_tris[t]) new_boxes[t].extend(q);
            new_boxes[t].inflate(tol);
        }
        auto d2 = [](const Vec3& q, const std::array<Vec3, 3>& t) {
            return (closest_on_triangle(q, t[0], t[1], t[2]).point - q).sqrnorm();
        };
        std::vector<int> surfaces(old_surface);
        std::sort(surfaces.begin(), surfaces.end());
        surfaces.erase(std::unique(surfaces.begin(), surfaces.end()), surfaces.end());
        bool ok = true;
        for (int sf : surfaces) {
            Box3 box;
            for (std::size_t t = 0; t < old_tris.size(); ++t) {
                if (old_surface[t] != sf) continue;
                for (const Vec3& q : old_tris[t]) box.extend(q);
            }
            box.inflate(tol_max_);
            ref_->for_samples(sf, box, [&](std::uint32_t sample, const Vec3& q) {
                if (!ok) return;
                if (bound_[sample] + delta <= tol) {
                    staged_.emplace_back(sample, bound_[sample] + delta);
                    return;
                }
                // Most samples are close to a new face: that settles them.
                for (std::size_t t = 0; t < new_tris.size(); ++t) {
                    if (new_surface[t] == sf && new_boxes[t].contains(q)) {
                        const double d = d2(q, new_tris[t]);
                        if (d <= tol2) {
                            staged_.emplace_back(sample, std::sqrt(d));
                            return;
                        }
                    }
                }
                double before = std::numeric_limits<double>::infinity();
                for (std::size_t t = 0; t < old_tris.size() && before > tol2; ++t) {
                    if (old_surface[t] == sf && old_boxes[t].contains(q)) {
                        before = std::min(before, d2(q, old_tris[t]));
                    }
                }
                if (before > held2) return;  // faces that do not change hold it
                const double allowed2 = std::max(tol2, before);
                if (allowed2 > tol2) {
                    for (std::size_t t = 0; t < new_tris.size(); ++t) {
                        if (new_surface[t] != sf) continue;
                        const double d = d2(q, new_tris[t]);
                        if (d <= allowed2) {
                            staged_.emplace_back(sample, std::sqrt(d));
                            return;
                        }
                    }
                }
                Box3 near;
                near.extend(q);
                near.inflate(std::sqrt(allowed2));
                const TriMesh& mesh = S(sf).mesh;
                for (std::uint64_t id : index_->query(near)) {
                    if (static_cast<int>(id >> 32) != sf ||
                        std::binary_search(replaced.begin(), replaced.end(), id)) {
                        continue;
                    }
                    const FaceHandle f(static_cast<int>(id & 0xffffffffu));
                    if (mesh.status(f).deleted()) continue;
                    std::array<Vec3, 3> o;
                    int k = 0;
                    for (auto v : mesh.fv_range(f))
                        o[static_cast<std::size_t>(k++)] = mesh.point(v);
                    const double d = d2(q, o);
                    if (d <= allowed2) {
                        staged_.emplace_back(sample, std::sqrt(d));
                        return;
                    }
                }
                ok = false;
            });
            if (!ok) {
                ++rep_.refused_by_deviation;
                staged_.clear();
                return false;
            }
        }
        return true;
    }

    // The new edges of an operation's new faces stay close to the input: every point of an
    // edge on the surface's border (held by one new face; the input may be missing beyond it,
    // as over a notch of a jagged border), proven by walking it (the distance is 1-Lipschitz);
    // an inner new edge at its quarter points. An edge of an old face is not new: it was checked
    // when made.
    bool new_edges_keep_close(const std::vector<std::array<Vec3, 3>>& old_tris,
                              const std::vector<int>& old_surface,
                              const std::vector<std::array<Vec3, 3>>& new_tris,
                              const std::vector<int>& new_surface,
                              double tol) {
        using Edge = NewEdge;
        auto& edges = edge_scratch_;
        edges.clear();
        auto find = [&](const Vec3& a, const Vec3& b, int sf) -> Edge* {
            for (Edge& e : edges) {
                if (e.surface == sf && ((e.a == a && e.b == b) || (e.a == b && e.b == a)))
                    return &e;
            }
            return nullptr;
        };
        for (std::size_t t = 0; t < new_tris.size(); ++t) {
            for (int k = 0; k < 3; ++k) {
                const Vec3& a = new_tris[t][static_cast<std::size_t>(k)];
                const Vec3& b = new_tris[t][static_cast<std::size_t>((k + 1) % 3)];
                if (Edge* e = find(a, b, new_surface[t])) {
                    ++e->faces;
                } else {
                    edges.push_back({a, b, new_surface[t], 1});
                }
            }
        }
        for (std::size_t t = 0; t < old_tris.size(); ++t) {
            for (int k = 0; k < 3; ++k) {
                if (Edge* e =
                        find(old_tris[t][static_cast<std::size_t>(k)],
                             old_tris[t][static_cast<std::size_t>((k + 1) % 3)], old_surface[t])) {
                    e->faces = 0;  // not new
                }
            }
        }
        for (const Edge& e : edges) {
            if (e.faces == 0) continue;
            if (e.faces > 1) {
                for (double t : {0.25, 0.5, 0.75}) {
                    if (!ref_->near_surface(e.surface, e.a + (e.b - e.a) * t, tol)) return false;
                }
                continue;
            }
            // Every point within tol - d of a point at distance d is within tol: walk the edge
            // from one end, each point placed where what is proven ends.
            const double len = (e.b - e.a).norm();
            const int most = 4 * static_cast<int>(std::min(len / tol, 1e4)) + 16;
            double proven = 0.0;
            for (int k = 0;; ++k) {
                const double at = std::min(proven, len);
                const Vec3 x = len > 0.0 ? e.a + (e.b - e.a) * (at / len) : e.a;
                const double d = ref_->distance_below(e.surface, x, tol);
                if (!(d < tol) || k > most) return false;  // too far, or too close to tell
                proven = at + (tol - d);
                if (proven >= len) break;
            }
        }
        return true;
    }

    // Keeps the distance bounds of the samples checked by the last keeps_close() that passed:
    // call once its operation is done.
    void commit_bounds() {
        for (const auto& [id, u] : staged_) bound_[id] = u;
        staged_.clear();
    }

    double deviation_tolerance(double h) const { return p_.max_deviation_rel * h; }

    bool try_collapse(int s, EdgeHandle e) {
        TriMesh& mesh = S(s).mesh;
        const HalfedgeHandle h0 = mesh.halfedge_handle(e, 0), h1 = mesh.halfedge_handle(e, 1);
        const VertexHandle va = mesh.from_vertex_handle(h0), vb = mesh.to_vertex_handle(h0);
        const bool ca = is_corner(s, va), cb = is_corner(s, vb);
        const bool fa = ca || is_feature_vertex(s, va), fb = cb || is_feature_vertex(s, vb);
        const bool on_curve = is_feature_edge(s, e);
        std::vector<Candidate> cand;
        const Vec3 pa = mesh.point(va), pb = mesh.point(vb);
        if (!fa && !fb) {
            cand.push_back({h0, pb});
            cand.push_back({h1, pa});
            const Vec3 mid = ref_->onto_surface(s, 0.5 * (pa + pb));
            cand.push_back({h0, mid});
            // In a fold the surface between the ends may hold only toward one of them.
            cand.push_back({h0, ref_->onto_surface(s, 0.75 * pa + 0.25 * pb)});
            cand.push_back({h0, ref_->onto_surface(s, 0.25 * pa + 0.75 * pb)});
        } else if (!fa) {
            cand.push_back({h0, pb});  // toward the feature node
        } else if (!fb) {
            cand.push_back({h1, pa});
        } else {
            // Both on features: only along a curve, between consecutive nodes of it.
            if (!on_curve || curve(s, e) == 0 || (ca && cb)) return false;
            if (ca) {
                cand.push_back({h1, pa});
            } else if (cb) {
                cand.push_back({h0, pb});
            } else {
                cand.push_back({h0, pb});
                cand.push_back({h1, pa});
                cand.push_back(
                    {h0, ref_->onto_curve(curve(s, e), 0.5 * (pa + pb), (pa - pb).norm())});
            }
        }
        const double h_target = 0.5 * (spacing(s, va) + spacing(s, vb));
        double best = -1.0;
        std::size_t best_i = 0;
        std::vector<std::pair<double, std::size_t>> ranked;
        for (std::size_t i = 0; i < cand.size(); ++i) {
            if (!can_collapse(m_, s, cand[i].h)) continue;
            // Bound the valence of the merged node: huge fans make bad triangles and make every
            // later check on them slow.
            const VertexHandle vf = mesh.from_vertex_handle(cand[i].h),
                               vt = mesh.to_vertex_handle(cand[i].h);
            if (mesh.valence(vf) + mesh.valence(vt) > kMaxValence + 3 &&
                mesh.valence(vf) + mesh.valence(vt) - 3 > mesh.valence(vt)) {
                continue;
            }
            const int from = node(s, mesh.from_vertex_handle(cand[i].h));
            const int to = node(s, mesh.to_vertex_handle(cand[i].h));
            const double q = evaluate_collapse(from, to, cand[i].pos, h_target, false);
            if (q >= 0.0) ranked.emplace_back(q, i);
        }
        // The costly intersection check only for the best candidates, best first.
        std::sort(ranked.begin(), ranked.end(), [](const auto& x, const auto& y) {
            return x.first > y.first || (x.first == y.first && x.second < y.second);
        });
        for (const auto& [q, i] : ranked) {
            const int from = node(s, mesh.from_vertex_handle(cand[i].h));
            const int to = node(s, mesh.to_vertex_handle(cand[i].h));
            if (evaluate_collapse(from, to, cand[i].pos, h_target, true) >= 0.0) {
                best = q;
                best_i = i;
                break;
            }
        }
        if (best < 0.0) {
            ++rep_.refused_collapses;
            staged_.clear();
            return false;
        }
        const Candidate c = cand[best_i];
        const int to = node(s, mesh.to_vertex_handle(c.h));
        // Faces that disappear leave the search tree.
        const int from = node(s, mesh.from_vertex_handle(c.h));
        for (const auto& [fs, f] : faces_around(from, to)) {
            index_->remove(face_key(fs, f));
        }
        collapse_edge(m_, s, c.h, c.pos);
        commit_bounds();
        ++rep_.collapses;
        for (const NodeRef& r : m_.links.occurrences(to)) {
            for (auto f : S(r.surface).mesh.vf_range(r.vertex)) store(r.surface, f);
        }
        audit("collapse", {to});
        return true;
    }

    void collapse_pass() {
        std::vector<std::tuple<double, int, int>> items;
        for_each_edge([&](int s, EdgeHandle e) {
            const double l = nlen(s, e);
            if (l < kLo) items.emplace_back(l, s, e.idx());
        });
        std::sort(items.begin(), items.end());
        for (const auto& [l0, s, ei] : items) {
            const EdgeHandle e(ei);
            if (S(s).mesh.status(e).deleted()) continue;
            if (nlen(s, e) >= kLo) continue;
            try_collapse(s, e);
        }
    }

    // -- flips -----------------------------------------------------------------------------
    int valence_target(int s, VertexHandle v) {
        return S(s).mesh.is_boundary(v) || is_feature_vertex(s, v) ? 4 : 6;
    }

    void flip_pass(bool valence) {
        for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
            const int s = static_cast<int>(si);
            TriMesh& mesh = S(s).mesh;
            for (auto e : mesh.edges()) {
                if (!can_flip(m_, s, e)) continue;
                auto h = mesh.halfedge_handle(e, 0);
                const VertexHandle a = mesh.from_vertex_handle(h), b = mesh.to_vertex_handle(h);
                const VertexHandle c = mesh.to_vertex_handle(mesh.next_halfedge_handle(h));
                const VertexHandle d = mesh.to_vertex_handle(
                    mesh.next_halfedge_handle(mesh.opposite_halfedge_handle(h)));
                const Vec3 pa = mesh.point(a), pb = mesh.point(b), pc = mesh.point(c),
                           pd = mesh.point(d);
                // Before: (a, b, c) and (b, a, d); after: (c, d, b)... oriented as (a, d, c), (b,
                // c, d).
                const Vec3 n0 = unit_normal(pa, pb, pc), n1 = unit_normal(pb, pa, pd);
                const Vec3 m0 = unit_normal(pa, pd, pc), m1 = unit_normal(pb, pc, pd);
                if (m0.sqrnorm() == 0.0 || m1.sqrnorm() == 0.0) continue;
                // Geometric approximation first: the new pair must stay as flat as the old one
                // and must not turn away from it.
                const double flat_old = OpenMesh::dot(n0, n1), flat_new = OpenMesh::dot(m0, m1);
                const Vec3 navg = (n0 + n1).normalized();
                if (OpenMesh::dot(m0, navg) < cos_normal_ || OpenMesh::dot(m1, navg) < cos_normal_)
                    continue;
                if (flat_new < std::min(flat_old, 0.985)) continue;  // ~10 degrees
                const double q_old = std::min(min_angle_deg(pa, pb, pc), min_angle_deg(pb, pa, pd));
                const double q_new = std::min(min_angle_deg(pa, pd, pc), min_angle_deg(pb, pc, pd));
                bool do_flip = q_new > q_old + 1e-6 && !valence;
                if (valence) {
                    // Valence minus target at each corner (each computed once: valence walks
                    // the fan).
                    const std::array<int, 4> off = {
                        static_cast<int>(mesh.valence(a)) - valence_target(s, a),
                        static_cast<int>(mesh.valence(b)) - valence_target(s, b),
                        static_cast<int>(mesh.valence(c)) - valence_target(s, c),
                        static_cast<int>(mesh.valence(d)) - valence_target(s, d)};
                    auto sq = [](int x) { return x * x; };
                    const int before = sq(off[0]) + sq(off[1]) + sq(off[2]) + sq(off[3]);
                    const int after =
                        sq(off[0] - 1) + sq(off[1] - 1) + sq(off[2] + 1) + sq(off[3] + 1);
                    do_flip = (after < before && q_new >= 0.9 * q_old) ||
                              (after <= before && q_new > q_old + 1e-6);
                }
                if (!do_flip) continue;
                {
                    const FaceHandle f0 = mesh.face_handle(h),
                                     f1 = mesh.face_handle(mesh.opposite_halfedge_handle(h));
                    std::vector<std::uint64_t> replaced = {face_key(s, f0), face_key(s, f1)};
                    std::sort(replaced.begin(), replaced.end());
                    const double hh =
                        0.25 * (spacing(s, a) + spacing(s, b) + spacing(s, c) + spacing(s, d));
                    if (!keeps_close({{pa, pb, pc}, {pb, pa, pd}}, {s, s},
                                     {{pa, pd, pc}, {pb, pc, pd}}, {s, s}, replaced,
                                     deviation_tolerance(hh))) {
                        continue;
                    }
                    // A flip changes the surface's shape where the pair is not flat: the new
                    // pair may cross a surface running close by.
                    if (p_.check_intersections &&
                        intersects({{pa, pd, pc}, {pb, pc, pd}},
                                   {{{node(s, a), node(s, d), node(s, c)}},
                                    {{node(s, b), node(s, c), node(s, d)}}},
                                   {s, s}, {{pa, pb, pc}, {pb, pa, pd}},
                                   {{{node(s, a), node(s, b), node(s, c)}},
                                    {{node(s, b), node(s, a), node(s, d)}}},
                                   replaced)) {
                        refused_by_intersection("flip");
                        staged_.clear();
                        continue;
                    }
                }
                flip_edge(m_, s, e);
                commit_bounds();
                ++rep_.flips;
                for (int k = 0; k < 2; ++k) {
                    store(s, mesh.face_handle(mesh.halfedge_handle(e, static_cast<unsigned>(k))));
                }
                audit("flip", {node(s, c)});
            }
        }
    }

    // -- smoothing -------------------------------------------------------------------------
    void smooth_pass() {
        std::set<int> done;
        for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
            const int s = static_cast<int>(si);
            TriMesh& mesh = S(s).mesh;
            for (auto v : mesh.vertices()) {
                if (is_corner(s, v)) continue;
                const int nd = node(s, v);
                if (m_.links.is_linked(nd) && !done.insert(nd).second) continue;
                const Vec3 p = mesh.point(v);
                Vec3 target;
                bool feature = is_feature_vertex(s, v);
                int c = 0;
                std::vector<Vec3> nb;
                if (feature) {
                    // Along the curve: halfway between the two neighbours on the same curve.
                    for (auto h : mesh.voh_range(v)) {
                        if (is_feature_edge(s, h.edge()) && curve(s, h.edge()) > 0) {
                            if (c == 0) c = curve(s, h.edge());
                            if (curve(s, h.edge()) == c) nb.push_back(mesh.point(h.to()));
                        }
                    }
                    if (nb.size() != 2) continue;
                    target = 0.5 * (nb[0] + nb[1]);
                } else {
                    // Spring analogy in the tangent plane: the area-weighted centroid of the
                    // neighbouring triangles.
                    Vec3 acc(0.0), n(0.0);
                    double area = 0.0;
                    for (auto f : mesh.vf_range(v)) {
                        auto it = mesh.cfv_iter(f);
                        const Vec3 a = mesh.point(*it), b = mesh.point(*++it),
                                   cc = mesh.point(*++it);
                        const Vec3 cr = OpenMesh::cross(b - a, cc - a);
                        const double w = cr.norm();
                        acc += w * (a + b + cc) / 3.0;
                        area += w;
                        n += cr;
                    }
                    if (area <= 0.0 || n.norm() == 0.0) continue;
                    n.normalize();
                    target = acc / area;
                    target -= OpenMesh::dot(target - p, n) * n;  // stay in the tangent plane
                }
                Vec3 q = p + p_.relaxation * (target - p);
                bool ok = false;
                // Moves of less than 1% of the spacing do not change the triangles' quality
                // and would only cost their checks.
                if ((q - p).norm() >= 0.01 * spacing(s, v)) {
                    const double radius = (q - p).norm() + 1e-12;
                    q = c > 0 ? ref_->onto_curve(c, q, radius) : ref_->onto_surface(s, q);
                    // A curve node with a short or long edge: the move along the curve may also
                    // be made for the lengths.
                    ok = (q - p).sqrnorm() > 0.0 &&
                         move_improves(nd, q, feature ? Accept::angle_or_lengths : Accept::angle);
                }
                if (!ok && !feature) ok = spring_move(s, v, q);
                if (!ok && feature && c > 0) ok = curve_angle_move(nd, c, p, nb[0], nb[1], q);
                if (!ok) continue;
                move_node(m_, nd, q);
                commit_bounds();
                touch_node(nd);
                ++rep_.moves;
                audit("move", {nd});
            }
        }
    }

    // The smallest angle of each face around node nd, on every surface it belongs to, with the
    // node at q; ascending, each at most kGoodAngle (angles above it are all good).
    void angles_around(int nd, const Vec3& q, std::vector<double>& out) {
        out.clear();
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            const TriMesh& mesh = S(r.surface).mesh;
            for (auto f : mesh.vf_range(r.vertex)) {
                std::array<Vec3, 3> n;
                int k = 0;
                for (auto w : mesh.fv_range(f)) {
                    n[static_cast<std::size_t>(k++)] = w == r.vertex ? q : mesh.point(w);
                }
                out.push_back(std::min(min_angle_deg(n[0], n[1], n[2]), kGoodAngle));
            }
        }
        std::sort(out.begin(), out.end());
    }

    // Whether the angles `a` are better than `b` (both from angles_around, the same faces): the
    // first that differs by more than 0.1 deg is larger.
    static bool better_angles(const std::vector<double>& a, const std::vector<double>& b) {
        for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
            if (a[i] > b[i] + 0.1) return true;
            if (a[i] < b[i] - 0.1) return false;
        }
        return false;
    }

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
    bool curve_angle_move(int nd, int c, const Vec3& p, const Vec3& a, const Vec3& b, Vec3& q) {
        std::vector<double>& now = angles_now_;
        angles_around(nd, p, now);
        if (now.empty() || now.front() >= kGoodAngle) return false;
        const double la = (a - p).norm(), lb = (b - p).norm(), total = la + lb;
        if (!(la > 0.0 && lb > 0.0)) return false;
        double h = 0.0;
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            h = std::max(h, spacing(r.surface, r.vertex));
        }
        if (!(h > 0.0)) return false;
        std::vector<double>& best = angles_best_;
        std::vector<double>& cand = angles_cand_;
        best = now;
        bool found = false;
        constexpr int kSteps = 16;
        for (int i = 1; i < kSteps; ++i) {
            // A point at arc length share i/kSteps from a along a-p-b, onto the input curve.
            const double t = total * i / kSteps;
            Vec3 x = t <= la ? a + (p - a) * (t / la) : p + (b - p) * ((t - la) / lb);
            if ((x - p).norm() < 0.01 * h) continue;
            x = ref_->onto_curve(c, x, (x - p).norm() + 1e-12);
            const double ea = (x - a).norm() / h, eb = (x - b).norm() / h;
            const double pa = la / h, pb = lb / h;
            // No curve edge pushed out of the band (or further out than it is).
            if ((ea < kLo && ea < pa) || (eb < kLo && eb < pb) || (ea > kHi && ea > pa) ||
                (eb > kHi && eb > pb))
                continue;
            angles_around(nd, x, cand);
            if (cand.front() >= now.front() - 1e-9 && better_angles(cand, best)) {
                best.swap(cand);
                q = x;
                found = true;
            }
        }
        return found && (q - p).sqrnorm() > 0.0 && move_improves(nd, q, Accept::angle);
    }

    // A node with an edge out of the band [kLo, kHi]: springs whose rest length is the spacing
    // pull it toward the position where its edges have that length. The move is kept when it
    // brings edges into the band without making a triangle poor (see move_improves).
    bool spring_move(int s, VertexHandle v, Vec3& q) {
        const TriMesh& mesh = S(s).mesh;
        const Vec3 p = mesh.point(v);
        if (edges_out_of_band(s, v, p) == 0) return false;
        Vec3 force(0.0), n(0.0);
        int k = 0;
        for (auto h : mesh.voh_range(v)) {
            const Vec3 d = mesh.point(h.to()) - p;
            const double l = d.norm(), hr = 0.5 * (spacing(s, v) + spacing(s, h.to()));
            if (l == 0.0) return false;
            force += ((l - hr) / l) * d;
            ++k;
        }
        if (k == 0) return false;
        for (auto f : mesh.vf_range(v)) n += mesh.calc_face_normal(f);
        if (n.norm() == 0.0) return false;
        n.normalize();
        Vec3 t = p + force / static_cast<double>(k);
        t -= OpenMesh::dot(t - p, n) * n;
        if ((t - p).norm() < 0.01 * spacing(s, v)) return false;
        q = ref_->onto_surface(s, t);
        return (q - p).sqrnorm() > 0.0 && move_improves(node(s, v), q, Accept::lengths);
    }

    // How many edges of node v of surface s would be out of the band with v at `at`.
    int edges_out_of_band(int s, VertexHandle v, const Vec3& at) {
        const TriMesh& mesh = S(s).mesh;
        int out = 0;
        for (auto h : mesh.voh_range(v)) {
            const double l =
                (mesh.point(h.to()) - at).norm() / (0.5 * (spacing(s, v) + spacing(s, h.to())));
            out += l < kLo || l > kHi;
        }
        return out;
    }

    // What a move must improve: the smallest angle around the node (it may not get worse), or
    // the edge lengths (fewer edges of the node out of the band; nodes of one surface only; the
    // smallest angle may then drop to kGoodAngle), or either.
    enum class Accept { angle, lengths, angle_or_lengths };

    // The move of node `nd` to q is accepted when no face turns by more than the limit, it
    // improves what `accept` asks, and it passes the Hausdorff guard and the intersection check.
    bool move_improves(int nd, const Vec3& q, Accept accept = Accept::angle) {
        bool lengths = false;  // the move brings edges into the band
        if (accept != Accept::angle) {
            const auto& refs = m_.links.occurrences(nd);
            if (refs.size() == 1) {
                const int s = refs[0].surface;
                const VertexHandle v = refs[0].vertex;
                lengths = edges_out_of_band(s, v, q) < edges_out_of_band(s, v, S(s).mesh.point(v));
            }
            if (!lengths && accept == Accept::lengths) return false;
        }
        double before = 180.0, after = 180.0;
        std::vector<std::array<Vec3, 3>> new_tris, old_tris;
        std::vector<std::array<int, 3>> new_nodes;
        std::vector<int> new_surface;
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            const TriMesh& mesh = S(r.surface).mesh;
            for (auto f : mesh.vf_range(r.vertex)) {
                std::array<Vec3, 3> o, n;
                int k = 0;
                for (auto w : mesh.fv_range(f)) {
                    o[static_cast<std::size_t>(k)] = mesh.point(w);
                    n[static_cast<std::size_t>(k)] = w == r.vertex ? q : mesh.point(w);
                    ++k;
                }
                const Vec3 no = unit_normal(o[0], o[1], o[2]), nn = unit_normal(n[0], n[1], n[2]);
                if (nn.sqrnorm() == 0.0 ||
                    (no.sqrnorm() > 0.0 && OpenMesh::dot(no, nn) < cos_normal_))
                    return false;
                before = std::min(before, min_angle_deg(o[0], o[1], o[2]));
                after = std::min(after, min_angle_deg(n[0], n[1], n[2]));
                std::array<int, 3> nn_ids;
                k = 0;
                for (auto w : mesh.fv_range(f))
                    nn_ids[static_cast<std::size_t>(k++)] = node(r.surface, w);
                old_tris.push_back(o);
                new_tris.push_back(n);
                new_nodes.push_back(nn_ids);
                new_surface.push_back(r.surface);
            }
        }
        const bool angle_ok = accept != Accept::lengths && after >= before - 1e-9;
        if (!angle_ok && !(lengths && after >= std::min(before, kGoodAngle) - 1e-9)) return false;
        std::vector<std::uint64_t> replaced;
        double h = 0.0;
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            for (auto f : S(r.surface).mesh.vf_range(r.vertex)) {
                replaced.push_back(face_key(r.surface, f));
            }
            h = std::max(h, spacing(r.surface, r.vertex));
        }
        std::sort(replaced.begin(), replaced.end());
        const auto& refs = m_.links.occurrences(nd);
        const double moved = refs.empty()
                                 ? std::numeric_limits<double>::infinity()
                                 : (S(refs[0].surface).mesh.point(refs[0].vertex) - q).norm();
        if (!keeps_close(old_tris, new_surface, new_tris, new_surface, replaced,
                         deviation_tolerance(h), moved)) {
            return false;
        }
        if (p_.check_intersections &&
            intersects(new_tris, new_nodes, new_surface, old_tris, new_nodes, replaced)) {
            refused_by_intersection("move");
            staged_.clear();  // the bounds staged by keeps_close are not for an executed move
            return false;
        }
        return true;
    }

    Model& m_;
    const RemeshParams& p_;
    RemeshReport& rep_;
    const ProgressFn& progress_;
    SizingField field_;
    double cos_normal_;
    std::unique_ptr<Reference> ref_;
    std::unique_ptr<BoxIndex> index_;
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

// The triangles of the result below 10 degrees, each with the reason it stays (see
// RemeshReport::PoorTriangle): checked from the triangle and the curves alone.
void classify_poor_triangles(const Model& model, RemeshReport& rep) {
    constexpr double kPoor = 10.0;
    constexpr std::size_t kExamples = 20;
    const double deg = 180.0 / std::numbers::pi;
    for (const Surface& s : model.surfaces) {
        const TriMesh& mesh = s.mesh;
        for (auto f : mesh.faces()) {
            std::array<Vec3, 3> p;
            std::array<VertexHandle, 3> v;
            int k = 0;
            for (auto w : mesh.fv_range(f)) {
                v[static_cast<std::size_t>(k)] = w;
                p[static_cast<std::size_t>(k++)] = mesh.point(w);
            }
            const double angle = min_angle_deg(p[0], p[1], p[2]);
            if (!(angle < kPoor)) continue;
            RemeshReport::PoorTriangle t;
            t.surface = s.name;
            t.at = (p[0] + p[1] + p[2]) / 3.0;
            t.min_angle_deg = angle;
            t.reason = "not_forced";
            double h = 0.0;
            for (auto w : v) h = std::max(h, mesh.property(s.prop.spacing, w));
            const double lo = kLo * h;  // the shortest edge in the band
            auto flags = [&](VertexHandle w) { return mesh.property(s.prop.vertex_flags, w); };
            auto on_curve = [&](VertexHandle w) {
                return (flags(w) & (kVertexCorner | kVertexRidge)) != 0 ||
                       model.links.is_linked(mesh.property(s.prop.node, w));
            };
            const double area2 = OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
            auto feature_edge = [&](HalfedgeHandle he) {
                return (mesh.property(s.prop.edge_flags, mesh.edge_handle(he)) &
                        (kEdgeRidge | kEdgeCurve | kEdgeBoundary)) != 0;
            };
            // The smallest angle at a corner between two feature edges: the face alone fills the
            // sector between two curves meeting there, so that angle is the input's.
            for (auto he : mesh.fh_range(f)) {
                const HalfedgeHandle next = mesh.next_halfedge_handle(he);
                const VertexHandle o = mesh.to_vertex_handle(he);  // between he and next
                const Vec3 u = mesh.point(mesh.from_vertex_handle(he)) - mesh.point(o);
                const Vec3 w = mesh.point(mesh.to_vertex_handle(next)) - mesh.point(o);
                const double at =
                    std::atan2(OpenMesh::cross(u, w).norm(), OpenMesh::dot(u, w)) * deg;
                if ((flags(o) & kVertexCorner) && feature_edge(he) && feature_edge(next) &&
                    at <= angle + 1e-9) {
                    t.reason = "sharp_corner", t.best_angle_deg = at;
                }
            }
            for (auto he : mesh.fh_range(f)) {
                if (t.reason != "not_forced") break;
                if (!feature_edge(he)) continue;
                const EdgeHandle e = mesh.edge_handle(he);
                const VertexHandle a = mesh.from_vertex_handle(he), b = mesh.to_vertex_handle(he);
                const VertexHandle c = mesh.to_vertex_handle(mesh.next_halfedge_handle(he));
                const double len = (mesh.point(b) - mesh.point(a)).norm();
                if (!(len > 0.0) || !(h > 0.0)) continue;
                const bool corners = (flags(a) & kVertexCorner) && (flags(b) & kVertexCorner);
                const bool shortest = len <= (mesh.point(c) - mesh.point(a)).norm() &&
                                      len <= (mesh.point(c) - mesh.point(b)).norm();
                if (corners && shortest && len < 2.0 * lo) {
                    const double best = 2.0 * std::asin(len / (2.0 * lo)) * deg;
                    if (best < kPoor) {
                        t.reason = "short_curve", t.width = len, t.best_angle_deg = best;
                        break;
                    }
                }
                // The apex on another curve: the strip between the two.
                const int ce = mesh.property(s.prop.curve, e);
                bool other = on_curve(c);
                if (other && ce > 0) {
                    for (auto h2 : mesh.voh_range(c)) {
                        const EdgeHandle e2 = mesh.edge_handle(h2);
                        if (mesh.property(s.prop.curve, e2) == ce) other = false;  // the same
                    }
                }
                if (other) {
                    const double width = area2 / len;
                    const double best = std::atan(2.0 * width / lo) * deg;
                    if (best < kPoor) {
                        t.reason = "close_curves", t.width = width, t.best_angle_deg = best;
                        break;
                    }
                }
            }
            ++rep.below_10_by_reason[t.reason];
            rep.below_10_examples.push_back(t);
        }
    }
    std::stable_sort(
        rep.below_10_examples.begin(), rep.below_10_examples.end(),
        [](const auto& x, const auto& y) { return x.min_angle_deg < y.min_angle_deg; });
    if (rep.below_10_examples.size() > kExamples) rep.below_10_examples.resize(kExamples);
}

}  // namespace

RemeshReport remesh(Model& model, const RemeshParams& params, const ProgressFn& progress) {
    validate(params);
    const auto t0 = std::chrono::steady_clock::now();
    RemeshReport rep;
    rep.input_triangles = model.face_count();
    const Model input = model;
    // Crossings are counted exactly on the whole model before and after: the operators refuse
    // to make new ones, and this count, not their bookkeeping, says whether they did.
    std::set<std::pair<int, int>> crossing;
    const auto input_pairs = self_intersecting_face_pairs(input);
    for (const auto& q : input_pairs) {
        crossing.emplace(static_cast<int>(std::min(q[0], q[2])),
                         static_cast<int>(std::max(q[0], q[2])));
    }
    rep.input_self_intersecting_pairs = input_pairs.size();
    Remesher r(model, params, rep, progress, crossing);
    r.run();
    model.garbage_collection();
    GM_EXPENSIVE_CHECK(model_violations(model).empty());
    const auto output_pairs = self_intersecting_face_pairs(model);
    rep.self_intersecting_pairs = output_pairs.size();
    for (const auto& q : output_pairs) {
        const int a = static_cast<int>(std::min(q[0], q[2])),
                  b = static_cast<int>(std::max(q[0], q[2]));
        if (crossing.count({a, b})) continue;
        ++rep.new_crossing_pairs;
        if (rep.new_crossing_examples.size() < 5) {
            const Surface& sa = model.surfaces[q[0]];
            Vec3 c(0.0);
            for (auto v : sa.mesh.fv_range(FaceHandle(static_cast<int>(q[1]))))
                c += sa.mesh.point(v) / 3.0;
            char where[128];
            std::snprintf(where, sizeof where, "(%.3f, %.3f, %.3f)", c[0], c[1], c[2]);
            rep.new_crossing_examples.push_back("surface '" + sa.name + "' triangle " +
                                                std::to_string(q[1]) + " intersects surface '" +
                                                model.surfaces[q[2]].name + "' triangle " +
                                                std::to_string(q[3]) + " near " + where);
        }
    }
    if (rep.new_crossing_pairs > 0) {
        rep.warnings.push_back(std::to_string(rep.new_crossing_pairs) +
                               " intersecting triangle pairs between surfaces that did not "
                               "intersect in the input, e.g. " +
                               rep.new_crossing_examples.front());
    } else if (rep.self_intersecting_pairs > rep.input_self_intersecting_pairs) {
        // Only surfaces that crossed in the input cross here, but in more triangle pairs (finer
        // triangles along the same crossing, or a crossing that moved): said, not hidden.
        rep.warnings.push_back(
            std::to_string(rep.self_intersecting_pairs) +
            " intersecting triangle pairs, more than the input's " +
            std::to_string(rep.input_self_intersecting_pairs) +
            " (all between surfaces that already crossed in the input: run gm-intersect to make "
            "them conform)");
    }
    rep.output_triangles = model.face_count();
    // Triangles below 15 degrees: forced by a boundary, ridge or corner (a node of the face lies
    // on one), or in the interior where nothing forces them.
    for (const Surface& s : model.surfaces) {
        for (auto f : s.mesh.faces()) {
            std::array<Vec3, 3> p;
            bool at_feature = false;
            int k = 0;
            for (auto v : s.mesh.fv_range(f)) {
                p[static_cast<std::size_t>(k++)] = s.mesh.point(v);
                at_feature =
                    at_feature ||
                    (s.mesh.property(s.prop.vertex_flags, v) & (kVertexCorner | kVertexRidge)) ||
                    model.links.is_linked(s.mesh.property(s.prop.node, v));
            }
            if (min_angle_deg(p[0], p[1], p[2]) < 15.0) {
                ++(at_feature ? rep.below_15_at_features : rep.below_15_interior);
            }
        }
    }
    classify_poor_triangles(model, rep);
    rep.seconds_total = seconds_since(t0);
    rep.hausdorff = hausdorff_distance(input, model);
    return rep;
}

}  // namespace geomesh
