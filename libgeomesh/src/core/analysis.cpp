#include "geomesh/core/analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <queue>
#include <set>
#include <unordered_map>

#include "geomesh/core/error.h"
#include "geomesh/core/links.h"

namespace geomesh {

namespace {

Vec3 face_area_normal(const TriMesh& m, FaceHandle f) {
    auto it = m.cfv_iter(f);
    const Vec3& a = m.point(*it);
    const Vec3& b = m.point(*++it);
    const Vec3& c = m.point(*++it);
    return OpenMesh::cross(b - a, c - a);  // twice the area, along the normal
}

// A face with an angle under 5 degrees: its normal says little about the surface.
bool is_sliver(const TriMesh& m, FaceHandle f) {
    auto it = m.cfv_iter(f);
    const Vec3 a = m.point(*it), b = m.point(*++it), c = m.point(*++it);
    const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
    const double twice_area = OpenMesh::cross(b - a, c - a).norm();
    // sin(angle at a corner) = 2 area / (product of its two edges); the smallest angle is
    // opposite the shortest edge, between the two longest.
    const double longest2 = std::max({ab * bc, bc * ca, ca * ab});
    return longest2 <= 0.0 ||
           twice_area / longest2 < std::sin(5.0 * 3.14159265358979323846 / 180.0);
}

double angle_between(const Vec3& u, const Vec3& v) {
    const double nu = u.norm(), nv = v.norm();
    if (nu == 0.0 || nv == 0.0) {
        return 0.0;
    }
    const double c = std::clamp(OpenMesh::dot(u, v) / (nu * nv), -1.0, 1.0);
    return std::acos(c) * 180.0 / std::numbers::pi;
}

constexpr std::uint8_t kFeatureEdge = kEdgeRidge | kEdgeCurve | kEdgeBoundary;

}  // namespace

void validate(const FeatureParams& params) {
    if (!(params.ridge_angle_deg >= 0.0 && params.ridge_angle_deg < 180.0)) {
        throw InvalidInput("ridge_angle_deg must be in [0, 180), got " +
                           std::to_string(params.ridge_angle_deg));
    }
    if (!(params.corner_angle_deg >= 0.0 && params.corner_angle_deg < 180.0)) {
        throw InvalidInput("corner_angle_deg must be in [0, 180), got " +
                           std::to_string(params.corner_angle_deg));
    }
}

OrientationResult orient_triangles(std::vector<std::array<int, 3>>& triangles) {
    OrientationResult result;
    const std::size_t n = triangles.size();
    if (3 * n >= std::numeric_limits<std::uint32_t>::max()) {
        throw InvalidInput("more than " +
                           std::to_string(std::numeric_limits<std::uint32_t>::max() / 3) +
                           " triangles in one surface");
    }
    // The triangles' edges grouped by their smaller node (counting sort: no hashing, no
    // allocation per edge), then by the larger one; an edge held by exactly two triangles links
    // their slots. link[3 t + k] = 3 u + j: edge k of triangle t is edge j of triangle u.
    int max_node = -1;
    for (const auto& t : triangles) max_node = std::max({max_node, t[0], t[1], t[2]});
    const std::size_t nodes = static_cast<std::size_t>(max_node + 1);
    std::vector<std::size_t> first_slot(nodes + 1, 0);
    for (const auto& t : triangles) {
        for (int k = 0; k < 3; ++k) {
            const int a = t[static_cast<std::size_t>(k)],
                      b = t[static_cast<std::size_t>((k + 1) % 3)];
            if (a >= 0 && b >= 0) ++first_slot[static_cast<std::size_t>(std::min(a, b)) + 1];
        }
    }
    for (std::size_t v = 0; v < nodes; ++v) first_slot[v + 1] += first_slot[v];
    // (larger node, 3 t + k): 8 bytes an edge side (3 n fits in 32 bits: checked above).
    std::vector<std::pair<int, std::uint32_t>> slots(first_slot[nodes]);
    {
        std::vector<std::size_t> fill(first_slot.begin(), first_slot.end() - 1);
        for (std::size_t t = 0; t < n; ++t) {
            for (int k = 0; k < 3; ++k) {
                const int a = triangles[t][static_cast<std::size_t>(k)];
                const int b = triangles[t][static_cast<std::size_t>((k + 1) % 3)];
                if (a < 0 || b < 0) continue;
                slots[fill[static_cast<std::size_t>(std::min(a, b))]++] = {
                    std::max(a, b),
                    static_cast<std::uint32_t>(3 * t + static_cast<std::size_t>(k))};
            }
        }
    }
    constexpr std::uint32_t kNone = ~std::uint32_t(0);
    std::vector<std::uint32_t> link(3 * n, kNone);
    for (std::size_t v = 0; v < nodes; ++v) {
        const auto first = slots.begin() + static_cast<std::ptrdiff_t>(first_slot[v]);
        const auto last = slots.begin() + static_cast<std::ptrdiff_t>(first_slot[v + 1]);
        std::sort(first, last);
        for (auto it = first; it != last;) {
            auto end = it;
            while (end != last && end->first == it->first) ++end;
            if (end - it == 2) {  // open or non-manifold edges do not propagate
                link[it->second] = (it + 1)->second;
                link[(it + 1)->second] = it->second;
            }
            it = end;
        }
    }
    std::vector<int> parity(n, -1);
    std::vector<std::size_t> component;
    for (std::size_t start = 0; start < n; ++start) {
        if (parity[start] >= 0) {
            continue;
        }
        ++result.components;
        bool orientable = true;
        component.clear();
        std::queue<std::size_t> queue;
        parity[start] = 0;
        queue.push(start);
        while (!queue.empty()) {
            const std::size_t t = queue.front();
            queue.pop();
            component.push_back(t);
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t l = link[3 * t + static_cast<std::size_t>(k)];
                if (l == kNone || l / 3 == t) {
                    continue;
                }
                const std::size_t o = l;
                const std::size_t u = o / 3;
                const auto j = static_cast<std::size_t>(o % 3);
                const int a = triangles[t][static_cast<std::size_t>(k)];
                const int b = triangles[t][static_cast<std::size_t>((k + 1) % 3)];
                const int dir_t = a < b ? 0 : 1;
                // Direction of the other triangle's edge as it was given (the triangles are
                // only swapped after the traversal).
                const int dir_u = triangles[u][j] < triangles[u][(j + 1) % 3] ? 0 : 1;
                const int want = dir_u ^ dir_t ^ parity[t] ^ 1;
                if (parity[u] < 0) {
                    parity[u] = want;
                    queue.push(u);
                } else if (parity[u] != want) {
                    orientable = false;
                }
            }
        }
        std::size_t flipped = 0;
        for (std::size_t t : component) {
            flipped += static_cast<std::size_t>(parity[t]);
        }
        const bool invert = 2 * flipped > component.size();
        for (std::size_t t : component) {
            if ((parity[t] == 1) != invert) {
                std::swap(triangles[t][1], triangles[t][2]);
                ++result.flipped;
            }
        }
        if (!orientable) {
            ++result.non_orientable;
        }
    }
    return result;
}

