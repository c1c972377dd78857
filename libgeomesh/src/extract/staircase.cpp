// The stair case of a classified cube (paper sec. 2): every face between cells of different
// classes, and every outer face of a selected cell, is a quad (two triangles) of the surface of
// that pair of classes, its normal towards the higher class.
//
// The cube is swept by planes of corners w = p: the faces at plane p (between cell layers p - 1
// and p), then the side faces of cell layer p. When layer p is done, corner plane p is finished,
// so only two planes of corners are indexed at a time: per corner, a short list of the vertices
// made there (one per surface and fan). This keeps memory to the surfaces themselves.
//
// Fans: around a corner the 8 cells fall into face-connected groups of one class. The quads
// between one group of each side make one fan, which gets its own vertex (OpenMesh surfaces are
// manifold), so sheets of one surface that touch only along an edge or at a corner get
// vertices of their own, linked as one node. With Separation::duplicate, at a corner where one
// class is split and only two classes meet, each group of the split class gets its own point,
// moved into its cells by the separation offset (the contact is opened, paper sec. 2).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <map>
#include <thread>
#include <unordered_map>

#include "classes.h"
#include "geomesh/core/error.h"

namespace geomesh::extract_detail {

namespace {

struct SurfBuild {
    int lower = 0, higher = 0;
    std::vector<Vec3> points;
    std::vector<int> nodes;
    std::vector<std::array<int, 3>> tris;
};

struct Entry {
    int surface;
    int vertex;
    int next;
    std::uint8_t key;
};

// Per corner of one plane: the list of vertices made there, its node, its groups.
struct Plane {
    std::vector<int> head, node;
    std::vector<std::uint32_t> info;  // bit 31 known, 30 simple, 29 duplicate; 3 bits per octant
    std::vector<Entry> entries;
    std::vector<std::size_t> touched;
    void init(std::size_t n) {
        head.assign(n, -1);
        node.assign(n, -1);
        info.assign(n, 0);
    }
    void reset() {
        for (std::size_t c : touched) {
            head[c] = -1;
            node[c] = -1;
            info[c] = 0;
        }
        touched.clear();
        entries.clear();
    }
};

// The first index >= i below n where a and b differ (n if none), eight bytes at a time.
template <class C>
std::int64_t next_difference(const C* a, const C* b, std::int64_t i, std::int64_t n) {
    constexpr std::int64_t k = 8 / sizeof(C);
    while (i + k <= n) {
        std::uint64_t x, y;
        std::memcpy(&x, a + i, 8);
        std::memcpy(&y, b + i, 8);
        if (x != y) break;
        i += k;
    }
    while (i < n && a[i] == b[i]) ++i;
    return i;
}

constexpr std::uint32_t kKnown = 1u << 31, kSimple = 1u << 30, kDuplicate = 1u << 29,
                        kCountedSplit = 1u << 28;

// Builds the connectivity of `tris` over the vertices `vh` of `m` directly (the halfedges of
// each edge paired through a table of the vertices' edges), which is several times faster
// than OpenMesh's add_face for millions of faces. Returns false, with `m` unchanged, where the
// triangles are not a manifold OpenMesh can hold (an edge with more than two faces or two
// faces the same way round, a vertex with two boundary fans or two separate fans): the caller
// then adds the faces one by one.
bool build_connectivity(TriMesh& m,
                        const std::vector<VertexHandle>& vh,
                        const std::vector<std::array<int, 3>>& tris,
                        std::vector<FaceHandle>& faces) {
    const std::size_t nv = vh.size(), nt = tris.size();
    // Directed edges grouped by their lower vertex: slot t * 3 + k is tris[t][k] -> next.
    std::vector<std::uint32_t> start(nv + 1, 0);
    for (const auto& t : tris) {
        for (int k = 0; k < 3; ++k) {
            ++start[static_cast<std::size_t>(std::min(t[static_cast<std::size_t>(k)],
                                                      t[static_cast<std::size_t>((k + 1) % 3)])) +
                    1];
        }
    }
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    std::vector<std::uint32_t> slot(3 * nt), fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < nt; ++t) {
        for (int k = 0; k < 3; ++k) {
            const int a = tris[t][static_cast<std::size_t>(k)],
                      b = tris[t][static_cast<std::size_t>((k + 1) % 3)];
            slot[fill[static_cast<std::size_t>(std::min(a, b))]++] =
                static_cast<std::uint32_t>(3 * t + static_cast<std::size_t>(k));
        }
    }
    auto from = [&](std::uint32_t sl) { return tris[sl / 3][sl % 3]; };
    auto to = [&](std::uint32_t sl) { return tris[sl / 3][(sl % 3 + 1) % 3]; };
    std::vector<HalfedgeHandle> he(3 * nt);
    std::vector<int> boundary_out(nv, -1);  // the boundary halfedge leaving each vertex
    std::vector<HalfedgeHandle> boundary;
    // Pair them: per lower vertex, the slots with the same upper vertex.
    std::vector<std::uint32_t> group;
    for (std::size_t v = 0; v < nv; ++v) {
        for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) {
            const std::uint32_t si = slot[i];
            if (si == std::numeric_limits<std::uint32_t>::max()) continue;
            const int other = std::max(from(si), to(si));
            group.assign(1, si);
            for (std::uint32_t j = i + 1; j < start[v + 1]; ++j) {
                const std::uint32_t sj = slot[j];
                if (sj != std::numeric_limits<std::uint32_t>::max() &&
                    std::max(from(sj), to(sj)) == other) {
                    group.push_back(sj);
                    slot[j] = std::numeric_limits<std::uint32_t>::max();
                }
            }
            if (group.size() > 2 || (group.size() == 2 && from(group[0]) == from(group[1])))
                return false;
            const HalfedgeHandle h = m.new_edge(vh[static_cast<std::size_t>(from(group[0]))],
                                                vh[static_cast<std::size_t>(to(group[0]))]);
            he[group[0]] = h;
            if (group.size() == 2) {
                he[group[1]] = m.opposite_halfedge_handle(h);
            } else {
                const HalfedgeHandle b = m.opposite_halfedge_handle(h);
                int& out = boundary_out[static_cast<std::size_t>(to(group[0]))];
                if (out >= 0) return false;  // two boundary fans at one vertex
                out = b.idx();
                boundary.push_back(b);
            }
        }
    }
    faces.resize(nt);
    for (std::size_t t = 0; t < nt; ++t) {
        const FaceHandle f = m.new_face();
        faces[t] = f;
        m.set_halfedge_handle(f, he[3 * t]);
        for (std::size_t k = 0; k < 3; ++k) {
            m.set_face_handle(he[3 * t + k], f);
            m.set_next_halfedge_handle(he[3 * t + k], he[3 * t + (k + 1) % 3]);
        }
    }
    for (const HalfedgeHandle b : boundary) {
        const int out = boundary_out[static_cast<std::size_t>(m.to_vertex_handle(b).idx())];
        if (out < 0) return false;
        m.set_next_halfedge_handle(b, HalfedgeHandle(out));
    }
    // Each vertex's halfedge: its boundary one, else any going out of it.
    for (std::size_t v = 0; v < nv; ++v) {
        if (boundary_out[v] >= 0) m.set_halfedge_handle(vh[v], HalfedgeHandle(boundary_out[v]));
    }
    for (std::size_t sl = 0; sl < 3 * nt; ++sl) {
        const VertexHandle a = vh[static_cast<std::size_t>(from(static_cast<std::uint32_t>(sl)))];
        if (!m.halfedge_handle(a).is_valid()) m.set_halfedge_handle(a, he[sl]);
    }
    // One fan per vertex: circulating from its halfedge meets all its faces.
    std::vector<std::uint32_t> degree(nv, 0);
    for (const auto& t : tris) {
        for (int k = 0; k < 3; ++k)
            ++degree[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
    }
    for (std::size_t v = 0; v < nv; ++v) {
        if (degree[v] == 0) continue;
        std::uint32_t n = 0;
        const HalfedgeHandle h0 = m.halfedge_handle(vh[v]);
        HalfedgeHandle h = h0;
        do {
            if (m.face_handle(h).is_valid()) ++n;
            h = m.next_halfedge_handle(m.opposite_halfedge_handle(h));
        } while (h != h0 && n <= degree[v]);
        if (n != degree[v]) return false;
    }
    return true;
}

}  // namespace

