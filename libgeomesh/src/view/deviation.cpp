// Per-vertex distance to a reference model for gm-view's deviation colouring: exact closest-point
// queries in a CGAL AABB tree of the reference's triangles.

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

#include "geomesh/core/error.h"
#include "geomesh/core/model.h"
#include "geomesh/view.h"

namespace geomesh {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P = K::Point_3;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
P to_point(const Vec3& p) { return {p[0], p[1], p[2]}; }
}  // namespace

std::vector<std::vector<double>> vertex_deviation(const Model& model, const Model& reference) {
    std::vector<Triangle> tris;
    for (const Surface& s : reference.surfaces) {
        for (auto f : s.mesh.faces()) {
            auto it = s.mesh.cfv_iter(f);
            const P a = to_point(s.mesh.point(*it)), b = to_point(s.mesh.point(*++it)),
                    c = to_point(s.mesh.point(*++it));
            if (!CGAL::collinear(a, b, c)) tris.emplace_back(a, b, c);
        }
    }
    if (tris.empty()) throw InvalidInput("the reference model has no (non-degenerate) triangle");
    Tree tree(tris.begin(), tris.end());
    tree.accelerate_distance_queries();
    std::vector<std::vector<double>> out;
    for (const Surface& s : model.surfaces) {
        std::vector<double> d(s.mesh.n_vertices(), 0.0);
        for (auto v : s.mesh.vertices()) {
            d[static_cast<std::size_t>(v.idx())] =
                std::sqrt(tree.squared_distance(to_point(s.mesh.point(v))));
        }
        out.push_back(std::move(d));
    }
    return out;
}

}  // namespace geomesh