double menger_curvature(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
    const double denom = ab * bc * ca;
    if (denom == 0.0) {
        return 0.0;
    }
    return 2.0 * OpenMesh::cross(b - a, c - a).norm() / denom;
}

Vec3 vertex_normal(const Model& model, int s, VertexHandle v) {
    const TriMesh& m = model.surfaces[static_cast<std::size_t>(s)].mesh;
    Vec3 n(0.0);
    for (auto f : m.vf_range(v)) {
        n += face_area_normal(m, f);
    }
    const double len = n.norm();
    return len > 0.0 ? n / len : n;
}

Vec3 boundary_tangent_normal(const Model& model, int s, VertexHandle v) {
    const TriMesh& m = model.surfaces[static_cast<std::size_t>(s)].mesh;
    Vec3 sum(0.0);
    for (auto h : m.voh_range(v)) {
        // Boundary edges at v, seen from their face side g (face on the left of g).
        for (auto g : {h, h.opp()}) {
            if (!g.is_boundary() && g.opp().is_boundary()) {
                const Vec3 d = m.point(g.to()) - m.point(g.from());
                Vec3 n = face_area_normal(m, g.face());
                const double nl = n.norm();
                if (nl > 0.0) {
                    n /= nl;
                }
                sum += OpenMesh::cross(d, n);  // outward, weighted by the edge length
            }
        }
    }
    const double len = sum.norm();
    return len > 0.0 ? sum / len : sum;
}

