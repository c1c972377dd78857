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
#include <CGAL/Surface_mesh.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <numeric>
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

Exact to_exact(const SoupSurface& s) {
    Exact e;
    std::vector<VIndex> v;
    v.reserve(s.points.size());
    for (const Vec3& p : s.points) v.push_back(e.mesh.add_vertex(Point(p[0], p[1], p[2])));
    for (std::size_t i = 0; i < s.triangles.size(); ++i) {
        const auto& t = s.triangles[i];
        if (e.mesh.add_face(v[t[0]], v[t[1]], v[t[2]]) == Mesh::null_face()) {
            throw InvalidInput("surface '" + s.name + "': triangle " + std::to_string(i) +
                               " makes a non-manifold edge or vertex");
        }
    }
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

/// Marks the faces of `later` that lie exactly on a face of `earlier` (coplanar, centroid inside
/// or on it). After corefinement a coplanar overlap is bounded by constrained edges in both
/// meshes, so such faces lie wholly inside the overlap.
void mark_covered(const Mesh& later, const Mesh& earlier, std::vector<char>& covered) {
    using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, FIndex>;
    auto boxes_of = [](const Mesh& m) {
        std::vector<Box> boxes;
        boxes.reserve(m.number_of_faces());
        for (FIndex f : m.faces()) {
            CGAL::Bbox_3 b;
            for (VIndex v : m.vertices_around_face(m.halfedge(f))) b += m.point(v).bbox();
            boxes.emplace_back(b, f);
        }
        return boxes;
    };
    std::vector<Box> a = boxes_of(later), b = boxes_of(earlier);
    auto corners = [](const Mesh& m, FIndex f) {
        std::array<Point, 3> p;
        int i = 0;
        for (VIndex v : m.vertices_around_face(m.halfedge(f))) p[i++] = m.point(v);
        return p;
    };
    CGAL::box_intersection_d(a.begin(), a.end(), b.begin(), b.end(),
                             [&](const Box& x, const Box& y) {
                                 const FIndex f = x.info(), g = y.info();
                                 if (covered[std::size_t(f)]) return;
                                 const auto p = corners(later, f), q = corners(earlier, g);
                                 for (const Point& c : p) {
                                     if (CGAL::orientation(q[0], q[1], q[2], c) != CGAL::COPLANAR)
                                         return;
                                 }
                                 const Point centroid = CGAL::centroid(p[0], p[1], p[2]);
                                 if (Kernel::Triangle_3(q[0], q[1], q[2]).has_on(centroid))
                                     covered[std::size_t(f)] = 1;
                             });
}

}  // namespace

void corefine_all(std::vector<SoupSurface>& surfaces,
                  CorefineStats* stats,
                  const std::function<void(const std::string&)>& progress) {
    const auto t0 = std::chrono::steady_clock::now();
    CorefineStats local;
    CorefineStats& st = stats ? *stats : local;
    std::vector<Exact> ex;
    ex.reserve(surfaces.size());
    std::vector<std::vector<std::size_t>> partners(surfaces.size());
    for (std::size_t k = 0; k < surfaces.size(); ++k) {
        ex.push_back(to_exact(surfaces[k]));
        Exact& e = ex.back();
        if (surfaces[k].autorefine) {
            try {
                pmp::experimental::autorefine(
                    e.mesh, CGAL::parameters::edge_is_constrained_map(e.constrained));
            } catch (const std::exception& err) {
                throw InvalidInput("surface '" + surfaces[k].name +
                                   "': CGAL could not resolve its self-intersections (" +
                                   err.what() + ")");
            }
            settle(e.mesh, 0);
            ++st.autorefined_surfaces;
        }
        std::size_t refined = 0;
        for (std::size_t i = 0; i < k; ++i) {
            if (!CGAL::do_overlap(e.box, ex[i].box)) continue;
            ++st.pairs_overlapping;
            partners[k].push_back(i);
            Mesh& a = e.mesh;
            Mesh& b = ex[i].mesh;
            const std::size_t na = a.number_of_vertices() + a.number_of_removed_vertices();
            const std::size_t nb = b.number_of_vertices() + b.number_of_removed_vertices();
            const std::size_t fa = a.number_of_faces(), fb = b.number_of_faces();
            // CGAL checks both meshes near their intersection; an autorefined mesh touches
            // itself along its former self-crossings, which that check would refuse.
            const bool check = !surfaces[k].autorefine && !surfaces[i].autorefine;
            try {
                pmp::corefine(a, b,
                              CGAL::parameters::edge_is_constrained_map(e.constrained)
                                  .throw_on_self_intersection(check),
                              CGAL::parameters::edge_is_constrained_map(ex[i].constrained)
                                  .throw_on_self_intersection(check));
            } catch (const pmp::Corefinement::Self_intersection_exception&) {
                throw InvalidInput("surfaces '" + surfaces[k].name + "' and '" + surfaces[i].name +
                                   "': one of them intersects itself where they cross (check "
                                   "each with gm-quality; --repair-self-intersections resolves "
                                   "it)");
            } catch (const std::exception& err) {
                throw InvalidInput("surfaces '" + surfaces[k].name + "' and '" + surfaces[i].name +
                                   "': CGAL's corefinement failed (" + err.what() + ")");
            }
            settle(a, na);
            settle(b, nb);
            if (a.number_of_faces() != fa || b.number_of_faces() != fb) ++refined;
        }
        st.pairs_intersecting += refined;
        if (progress) {
            progress("inserted " + std::to_string(k + 1) + "/" + std::to_string(surfaces.size()) +
                     " '" + surfaces[k].name + "': " + std::to_string(partners[k].size()) +
                     " overlapping, " + std::to_string(refined) + " refined");
        }
    }
    // Coplanar overlaps: the later surface gives way.
    std::vector<std::vector<char>> covered(surfaces.size());
    for (std::size_t k = 0; k < surfaces.size(); ++k) {
        covered[k].assign(ex[k].mesh.number_of_faces() + ex[k].mesh.number_of_removed_faces(), 0);
        for (std::size_t i : partners[k]) mark_covered(ex[k].mesh, ex[i].mesh, covered[k]);
    }
    for (std::size_t k = 0; k < surfaces.size(); ++k) {
        const Mesh& m = ex[k].mesh;
        SoupSurface& out = surfaces[k];
        out.points.clear();
        out.triangles.clear();
        std::vector<int> index(m.number_of_vertices() + m.number_of_removed_vertices(), -1);
        for (VIndex v : m.vertices()) {
            const Point& p = m.point(v);
            index[std::size_t(v)] = int(out.points.size());
            out.points.push_back(Vec3(round_down(p.x()), round_down(p.y()), round_down(p.z())));
        }
        for (FIndex f : m.faces()) {
            if (covered[k][std::size_t(f)]) {
                ++st.covered_triangles;
                continue;
            }
            std::array<int, 3> t{};
            int j = 0;
            for (VIndex v : m.vertices_around_face(m.halfedge(f))) t[j++] = index[std::size_t(v)];
            out.triangles.push_back(t);
        }
        // CGAL's order of new elements depends on memory addresses: put points and triangles
        // in an order given by the geometry alone, so that the output is reproducible.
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
