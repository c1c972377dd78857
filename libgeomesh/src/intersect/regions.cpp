// Region identification on a conforming model (paper sec. 3.3, end): the shared edges split the
// surfaces into patches; around every shared edge the faces are sorted by angle with exact
// orientation predicates, and each wedge between two consecutive faces joins the two patch
// sides that face it. Open edges join the two sides of their patch (a fault tip lies inside one
// volume). Pieces of the model that touch nothing else are placed by a vertical ray into the
// volume around them. The connected sets of patch sides are the regions; the one reached from
// above the model is the universe.

#include <algorithm>
#include <map>
#include <numeric>
#include <set>

#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/topology_ops.h"
#include "geomesh/intersect.h"

namespace geomesh {
namespace {

struct UnionFind {
    std::vector<int> parent;
    explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void join(int a, int b) {
        a = find(a);
        b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);  // smallest index is the root
    }
};

/// One face around a shared edge (a, b).
struct FanFace {
    int surface;
    FaceHandle face;
    int patch;
    bool has_ab;  ///< the face runs a -> b (its normal points to increasing angle about a -> b)
    Vec3 c;       ///< its third corner
};

/// Sorts the fan counter-clockwise about the axis a -> b (right hand), exactly.
void sort_fan(std::vector<FanFace>& fan, const Vec3& a, const Vec3& b) {
    std::vector<Vec3> c(fan.size());
    for (std::size_t i = 0; i < fan.size(); ++i) c[i] = fan[i].c;
    const std::vector<std::size_t> idx =
        sort_about_axis(a, b, c, [&](std::size_t i, std::size_t j) {
            if (fan[i].surface != fan[j].surface) return fan[i].surface < fan[j].surface;
            return fan[i].face.idx() < fan[j].face.idx();
        });
    std::vector<FanFace> sorted;
    sorted.reserve(fan.size());
    for (std::size_t i : idx) sorted.push_back(fan[i]);
    fan.swap(sorted);
}

std::array<Vec3, 3> corners(const Surface& s, FaceHandle f) { return face_corners(s.mesh, f); }

/// Nearest face hit by the vertical ray from (x, y, z) going up (dir > 0) or down (dir < 0)
/// among the faces accepted by `use`; returns {surface, face, z of the hit} or surface -1.
struct Hit {
    int surface = -1;
    FaceHandle face;
    double z = 0.0;
};
template <class Use>
Hit vertical_ray(const Model& model, double x, double y, double z, int dir, const Use& use) {
    Hit best;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto f : s.mesh.faces()) {
            if (!use(int(si), f)) continue;
            const auto p = corners(s, f);
            const double d = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) -
                             (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
            if (d == 0.0) continue;  // vertical face: parallel to the ray
            const double l1 =
                ((x - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (y - p[0][1])) / d;
            const double l2 =
                ((p[1][0] - p[0][0]) * (y - p[0][1]) - (x - p[0][0]) * (p[1][1] - p[0][1])) / d;
            const double l0 = 1.0 - l1 - l2;
            // A ray through a shared edge may not slip between its two faces: accept a hair's
            // breadth outside (the ray's foot is chosen off the grid lines, see below).
            constexpr double slack = -1e-12;
            if (l0 < slack || l1 < slack || l2 < slack) continue;
            const double zh = l0 * p[0][2] + l1 * p[1][2] + l2 * p[2][2];
            const double dist = dir > 0 ? zh - z : z - zh;
            if (dist < 0.0 || dist >= best_d) continue;
            best_d = dist;
            best = {int(si), f, zh};
        }
    }
    return best;
}

/// True when the face's normal points up (+z), exactly.
bool normal_up(const Surface& s, FaceHandle f) {
    const auto p = corners(s, f);
    return orientation(p[0], p[1], p[2], p[0] + Vec3(0, 0, 1)) > 0;
}

std::string sanitize(std::string s) {
    for (char& c : s) {
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '_';
    }
    return s;
}

}  // namespace