std::vector<Vec3> multi_normals(const Model& model, int s, VertexHandle v) {
    const Surface& surf = model.surfaces[static_cast<std::size_t>(s)];
    const TriMesh& m = surf.mesh;
    std::vector<HalfedgeHandle> out;
    for (auto h : m.voh_range(v)) {
        out.push_back(h);
    }
    if (out.empty()) {
        return {};
    }
    auto is_cut = [&](HalfedgeHandle h) {
        return m.is_boundary(m.edge_handle(h)) ||
               (m.property(surf.prop.edge_flags, m.edge_handle(h)) & kFeatureEdge) != 0;
    };
    std::size_t first = 0;
    while (first < out.size() && !is_cut(out[first])) {
        ++first;
    }
    std::vector<Vec3> normals;
    if (first == out.size()) {
        normals.push_back(vertex_normal(model, s, v));
        return normals;
    }
    // The face between consecutive outgoing halfedges is the one both edges bound (the
    // circulator's direction then does not matter).
    auto between = [&](HalfedgeHandle a, HalfedgeHandle b) {
        for (FaceHandle fa : {m.face_handle(a), m.face_handle(m.opposite_halfedge_handle(a))}) {
            if (fa.is_valid() &&
                (fa == m.face_handle(b) || fa == m.face_handle(m.opposite_halfedge_handle(b)))) {
                return fa;
            }
        }
        return FaceHandle();
    };
    Vec3 acc(0.0);
    bool has = false;
    for (std::size_t k = 0; k < out.size(); ++k) {
        const HalfedgeHandle h = out[(first + k) % out.size()];
        const HalfedgeHandle next = out[(first + k + 1) % out.size()];
        if (k > 0 && is_cut(h) && has) {
            const double len = acc.norm();
            normals.push_back(len > 0.0 ? acc / len : acc);
            acc = Vec3(0.0);
            has = false;
        }
        const FaceHandle f = out.size() > 1 ? between(h, next) : m.face_handle(h);
        if (f.is_valid()) {
            acc += face_area_normal(m, f);
            has = true;
        }
    }
    if (has) {
        const double len = acc.norm();
        normals.push_back(len > 0.0 ? acc / len : acc);
    }
    return normals;
}

std::vector<BoundaryLoop> boundary_loops(const Model& model, int s, const FeatureParams& params) {
    validate(params);
    const Surface& surf = model.surfaces[static_cast<std::size_t>(s)];
    const TriMesh& m = surf.mesh;

    // Connected components of faces.
    std::vector<int> comp(m.n_faces(), -1);
    int n_comp = 0;
    for (auto f0 : m.faces()) {
        if (comp[static_cast<std::size_t>(f0.idx())] >= 0) {
            continue;
        }
        std::queue<FaceHandle> q;
        q.push(f0);
        comp[static_cast<std::size_t>(f0.idx())] = n_comp;
        while (!q.empty()) {
            FaceHandle f = q.front();
            q.pop();
            for (auto g : m.ff_range(f)) {
                if (comp[static_cast<std::size_t>(g.idx())] < 0) {
                    comp[static_cast<std::size_t>(g.idx())] = n_comp;
                    q.push(g);
                }
            }
        }
        ++n_comp;
    }
    std::vector<Vec3> comp_normal(static_cast<std::size_t>(n_comp), Vec3(0.0));
    for (auto f : m.faces()) {
        comp_normal[static_cast<std::size_t>(comp[static_cast<std::size_t>(f.idx())])] +=
            face_area_normal(m, f);
    }

    std::vector<BoundaryLoop> loops;
    std::vector<int> loop_comp;
    std::vector<double> loop_area;
    std::vector<char> seen(m.n_halfedges(), 0);
    for (auto h0 : m.halfedges()) {
        if (!h0.is_boundary() || seen[static_cast<std::size_t>(h0.idx())] ||
            m.status(h0).deleted()) {
            continue;
        }
        BoundaryLoop loop;
        loop.surface = s;
        HalfedgeHandle h = h0;
        std::size_t guard = 0;
        do {
            seen[static_cast<std::size_t>(h.idx())] = 1;
            loop.halfedges.push_back(h);
            loop.length += m.calc_edge_length(h);
            h = m.next_halfedge_handle(h);
            GM_CHECK(++guard <= m.n_halfedges(), "surface '" + surf.name + "': broken boundary");
        } while (h != h0);
        // Corners: the curve turns sharply, or more than two feature edges meet.
        const std::size_t n = loop.halfedges.size();
        for (std::size_t i = 0; i < n; ++i) {
            const HalfedgeHandle in = loop.halfedges[(i + n - 1) % n];
            const HalfedgeHandle out = loop.halfedges[i];
            const VertexHandle v = m.from_vertex_handle(out);
            const Vec3 d_in = m.point(v) - m.point(m.from_vertex_handle(in));
            const Vec3 d_out = m.point(m.to_vertex_handle(out)) - m.point(v);
            const bool flagged = (m.property(surf.prop.vertex_flags, v) & kVertexCorner) != 0;
            if (flagged || angle_between(d_in, d_out) > params.corner_angle_deg) {
                loop.corners.push_back(i);
            }
        }
        const HalfedgeHandle inner = m.opposite_halfedge_handle(loop.halfedges.front());
        const int c = comp[static_cast<std::size_t>(m.face_handle(inner).idx())];
        Vec3 area(0.0);
        for (HalfedgeHandle g : loop.halfedges) {
            area +=
                OpenMesh::cross(m.point(m.from_vertex_handle(g)), m.point(m.to_vertex_handle(g)));
        }
        Vec3 normal = comp_normal[static_cast<std::size_t>(c)];
        const double nl = normal.norm();
        loop_area.push_back(nl > 0.0 ? std::abs(OpenMesh::dot(area, normal / nl)) : area.norm());
        loop_comp.push_back(c);
        loops.push_back(std::move(loop));
    }
    for (int c = 0; c < n_comp; ++c) {
        int best = -1;
        for (std::size_t i = 0; i < loops.size(); ++i) {
            if (loop_comp[i] == c &&
                (best < 0 || loop_area[i] > loop_area[static_cast<std::size_t>(best)])) {
                best = static_cast<int>(i);
            }
        }
        if (best >= 0) {
            loops[static_cast<std::size_t>(best)].is_external = true;
        }
    }
    return loops;
}