template <class C>
void build_staircase(const Classes<C>& g,
                     const Frame& fr,
                     const std::vector<std::string>& names,
                     const ExtractParams& params,
                     Model& model,
                     ExtractReport& rep) {
    const std::int64_t nu = g.n[0], nv = g.n[1], nw = g.n[2];
    const std::size_t ncls = names.size();
    const bool dense = ncls <= 256;
    std::vector<int> pair_dense(dense ? ncls * ncls : 0, -1);
    std::unordered_map<std::uint64_t, int> pair_sparse;
    std::vector<SurfBuild> surfs;
    auto surface_of = [&](int lower, int higher) {
        int* slot;
        if (dense) {
            slot = &pair_dense[static_cast<std::size_t>(lower) * ncls +
                               static_cast<std::size_t>(higher)];
        } else {
            auto [it, fresh] = pair_sparse.emplace(
                static_cast<std::uint64_t>(lower) << 32 | static_cast<std::uint64_t>(higher), -1);
            (void)fresh;
            slot = &it->second;
        }
        if (*slot < 0) {
            *slot = static_cast<int>(surfs.size());
            surfs.push_back({lower, higher, {}, {}, {}});
        }
        return *slot;
    };
    double offset = params.separation_offset;
    if (offset <= 0.0) {
        offset = 0.1 * std::min({fr.step[0].norm(), fr.step[1].norm(), fr.step[2].norm()});
    }
    const bool duplicate = params.separate == Separation::duplicate;

    const std::size_t pw = static_cast<std::size_t>(nu + 1),
                      plane_size = pw * static_cast<std::size_t>(nv + 1);
    std::array<Plane, 2> planes;
    planes[0].init(plane_size);
    planes[1].init(plane_size);
    int next_node = 0;
    std::size_t split_nodes = 0;

    auto corner_point = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
        return fr.origin + (static_cast<double>(i) - 0.5) * fr.step[0] +
               (static_cast<double>(j) - 0.5) * fr.step[1] +
               (static_cast<double>(k) - 0.5) * fr.step[2];
    };
    auto info_of = [&](Plane& pl, std::size_t pc, std::int64_t i, std::int64_t j, std::int64_t k) {
        std::uint32_t& inf = pl.info[pc];
        if (inf & kKnown) return inf;
        pl.touched.push_back(pc);
        const CornerGroups cg = corner_groups(g, i, j, k);
        inf = kKnown;
        if (!cg.split_any) {
            inf |= kSimple;
        } else {
            if (duplicate && cg.split_class >= 0 && cg.classes == 2) inf |= kDuplicate;
            for (int o = 0; o < 8; ++o) {
                inf |= static_cast<std::uint32_t>(cg.group[static_cast<std::size_t>(o)]) << (3 * o);
            }
        }
        return inf;
    };
    // The vertex of surface s at corner (i, j, k) for the quad between cells `lo` and `hi`.
    auto vertex = [&](int s, std::int64_t i, std::int64_t j, std::int64_t k, const Index3& lo,
                      const Index3& hi) {
        Plane& pl = planes[static_cast<std::size_t>(k & 1)];
        const std::size_t pc = static_cast<std::size_t>(i) + pw * static_cast<std::size_t>(j);
        const std::uint32_t inf = info_of(pl, pc, i, j, k);
        std::uint8_t key = 0;
        int dup_group = -1;
        if (!(inf & kSimple)) {
            auto octant = [&](const Index3& c) {
                return static_cast<int>((c[0] - i + 1) + 2 * (c[1] - j + 1) + 4 * (c[2] - k + 1));
            };
            const int ol = octant(lo), oh = octant(hi);
            const int gl = static_cast<int>((inf >> (3 * ol)) & 7u),
                      gh = static_cast<int>((inf >> (3 * oh)) & 7u);
            if (inf & kDuplicate) {
                const CornerGroups cg = corner_groups(g, i, j, k);
                dup_group = cg.cls[static_cast<std::size_t>(ol)] == cg.split_class ? gl : gh;
                key = static_cast<std::uint8_t>(65 + dup_group);
            } else {
                key = static_cast<std::uint8_t>(1 + 8 * std::min(gl, gh) + std::max(gl, gh));
            }
        }
        bool surface_here = false;
        for (int e = pl.head[pc]; e >= 0; e = pl.entries[static_cast<std::size_t>(e)].next) {
            const Entry& en = pl.entries[static_cast<std::size_t>(e)];
            if (en.surface != s) continue;
            if (en.key == key) return en.vertex;
            surface_here = true;
        }
        SurfBuild& sb = surfs[static_cast<std::size_t>(s)];
        Vec3 point = corner_point(i, j, k);
        int node;
        if (dup_group >= 0) {
            // Into the cells of the group, by the offset.
            Vec3 dir(0.0, 0.0, 0.0);
            for (int o = 0; o < 8; ++o) {
                if (static_cast<int>((inf >> (3 * o)) & 7u) != dup_group) continue;
                dir += (static_cast<double>(o & 1) - 0.5) * fr.step[0] +
                       (static_cast<double>((o >> 1) & 1) - 0.5) * fr.step[1] +
                       (static_cast<double>(o >> 2) - 0.5) * fr.step[2];
            }
            point += (offset / dir.norm()) * dir;
            node = next_node++;
            ++rep.duplicated_points;
        } else {
            if (pl.node[pc] < 0) pl.node[pc] = next_node++;
            node = pl.node[pc];
            if (surface_here && !(pl.info[pc] & kCountedSplit)) {
                pl.info[pc] |= kCountedSplit;
                ++split_nodes;
            }
        }
        const int v = static_cast<int>(sb.points.size());
        sb.points.push_back(point);
        sb.nodes.push_back(node);
        pl.entries.push_back({s, v, pl.head[pc], key});
        pl.head[pc] = static_cast<int>(pl.entries.size() - 1);
        return v;
    };
    auto quad = [&](C cl, C ch, const Index3& lo, const Index3& hi,
                    const std::array<Index3, 4>& cs) {
        const int lower = std::min<int>(cl, ch), higher = std::max<int>(cl, ch);
        const int s = surface_of(lower, higher);
        const bool keep = (ch == higher) == (fr.det > 0.0);
        std::array<int, 4> v;
        for (int q = 0; q < 4; ++q) {
            const Index3& c = cs[static_cast<std::size_t>(keep ? q : 3 - q)];
            v[static_cast<std::size_t>(q)] = vertex(s, c[0], c[1], c[2], lo, hi);
        }
        auto& tris = surfs[static_cast<std::size_t>(s)].tris;
        tris.push_back({v[0], v[1], v[2]});
        tris.push_back({v[0], v[2], v[3]});
    };

    const auto progress_every = std::max<std::int64_t>(1, nw / 20);
    for (std::int64_t p = 0; p <= nw; ++p) {
        if (params.progress && p % progress_every == 0) {
            params.progress("staircase", static_cast<double>(p) / static_cast<double>(nw + 1));
        }
        planes[static_cast<std::size_t>((p + 1) & 1)].reset();  // plane p + 1, free since p - 1
        // Faces at plane p: between cells (i, j, p - 1) and (i, j, p).
        for (std::int64_t j = 0; j < nv; ++j) {
            const C* below = p > 0 ? g.c.data() + g.index(0, j, p - 1) : nullptr;
            const C* above = p < nw ? g.c.data() + g.index(0, j, p) : nullptr;
            for (std::int64_t i = 0; i < nu; ++i) {
                if (below && above) i = next_difference(below, above, i, nu);
                if (i >= nu) break;
                const C cl = below ? below[i] : C(0), ch = above ? above[i] : C(0);
                if (cl == ch) continue;
                quad(cl, ch, {i, j, p - 1}, {i, j, p},
                     {Index3{i, j, p}, Index3{i + 1, j, p}, Index3{i + 1, j + 1, p},
                      Index3{i, j + 1, p}});
            }
        }
        if (p == nw) break;
        // Side faces of cell layer p: along u, then along v.
        for (std::int64_t j = 0; j < nv; ++j) {
            const C* row = g.c.data() + g.index(0, j, p);
            for (std::int64_t i = 0; i <= nu; ++i) {
                if (i > 0) i = 1 + next_difference(row, row + 1, i - 1, nu - 1);
                const C cl = i > 0 ? row[i - 1] : C(0), ch = i < nu ? row[i] : C(0);
                if (cl == ch) continue;
                quad(cl, ch, {i - 1, j, p}, {i, j, p},
                     {Index3{i, j, p}, Index3{i, j + 1, p}, Index3{i, j + 1, p + 1},
                      Index3{i, j, p + 1}});
            }
        }
        for (std::int64_t j = 0; j <= nv; ++j) {
            const C* before = j > 0 ? g.c.data() + g.index(0, j - 1, p) : nullptr;
            const C* row = j < nv ? g.c.data() + g.index(0, j, p) : nullptr;
            for (std::int64_t i = 0; i < nu; ++i) {
                if (before && row) i = next_difference(before, row, i, nu);
                if (i >= nu) break;
                const C cl = before ? before[i] : C(0), ch = row ? row[i] : C(0);
                if (cl == ch) continue;
                quad(cl, ch, {i, j - 1, p}, {i, j, p},
                     {Index3{i, j, p}, Index3{i, j, p + 1}, Index3{i + 1, j, p + 1},
                      Index3{i + 1, j, p}});
            }
        }
    }
    planes[0] = Plane();
    planes[1] = Plane();

    // The model: surfaces in the order of their pairs of classes.
    std::vector<int> order(surfs.size());
    for (std::size_t s = 0; s < order.size(); ++s) order[s] = static_cast<int>(s);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        const SurfBuild &x = surfs[static_cast<std::size_t>(a)],
                        &y = surfs[static_cast<std::size_t>(b)];
        return std::make_pair(x.lower, x.higher) < std::make_pair(y.lower, y.higher);
    });
    model = Model();
    std::vector<Region> regions(ncls);
    regions[0].id = 0;
    regions[0].name = "universe";
    regions[0].is_universe = true;
    for (std::size_t r = 1; r < ncls; ++r) {
        regions[r].id = static_cast<int>(r);
        regions[r].name = names[r];
    }
    std::vector<int> patch_of(order.size());
    for (std::size_t q = 0; q < order.size(); ++q) {
        const SurfBuild& sb = surfs[static_cast<std::size_t>(order[q])];
        const std::string name = sb.lower == 0
                                     ? "boundary_" + names[static_cast<std::size_t>(sb.higher)]
                                     : names[static_cast<std::size_t>(sb.lower)] + "|" +
                                           names[static_cast<std::size_t>(sb.higher)];
        Surface& surf =
            model.add_surface(name, sb.lower == 0 ? SurfaceKind::boundary : SurfaceKind::extracted);
        const int patch = model.add_patch(surf.id);
        patch_of[q] = patch;
        regions[static_cast<std::size_t>(sb.higher)].sides.push_back({patch, true});
        regions[static_cast<std::size_t>(sb.lower)].sides.push_back({patch, false});
    }
    // Meshes, two at a time (each surface is its own OpenMesh mesh). OpenMesh reports a refused
    // face on std::cerr: silenced while they are built.
    std::vector<std::size_t> isolated(order.size(), 0);
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    // The largest first, so that the two workers end together.
    std::vector<std::size_t> by_size(order.size());
    for (std::size_t q = 0; q < by_size.size(); ++q) by_size[q] = q;
    std::stable_sort(by_size.begin(), by_size.end(), [&](std::size_t a, std::size_t b) {
        return surfs[static_cast<std::size_t>(order[a])].tris.size() >
               surfs[static_cast<std::size_t>(order[b])].tris.size();
    });
    auto work = [&]() {
        for (std::size_t n; (n = next++) < order.size();) {
            const std::size_t q = by_size[n];
            SurfBuild& sb = surfs[static_cast<std::size_t>(order[q])];
            Surface& surf = model.surfaces[q];
            TriMesh& m = surf.mesh;
            m.reserve(sb.points.size(), sb.tris.size() * 2 + 16, sb.tris.size());
            auto new_vertex = [&](std::size_t v) {
                return surf.add_vertex(sb.points[v], sb.nodes[v]);
            };
            std::vector<VertexHandle> vh(sb.points.size());
            for (std::size_t v = 0; v < sb.points.size(); ++v) vh[v] = new_vertex(v);
            auto set_props = [&](FaceHandle f) {
                m.property(surf.prop.surface_id, f) = surf.id;
                m.property(surf.prop.patch, f) = patch_of[q];
                m.property(surf.prop.region, f) = OpenMesh::Vec2i(kNoRegion, kNoRegion);
            };
            std::vector<FaceHandle> built;
            if (build_connectivity(m, vh, sb.tris, built)) {
                for (FaceHandle f : built) set_props(f);
                sb = SurfBuild();
                continue;
            }
            // Not a manifold as it is: the faces one by one, on fresh vertices.
            m.clear();
            m.reserve(sb.points.size(), sb.tris.size() * 2 + 16, sb.tris.size());
            for (std::size_t v = 0; v < sb.points.size(); ++v) vh[v] = new_vertex(v);
            std::vector<std::size_t> refused;
            for (std::size_t t = 0; t < sb.tris.size(); ++t) {
                const auto& tr = sb.tris[t];
                const FaceHandle f = m.add_face(vh[static_cast<std::size_t>(tr[0])],
                                                vh[static_cast<std::size_t>(tr[1])],
                                                vh[static_cast<std::size_t>(tr[2])]);
                if (f.is_valid()) {
                    set_props(f);
                } else {
                    refused.push_back(t);
                }
            }
            // A face refused for the order faces came in around a vertex: once more; where a fan
            // still is not a disk, the face gets vertices of its own (same nodes: linked).
            for (std::size_t t : refused) {
                const auto& tr = sb.tris[t];
                FaceHandle f = m.add_face(vh[static_cast<std::size_t>(tr[0])],
                                          vh[static_cast<std::size_t>(tr[1])],
                                          vh[static_cast<std::size_t>(tr[2])]);
                if (!f.is_valid()) {
                    std::array<VertexHandle, 3> own;
                    for (std::size_t k = 0; k < 3; ++k) {
                        own[k] = new_vertex(static_cast<std::size_t>(tr[k]));
                    }
                    f = m.add_face(own[0], own[1], own[2]);
                    if (!f.is_valid()) {
                        failed = true;
                        continue;
                    }
                    ++isolated[q];
                }
                set_props(f);
            }
            sb = SurfBuild();
        }
    };
    {
        std::streambuf* saved = std::cerr.rdbuf(nullptr);
        std::thread helper(work);
        work();
        helper.join();
        std::cerr.rdbuf(saved);
    }
    if (failed) throw InvariantViolation("extract: an isolated stair-case face was refused");
    for (std::size_t q = 0; q < order.size(); ++q) {
        rep.isolated_faces += isolated[q];
        rep.triangles += model.surfaces[q].mesh.n_faces();
    }
    model.regions = std::move(regions);
    model.rebuild_links();
    model.assign_face_regions();
    rep.surfaces = model.surfaces.size();
    rep.nodes = static_cast<std::size_t>(next_node);
    rep.split_nodes = split_nodes;
}

template void build_staircase(const Classes<std::uint8_t>&,
                              const Frame&,
                              const std::vector<std::string>&,
                              const ExtractParams&,
                              Model&,
                              ExtractReport&);
template void build_staircase(const Classes<std::uint16_t>&,
                              const Frame&,
                              const std::vector<std::string>&,
                              const ExtractParams&,
                              Model&,
                              ExtractReport&);

}  // namespace geomesh::extract_detail
