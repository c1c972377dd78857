// The exact core of gm-intersect: pairwise corefinement of the surfaces, in insertion order, with
// CGAL's exact-constructions kernel, so that a point made on one curve is the same rational point
// in every surface that holds it (and rounds to the same double). The only file of the stage that
// includes CGAL.

#include "intersect/corefine.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include "geomesh/core/error.h"

namespace geomesh::detail {
namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using VIndex = Mesh::Vertex_index;
using FIndex = Mesh::Face_index;
using EIndex = Mesh::Edge_index;
namespace pmp = CGAL::Polygon_mesh_processing;

struct Exact {
    Mesh mesh;
    Mesh::Property_map<EIndex, bool> constrained;
    CGAL::Bbox_3 box;
};

/// Appends the surface's vertices and triangles to `m` (a component of its own).
void add_surface(Mesh& m, const SoupSurface& s) {
    std::vector<VIndex> v;
    v.reserve(s.points.size());
    for (const Vec3& p : s.points) v.push_back(m.add_vertex(Point(p[0], p[1], p[2])));
    for (std::size_t i = 0; i < s.triangles.size(); ++i) {
        const auto& t = s.triangles[i];
        if (m.add_face(v[t[0]], v[t[1]], v[t[2]]) == Mesh::null_face()) {
            throw InvalidInput("surface '" + s.name + "': triangle " + std::to_string(i) +
                               " makes a non-manifold edge or vertex");
        }
    }
}

Exact to_exact(const SoupSurface& s) {
    Exact e;
    add_surface(e.mesh, s);
    e.constrained = e.mesh.add_property_map<EIndex, bool>("e:constrained", false).first;
    for (VIndex u : e.mesh.vertices()) e.box += e.mesh.point(u).bbox();
    return e;
}

/// Computes the exact coordinates of the vertices from `first` on and drops their construction
/// history, so that later constructions do not grow ever deeper expression DAGs.
void settle(Mesh& m, std::size_t first) {
    for (VIndex v : m.vertices()) {
        if (std::size_t(v) >= first) CGAL::exact(m.point(v));
    }
}

/// A double for an exact coordinate (GMP truncation: a function of the exact value only).
double round_down(const Kernel::FT& x) { return CGAL::to_double(CGAL::exact(x)); }

std::array<Point, 3> corners(const Mesh& m, FIndex f) {
    std::array<Point, 3> p;
    int i = 0;
    for (VIndex v : m.vertices_around_face(m.halfedge(f))) p[i++] = m.point(v);
    return p;
}

/// Whether face f of `later` lies on face g of `earlier`: coplanar, its centroid inside or on g.
/// After corefinement a coplanar overlap is bounded by constrained edges in both meshes, so such
/// faces lie wholly inside the overlap.
bool lies_on(const Mesh& later, FIndex f, const Mesh& earlier, FIndex g) {
    const auto p = corners(later, f), q = corners(earlier, g);
    for (const Point& c : p) {
        if (CGAL::orientation(q[0], q[1], q[2], c) != CGAL::COPLANAR) return false;
    }
    const Point centroid = CGAL::centroid(p[0], p[1], p[2]);
    return Kernel::Triangle_3(q[0], q[1], q[2]).has_on(centroid);
}

using FaceBox = CGAL::Box_intersection_d::Box_with_info_d<double, 3, FIndex>;

std::vector<FaceBox> face_boxes(const Mesh& m) {
    std::vector<FaceBox> boxes;
    boxes.reserve(m.number_of_faces());
    for (FIndex f : m.faces()) {
        CGAL::Bbox_3 b;
        for (VIndex v : m.vertices_around_face(m.halfedge(f))) b += m.point(v).bbox();
        boxes.emplace_back(b, f);
    }
    return boxes;
}

/// Marks the faces of `later` that lie exactly on a face of `earlier`.
void mark_covered(const Mesh& later, const Mesh& earlier, std::vector<char>& covered) {
    std::vector<FaceBox> a = face_boxes(later), b = face_boxes(earlier);
    CGAL::box_intersection_d(a.begin(), a.end(), b.begin(), b.end(),
                             [&](const FaceBox& x, const FaceBox& y) {
                                 const FIndex f = x.info(), g = y.info();
                                 if (!covered[std::size_t(f)] && lies_on(later, f, earlier, g))
                                     covered[std::size_t(f)] = 1;
                             });
}

/// The faces of one mesh that go into an output surface.
struct Part {
    const Mesh* mesh;
    std::vector<FIndex> faces;
};

/// Writes the parts into `out` as one soup whose order is given by the geometry alone (CGAL's
/// order of new elements depends on memory addresses), so that the output is reproducible. Every
/// vertex of a part's mesh is kept, used by its faces or not; where parts hold the same point,
/// the soup holds it once for each.
void write_soup(const std::vector<Part>& parts, SoupSurface& out) {
    out.points.clear();
    out.triangles.clear();
    for (const Part& part : parts) {
        const Mesh& m = *part.mesh;
        std::vector<int> index(m.number_of_vertices() + m.number_of_removed_vertices(), -1);
        for (VIndex v : m.vertices()) {
            const Point& p = m.point(v);
            index[std::size_t(v)] = int(out.points.size());
            out.points.push_back(Vec3(round_down(p.x()), round_down(p.y()), round_down(p.z())));
        }
        for (FIndex f : part.faces) {
            std::array<int, 3> t{};
            int j = 0;
            for (VIndex v : m.vertices_around_face(m.halfedge(f))) t[j++] = index[std::size_t(v)];
            out.triangles.push_back(t);
        }
    }
    std::vector<int> perm(out.points.size());
    std::iota(perm.begin(), perm.end(), 0);
    std::stable_sort(perm.begin(), perm.end(), [&](int a, int b) {
        const Vec3& p = out.points[a];
        const Vec3& q = out.points[b];
        return std::tie(p[0], p[1], p[2]) < std::tie(q[0], q[1], q[2]);
    });
    std::vector<int> rank(perm.size());
    std::vector<Vec3> sorted(perm.size());
    for (std::size_t r = 0; r < perm.size(); ++r) {
        rank[perm[r]] = int(r);
        sorted[r] = out.points[perm[r]];
    }
    out.points.swap(sorted);
    for (auto& t : out.triangles) {
        for (int& v : t) v = rank[v];
        std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    }
    std::sort(out.triangles.begin(), out.triangles.end());
}

/// Splits a surface that intersects itself into pieces that do not: each piece grows from the
/// lowest free face across edges and takes a face only if it crosses or touches none of the
/// piece's faces (the pairs of CGAL's exact self-intersection test) and leaves every vertex of
/// the piece with one fan of faces (no pinched vertex). Corefining the pieces with each other
/// and with the other surfaces then resolves the self-intersections: corefinement wants meshes
/// free of them, and a surface autorefined as a whole touches itself along its former
/// crossings (CGAL 5.5's corefinement reads out of bounds on such a mesh; its autorefinement
/// crashes where a third surface passes through a self-crossing).
std::vector<SoupSurface> split_self_intersecting(const SoupSurface& s) {
    Mesh m;
    add_surface(m, s);
    std::vector<std::pair<FIndex, FIndex>> pairs;
    pmp::self_intersections(m, std::back_inserter(pairs));
    const std::size_t nf = m.number_of_faces();
    std::vector<std::vector<std::size_t>> conflicts(nf);
    for (const auto& [f, g] : pairs) {
        conflicts[std::size_t(f)].push_back(std::size_t(g));
        conflicts[std::size_t(g)].push_back(std::size_t(f));
    }
    std::vector<int> piece(nf, -1);
    // Whether face g can join piece p: no conflict inside p, and at each vertex of g the faces
    // of p and g form one run around the vertex.
    auto can_join = [&](FIndex g, int p) {
        for (std::size_t h : conflicts[std::size_t(g)]) {
            if (piece[h] == p) return false;
        }
        for (auto h : m.halfedges_around_face(m.halfedge(g))) {
            std::vector<char> member;
            for (auto around : m.halfedges_around_target(h)) {
                const FIndex f = m.face(around);
                member.push_back(f != Mesh::null_face() && (f == g || piece[std::size_t(f)] == p));
            }
            int starts = 0;
            for (std::size_t i = 0; i < member.size(); ++i) {
                if (member[i] && !member[(i + member.size() - 1) % member.size()]) ++starts;
            }
            if (starts > 1) return false;
        }
        return true;
    };
    int pieces = 0;
    for (std::size_t seed = 0; seed < nf; ++seed) {
        if (piece[seed] >= 0) continue;
        const int p = pieces++;
        piece[seed] = p;
        std::vector<FIndex> queue{FIndex(seed)};
        for (std::size_t q = 0; q < queue.size(); ++q) {
            for (auto h : m.halfedges_around_face(m.halfedge(queue[q]))) {
                const FIndex g = m.face(m.opposite(h));
                if (g == Mesh::null_face() || piece[std::size_t(g)] >= 0 || !can_join(g, p)) {
                    continue;
                }
                piece[std::size_t(g)] = p;
                queue.push_back(g);
            }
        }
    }
    std::vector<std::vector<std::size_t>> faces_of(static_cast<std::size_t>(pieces));
    for (std::size_t f = 0; f < nf; ++f) faces_of[std::size_t(piece[f])].push_back(f);
    std::vector<SoupSurface> out(static_cast<std::size_t>(pieces));
    std::vector<int> index(s.points.size(), -1);
    for (std::size_t p = 0; p < out.size(); ++p) {
        SoupSurface& o = out[p];
        o.name = s.name;
        std::vector<int> used;
        for (std::size_t f : faces_of[p]) {
            std::array<int, 3> t = s.triangles[f];
            for (int& v : t) {
                int& i = index[std::size_t(v)];
                if (i < 0) {
                    i = int(o.points.size());
                    o.points.push_back(s.points[std::size_t(v)]);
                    used.push_back(v);
                }
                v = i;
            }
            o.triangles.push_back(t);
        }
        for (int v : used) index[std::size_t(v)] = -1;
    }
    return out;
}

}  // namespace