std::vector<std::vector<HalfedgeHandle>> loop_segments(const BoundaryLoop& loop) {
    std::vector<std::vector<HalfedgeHandle>> out;
    const std::size_t n = loop.halfedges.size();
    if (loop.corners.empty()) {
        out.push_back(loop.halfedges);
        return out;
    }
    for (std::size_t k = 0; k < loop.corners.size(); ++k) {
        const std::size_t b = loop.corners[k];
        const std::size_t e = loop.corners[(k + 1) % loop.corners.size()];
        std::vector<HalfedgeHandle> seg;
        std::size_t i = b;
        do {
            seg.push_back(loop.halfedges[i]);
            i = (i + 1) % n;
        } while (i != e);
        out.push_back(std::move(seg));
    }
    return out;
}

FeatureReport detect_features(Model& model, const FeatureParams& params) {
    validate(params);
    FeatureReport report;
    const auto& shared = model.links.shared_edges();
    std::set<int> curve_ends;
    for (const Curve& c : model.links.curves(model)) {
        if (!c.closed) {
            curve_ends.insert(c.nodes.front());
            curve_ends.insert(c.nodes.back());
        }
    }
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        Surface& surf = model.surfaces[si];
        TriMesh& m = surf.mesh;
        for (auto e : m.edges()) {
            std::uint8_t& flags = m.property(surf.prop.edge_flags, e);
            flags &= kEdgeLocked;
            auto h = m.halfedge_handle(e, 0);
            const NodePair p = NodePair::make(m.property(surf.prop.node, m.from_vertex_handle(h)),
                                              m.property(surf.prop.node, m.to_vertex_handle(h)));
            const bool is_shared = shared.count(p.key()) != 0;
            if (is_shared) {
                flags |= kEdgeCurve;
                ++report.shared_edges;
                if (model.links.fan_size(model, p) > 2) {
                    flags |= kEdgeRidge;
                    ++report.non_manifold_edges;
                }
            }
            if (m.is_boundary(e)) {
                flags |= kEdgeBoundary;
                if (!is_shared) {
                    ++report.boundary_edges;
                }
            } else if (params.ridge_angle_deg > 0.0) {
                // On a horizon (picks, grids: smooth by nature, kinked only where a curve
                // runs), an edge next to a sliver is no ridge: the sliver's normal is noise.
                const FaceHandle f0 = m.face_handle(h),
                                 f1 = m.face_handle(m.opposite_halfedge_handle(h));
                const bool noise =
                    surf.kind == SurfaceKind::horizon && (is_sliver(m, f0) || is_sliver(m, f1));
                if (!noise && angle_between(face_area_normal(m, f0), face_area_normal(m, f1)) >
                                  params.ridge_angle_deg) {
                    flags |= kEdgeRidge;
                }
            }
            if (flags & kEdgeRidge) {
                ++report.ridge_edges;
            }
        }
        for (auto v : m.vertices()) {
            std::uint8_t& vf = m.property(surf.prop.vertex_flags, v);
            vf &= kVertexLocked;
            std::vector<Vec3> dirs;
            for (auto h : m.voh_range(v)) {
                if (m.property(surf.prop.edge_flags, m.edge_handle(h)) & kFeatureEdge) {
                    dirs.push_back(m.point(m.to_vertex_handle(h)) - m.point(v));
                }
            }
            const bool end = curve_ends.count(m.property(surf.prop.node, v)) != 0;
            if (dirs.size() == 2 && !end) {
                // A straight continuation turns by 0; the turn is 180 - the angle between them.
                const double turn = 180.0 - angle_between(dirs[0], dirs[1]);
                vf |= turn > params.corner_angle_deg ? kVertexCorner : kVertexRidge;
            } else if (!dirs.empty() || end) {
                vf |= kVertexCorner;
            }
            if (vf & kVertexCorner) {
                ++report.corners;
            } else if (vf & kVertexRidge) {
                ++report.ridge_vertices;
            }
        }
    }
    return report;
}

}  // namespace geomesh