void identify_regions(Model& model,
                      const std::map<std::string, std::string>& names,
                      const std::vector<std::string>& order) {
    model.rebuild_links();
    // Curves of an earlier call that are no longer shared (a piece removed since) are not.
    for (Surface& s : model.surfaces) {
        for (auto e : s.mesh.edges()) {
            std::uint8_t& f = s.mesh.property(s.prop.edge_flags, e);
            if (f & kEdgeCurve) f &= static_cast<std::uint8_t>(~(kEdgeCurve | kEdgeRidge));
        }
    }
    // Shared edge occurrences split the surfaces into patches.
    std::set<std::pair<int, int>> shared;
    for (const auto& [key, refs] : model.links.shared_edges()) {
        (void)key;
        for (const EdgeRef& r : refs) {
            shared.insert({r.surface, r.edge.idx()});
            // The intersection curves are ridges of every surface through them.
            Surface& s = model.surfaces[r.surface];
            s.mesh.property(s.prop.edge_flags, r.edge) |= kEdgeCurve | kEdgeRidge;
        }
    }
    model.patches.clear();
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        Surface& s = model.surfaces[si];
        TriMesh& m = s.mesh;
        std::vector<int> comp(m.n_faces(), -1);
        int local = 0;
        for (auto f0 : m.faces()) {
            if (comp[f0.idx()] >= 0) continue;
            const int pid = model.add_patch(s.id, s.name + "_" + std::to_string(++local));
            std::vector<FaceHandle> stack{f0};
            comp[f0.idx()] = pid;
            while (!stack.empty()) {
                const FaceHandle f = stack.back();
                stack.pop_back();
                m.property(s.prop.patch, f) = pid;
                for (auto h : m.fh_range(f)) {
                    const auto e = m.edge_handle(h);
                    if (shared.count({int(si), e.idx()})) continue;
                    const auto g = m.opposite_face_handle(h);
                    if (!g.is_valid() || comp[g.idx()] >= 0) continue;
                    comp[g.idx()] = pid;
                    stack.push_back(g);
                }
            }
        }
    }
    // Patch ids are dense from the first one.
    const int first = model.patches.empty() ? 0 : model.patches.front().id;
    const int np = int(model.patches.size());
    auto side = [&](int patch, bool front) { return 2 * (patch - first) + (front ? 0 : 1); };
    const int universe = 2 * np;
    UnionFind sides(static_cast<std::size_t>(2 * np + 1));
    UnionFind pieces(static_cast<std::size_t>(np));

    // Around every shared edge: consecutive faces bound one wedge.
    for (const auto& [key, refs] : model.links.shared_edges()) {
        const int a = int(key >> 32);  // key: (a << 32) | b with a < b
        std::vector<FanFace> fan;
        Vec3 pa(0, 0, 0), pb(0, 0, 0);
        for (const EdgeRef& r : refs) {
            const Surface& s = model.surfaces[r.surface];
            for (int k = 0; k < 2; ++k) {
                const HalfedgeHandle h = s.mesh.halfedge_handle(r.edge, k);
                if (s.mesh.is_boundary(h)) continue;
                const VertexHandle from = s.mesh.from_vertex_handle(h);
                const bool ab = s.mesh.property(s.prop.node, from) == a;
                pa = s.mesh.point(ab ? from : s.mesh.to_vertex_handle(h));
                pb = s.mesh.point(ab ? s.mesh.to_vertex_handle(h) : from);
                const FaceHandle f = s.mesh.face_handle(h);
                fan.push_back(
                    {r.surface, f, s.mesh.property(s.prop.patch, f), ab,
                     s.mesh.point(s.mesh.to_vertex_handle(s.mesh.next_halfedge_handle(h)))});
            }
        }
        if (fan.empty()) continue;
        for (std::size_t i = 1; i < fan.size(); ++i)
            pieces.join(fan[0].patch - first, fan[i].patch - first);
        if (fan.size() == 1) {
            sides.join(side(fan[0].patch, true), side(fan[0].patch, false));
            continue;
        }
        sort_fan(fan, pa, pb);
        for (std::size_t i = 0; i < fan.size(); ++i) {
            const FanFace& f = fan[i];
            const FanFace& g = fan[(i + 1) % fan.size()];
            sides.join(side(f.patch, f.has_ab), side(g.patch, !g.has_ab));
        }
    }
    // Open edges that no other surface holds: both sides of the patch are one volume.
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto e : s.mesh.edges()) {
            if (!s.mesh.is_boundary(e) || shared.count({int(si), e.idx()})) continue;
            HalfedgeHandle h = s.mesh.halfedge_handle(e, 0);
            if (s.mesh.is_boundary(h)) h = s.mesh.halfedge_handle(e, 1);
            const int p = s.mesh.property(s.prop.patch, s.mesh.face_handle(h));
            sides.join(side(p, true), side(p, false));
        }
    }
    // Each piece (patches connected through shared edges): its outside is what a ray from above
    // meets first; it lies in the volume that the ray going up from its top meets, or in the
    // universe.
    std::map<int, std::vector<int>> piece_patches;
    for (int p = 0; p < np; ++p) piece_patches[pieces.find(p)].push_back(p + first);
    std::vector<int> patch_piece(static_cast<std::size_t>(np));
    for (int p = 0; p < np; ++p) patch_piece[p] = pieces.find(p);
    for (const auto& [root, members] : piece_patches) {
        (void)members;
        auto in_piece = [&](int si, FaceHandle f) {
            const Surface& s = model.surfaces[si];
            return patch_piece[s.mesh.property(s.prop.patch, f) - first] == root;
        };
        // The top face of the piece (highest centroid among its non-vertical faces).
        int top_s = -1;
        FaceHandle top_f;
        double top_z = -std::numeric_limits<double>::infinity();
        Vec3 top_c(0, 0, 0);
        double zmax = -std::numeric_limits<double>::infinity();
        for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
            const Surface& s = model.surfaces[si];
            for (auto f : s.mesh.faces()) {
                if (!in_piece(int(si), f)) continue;
                const auto p = corners(s, f);
                zmax = std::max({zmax, p[0][2], p[1][2], p[2][2]});
                const double d = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) -
                                 (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
                if (d == 0.0) continue;
                // Not the centroid: on structured grids it lies on the diagonals of the next
                // cells, and a ray through an edge is ambiguous.
                const Vec3 c = 0.31 * p[0] + 0.27 * p[1] + 0.42 * p[2];
                if (c[2] > top_z) {
                    top_z = c[2];
                    top_s = int(si);
                    top_f = f;
                    top_c = c;
                }
            }
        }
        if (top_s < 0) continue;  // only vertical faces: cannot be placed (left as it is)
        const Hit outer = vertical_ray(model, top_c[0], top_c[1], zmax + 1.0, -1, in_piece);
        if (outer.surface < 0) continue;
        const Surface& os = model.surfaces[outer.surface];
        const int outer_side =
            side(os.mesh.property(os.prop.patch, outer.face), normal_up(os, outer.face));
        // Up from the piece's highest point at (x, y), not from its top face: the piece may
        // overhang itself there.
        const Hit around = vertical_ray(model, top_c[0], top_c[1], outer.z, +1,
                                        [&](int si, FaceHandle f) { return !in_piece(si, f); });
        if (around.surface < 0) {
            sides.join(outer_side, universe);
        } else {
            const Surface& as = model.surfaces[around.surface];
            // The ray comes from below: the side facing down.
            sides.join(outer_side, side(as.mesh.property(as.prop.patch, around.face),
                                        !normal_up(as, around.face)));
        }
    }

    // Regions: the universe first, then by their smallest side.
    std::map<int, std::vector<RegionSide>> comp;
    for (int p = 0; p < np; ++p) {
        for (int fr = 0; fr < 2; ++fr)
            comp[sides.find(side(p + first, fr == 0))].push_back({p + first, fr == 0});
    }
    const int uroot = sides.find(universe);
    model.regions.clear();
    int next_id = 0;
    auto patch_surface = [&](int patch) -> const Surface& {
        return model.surfaces[model.surface_index(model.find_patch(patch)->surface_id)];
    };
    {
        Region u;
        u.id = next_id++;
        u.name = "universe";
        u.is_universe = true;
        if (comp.count(uroot)) u.sides = comp[uroot];
        model.regions.push_back(u);
    }
    for (auto& [root, list] : comp) {
        if (root == uroot) continue;
        Region r;
        r.id = next_id++;
        r.sides = list;
        model.regions.push_back(r);
    }
    // Names: after the horizons above and below (geologically: shallower = above).
    const double up = model.meta.z_positive_down ? -1.0 : 1.0;
    std::map<std::string, int> used;
    for (Region& r : model.regions) {
        if (r.is_universe) continue;
        std::map<std::string, double> above, below;  // horizon -> area facing the region
        for (const RegionSide& sd : r.sides) {
            const Surface& s = patch_surface(sd.patch);
            if (s.kind != SurfaceKind::horizon) continue;
            double nz = 0.0, area = 0.0;
            for (auto f : s.mesh.faces()) {
                if (s.mesh.property(s.prop.patch, f) != sd.patch) continue;
                const auto p = corners(s, f);
                const Vec3 n = (p[1] - p[0]) % (p[2] - p[0]);
                nz += n[2];
                area += n.norm();
            }
            const double facing = (sd.front ? nz : -nz) * up;  // > 0: the region is above it
            if (facing > 0.0) {
                below[s.name] += area;
            } else if (facing < 0.0) {
                above[s.name] += area;
            }
        }
        auto largest = [](const std::map<std::string, double>& m) {
            std::string best;
            double a = -1.0;
            for (const auto& [n, v] : m) {
                if (v > a) {
                    a = v;
                    best = n;
                }
            }
            return best;
        };
        // With a stratigraphic order: the oldest horizon above and the youngest below, of those
        // facing the region over at least 1% of the largest (the unit under the oldest horizon
        // above, whatever erodes it or pinches out against it); otherwise the largest.
        auto rank = [&](const std::string& n) {
            const auto it = std::find(order.begin(), order.end(), n);
            return it == order.end() ? -1 : static_cast<int>(it - order.begin());
        };
        auto pick = [&](const std::map<std::string, double>& m, bool oldest) {
            double most = 0.0;
            for (const auto& [n, a] : m) most = std::max(most, a);
            std::string best;
            int best_rank = -1;
            for (const auto& [n, a] : m) {
                const int k = rank(n);
                if (k < 0 || a < 0.01 * most) continue;
                if (best_rank < 0 || (oldest ? k > best_rank : k < best_rank)) {
                    best = n;
                    best_rank = k;
                }
            }
            return best.empty() ? largest(m) : best;
        };
        std::string name;
        if (!above.empty() && !below.empty()) {
            name =
                "between_" + sanitize(pick(above, true)) + "_and_" + sanitize(pick(below, false));
        } else if (!above.empty()) {
            name = "below_" + sanitize(pick(above, true));
        } else if (!below.empty()) {
            name = "above_" + sanitize(pick(below, false));
        } else {
            name = "region";
        }
        r.unit = name;
        const int n = ++used[name];
        if (n > 1 || name == "region") name += "_" + std::to_string(n);
        r.name = name;
    }
    // Names from the configuration.
    std::set<std::string> matched;
    for (Region& r : model.regions) {
        auto it = names.find(r.name);
        if (it == names.end()) it = names.find(std::to_string(r.id));
        if (it == names.end()) continue;
        matched.insert(it->first);
        r.name = it->second;
    }
    for (const auto& [key, value] : names) {
        if (!matched.count(key)) {
            std::string known;
            for (const Region& r : model.regions) {
                known += (known.empty() ? "" : ", ") + std::to_string(r.id) + ":" + r.name;
            }
            throw InvalidInput("region_names: no region is called or numbered '" + key +
                               "' (regions: " + known + ")");
        }
    }
    std::set<std::string> seen;
    for (const Region& r : model.regions) {
        if (!seen.insert(r.name).second) {
            throw InvalidInput("region name '" + r.name + "' is given to two regions");
        }
    }
    model.assign_face_regions();
}

}  // namespace geomesh