void corefine_all(std::vector<SoupSurface>& surfaces,
                  CorefineStats* stats,
                  const std::function<void(const std::string&)>& progress) {
    const auto t0 = std::chrono::steady_clock::now();
    CorefineStats local;
    CorefineStats& st = stats ? *stats : local;
    // The meshes to corefine, in order: each surface, or the pieces of one that intersects
    // itself, each with the index of its surface.
    std::vector<SoupSurface> split;
    std::vector<std::size_t> owner;
    for (std::size_t k = 0; k < surfaces.size(); ++k) {
        if (!surfaces[k].autorefine) {
            owner.push_back(k);
            continue;
        }
        std::vector<SoupSurface> pieces = split_self_intersecting(surfaces[k]);
        ++st.self_intersecting_surfaces;
        st.self_intersecting_pieces += pieces.size();
        for (SoupSurface& piece : pieces) {
            split.push_back(std::move(piece));
            owner.push_back(k);
        }
    }
    std::vector<Exact> ex;
    ex.reserve(owner.size());  // the property maps refer into the meshes: no reallocation
    for (std::size_t k = 0, next = 0; k < owner.size(); ++k) {
        ex.push_back(to_exact(surfaces[owner[k]].autorefine ? split[next++] : surfaces[owner[k]]));
    }
    std::vector<std::vector<std::size_t>> partners(ex.size());
    std::set<std::pair<std::size_t, std::size_t>> overlapping, intersecting;
    for (std::size_t k = 0; k < ex.size(); ++k) {
        const SoupSurface& sk = surfaces[owner[k]];
        std::size_t refined = 0;
        for (std::size_t i = 0; i < k; ++i) {
            if (!CGAL::do_overlap(ex[k].box, ex[i].box)) continue;
            partners[k].push_back(i);
            const bool other = owner[i] != owner[k];
            if (other) overlapping.emplace(owner[i], owner[k]);
            Mesh& a = ex[k].mesh;
            Mesh& b = ex[i].mesh;
            const std::size_t na = a.number_of_vertices() + a.number_of_removed_vertices();
            const std::size_t nb = b.number_of_vertices() + b.number_of_removed_vertices();
            const std::size_t fa = a.number_of_faces(), fb = b.number_of_faces();
            const SoupSurface& si = surfaces[owner[i]];
            try {
                pmp::corefine(a, b,
                              CGAL::parameters::edge_is_constrained_map(ex[k].constrained)
                                  .throw_on_self_intersection(true),
                              CGAL::parameters::edge_is_constrained_map(ex[i].constrained)
                                  .throw_on_self_intersection(true));
            } catch (const pmp::Corefinement::Self_intersection_exception&) {
                throw InvalidInput("surfaces '" + sk.name + "' and '" + si.name +
                                   "': one of them intersects itself where they cross (check "
                                   "each with gm-quality; --repair-self-intersections resolves "
                                   "it)");
            } catch (const std::exception& err) {
                throw InvalidInput("surfaces '" + sk.name + "' and '" + si.name +
                                   "': CGAL's corefinement failed (" + err.what() + ")");
            }
            settle(a, na);
            settle(b, nb);
            if (a.number_of_faces() != fa || b.number_of_faces() != fb) {
                ++refined;
                if (other) intersecting.emplace(owner[i], owner[k]);
            }
        }
        if (progress) {
            progress("inserted " + std::to_string(k + 1) + "/" + std::to_string(ex.size()) + " '" +
                     sk.name + "': " + std::to_string(partners[k].size()) + " overlapping, " +
                     std::to_string(refined) + " refined");
        }
    }
    st.pairs_overlapping = overlapping.size();
    st.pairs_intersecting = intersecting.size();
    // Coplanar overlaps: the later mesh gives way (where a surface folds onto itself, its later
    // piece).
    std::vector<std::vector<Part>> parts(surfaces.size());
    for (std::size_t k = 0; k < ex.size(); ++k) {
        std::vector<char> covered(
            ex[k].mesh.number_of_faces() + ex[k].mesh.number_of_removed_faces(), 0);
        for (std::size_t i : partners[k]) mark_covered(ex[k].mesh, ex[i].mesh, covered);
        Part part{&ex[k].mesh, {}};
        for (FIndex f : ex[k].mesh.faces()) {
            if (covered[std::size_t(f)]) {
                ++st.covered_triangles;
            } else {
                part.faces.push_back(f);
            }
        }
        parts[owner[k]].push_back(std::move(part));
    }
    for (std::size_t k = 0; k < surfaces.size(); ++k) write_soup(parts[k], surfaces[k]);
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {

using K2 = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point2 = K2::Point_2;

struct FaceInfo {
    int nesting = -1;
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K2>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K2>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K2, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Cdt =
    CGAL::Constrained_Delaunay_triangulation_2<K2, Tds, CGAL::No_constraint_intersection_tag>;

}  // namespace

std::vector<std::array<int, 3>> triangulate_polygon(
    const std::vector<std::array<double, 2>>& boundary,
    const std::vector<std::array<double, 2>>& interior) {
    Cdt cdt;
    std::vector<Cdt::Vertex_handle> bv;
    bv.reserve(boundary.size());
    for (std::size_t i = 0; i < boundary.size(); ++i) {
        bv.push_back(cdt.insert(Point2(boundary[i][0], boundary[i][1])));
        bv.back()->info() = int(i);
    }
    for (std::size_t i = 0; i < boundary.size(); ++i) {
        cdt.insert_constraint(bv[i], bv[(i + 1) % boundary.size()]);
    }
    for (std::size_t i = 0; i < interior.size(); ++i) {
        auto v = cdt.insert(Point2(interior[i][0], interior[i][1]));
        v->info() = int(boundary.size() + i);
    }
    if (cdt.number_of_vertices() != boundary.size() + interior.size()) {
        throw InvalidInput("polygon triangulation: coincident points");
    }
    // Nesting by flood fill from the infinite face across constraints: odd = inside.
    std::vector<Cdt::Face_handle> stack{cdt.infinite_face()};
    cdt.infinite_face()->info().nesting = 0;
    std::vector<Cdt::Face_handle> next;
    for (int level = 0; !stack.empty(); ++level) {
        next.clear();
        while (!stack.empty()) {
            Cdt::Face_handle f = stack.back();
            stack.pop_back();
            for (int i = 0; i < 3; ++i) {
                Cdt::Face_handle g = f->neighbor(i);
                if (g->info().nesting != -1) continue;
                if (cdt.is_constrained(Cdt::Edge(f, i))) {
                    next.push_back(g);
                } else {
                    g->info().nesting = level;
                    stack.push_back(g);
                }
            }
        }
        for (Cdt::Face_handle g : next) {
            if (g->info().nesting == -1) {
                g->info().nesting = level + 1;
                stack.push_back(g);
            }
        }
    }
    std::vector<std::array<int, 3>> out;
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
        if (f->info().nesting % 2 != 1) continue;
        out.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
    }
    // Deterministic order whatever the triangulation's internal order.
    for (auto& t : out) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    std::sort(out.begin(), out.end());
    return out;
}

std::array<int, 2> polygon_crossing(const std::vector<std::array<double, 2>>& polygon) {
    const int n = int(polygon.size());
    auto seg = [&](int i) {
        return K2::Segment_2(Point2(polygon[i][0], polygon[i][1]),
                             Point2(polygon[(i + 1) % n][0], polygon[(i + 1) % n][1]));
    };
    for (int i = 0; i < n; ++i) {
        if (seg(i).is_degenerate()) return {i, i};
    }
    for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) {
            const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
            const K2::Segment_2 a = seg(i), b = seg(j);
            if (!adjacent) {
                if (CGAL::do_intersect(a, b)) return {i, j};
                continue;
            }
            // Adjacent edges share one end; they may not fold back over each other.
            const Point2& shared = j == i + 1 ? a.target() : a.source();
            const Point2& p = j == i + 1 ? a.source() : a.target();
            const Point2& q = j == i + 1 ? b.target() : b.source();
            if (CGAL::collinear(p, shared, q) &&
                !CGAL::collinear_are_ordered_along_line(p, shared, q)) {
                return {i, j};
            }
        }
    }
    return {-1, -1};
}

int polygon_orientation(const std::vector<std::array<double, 2>>& polygon) {
    CGAL::Polygon_2<K2> poly;
    for (const auto& p : polygon) poly.push_back(Point2(p[0], p[1]));
    switch (poly.orientation()) {
        case CGAL::COUNTERCLOCKWISE:
            return 1;
        case CGAL::CLOCKWISE:
            return -1;
        default:
            return 0;
    }
}

}  // namespace geomesh::detail
