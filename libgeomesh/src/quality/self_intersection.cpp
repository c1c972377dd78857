// Self-intersecting triangle pairs (paper sec. 6; DESIGN.md invariant "no self-intersection").
// Candidate pairs come from CGAL's box intersection; each candidate is decided with the exact
// predicates of Epick, after taking the nodes the two faces share into account: faces of
// different surfaces meet along shared curves, so the combinatorial contact has to be told apart
// from a real intersection. Node ids (`v:node`), not vertex handles, decide what is shared.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Intersections_3/Segment_3_Triangle_3.h>
#include <CGAL/Intersections_3/Triangle_3_Triangle_3.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "geomesh/core/predicates.h"
#include "geomesh/quality.h"
#include "predicates.h"

namespace geomesh {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Segment = Kernel::Segment_3;
using Triangle = Kernel::Triangle_3;

Point to_point(const Vec3& p) { return Point(p[0], p[1], p[2]); }

struct FaceRecord {
    std::array<Point, 3> p;
    std::array<std::uint32_t, 3> node;
    std::size_t surface = 0;
    std::size_t face = 0;
};

using Box = CGAL::Box_intersection_d::Box_with_handle_d<double, 3, const FaceRecord*>;

// Whether s and t lie strictly on the same side of the plane (a, b, c).
bool strictly_one_side(
    const Point& a, const Point& b, const Point& c, const Point& s, const Point& t) {
    const CGAL::Orientation os = CGAL::orientation(a, b, c, s);
    return os != CGAL::COPLANAR && os == CGAL::orientation(a, b, c, t);
}

// Whether two non-degenerate faces meet anywhere other than in the nodes they share.
bool faces_intersect(const FaceRecord& a, const FaceRecord& b) {
    std::array<int, 3> ia{}, ib{};
    int shared = 0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            if (a.node[i] == b.node[j]) {
                ia[shared] = i;
                ib[shared] = j;
                ++shared;
                break;
            }
        }
    }
    switch (shared) {
        case 3:
            // The same triangle twice (e.g. two surfaces holding an identical face): overlapping
            // geometry.
            return true;
        case 2: {
            // Two triangles on the common edge pq meet beyond it only when they lie in one plane
            // on the same side of the edge (folded onto each other). Non-coplanar triangles meet
            // in the line of the two planes, which each one crosses in the shared edge only.
            const Point& p = a.p[ia[0]];
            const Point& q = a.p[ia[1]];
            const Point& r = a.p[3 - ia[0] - ia[1]];
            const Point& s = b.p[3 - ib[0] - ib[1]];
            if (CGAL::orientation(p, q, r, s) != CGAL::COPLANAR) {
                return false;
            }
            return CGAL::coplanar_orientation(p, q, r, s) == CGAL::POSITIVE;
        }
        case 1: {
            // The intersection of two triangles with a common vertex is convex and contains that
            // vertex; it reaches further exactly when the edge opposite the vertex in one of them
            // touches the other triangle.
            const int i = ia[0];
            const int j = ib[0];
            // Quick exact rejection: when the two other corners of one triangle lie strictly on
            // one side of the other's plane, that triangle meets the plane in the shared vertex
            // only.
            if (strictly_one_side(a.p[0], a.p[1], a.p[2], b.p[(j + 1) % 3], b.p[(j + 2) % 3]) ||
                strictly_one_side(b.p[0], b.p[1], b.p[2], a.p[(i + 1) % 3], a.p[(i + 2) % 3])) {
                return false;
            }
            const Segment ea(a.p[(i + 1) % 3], a.p[(i + 2) % 3]);
            const Segment eb(b.p[(j + 1) % 3], b.p[(j + 2) % 3]);
            const Triangle ta(a.p[0], a.p[1], a.p[2]);
            const Triangle tb(b.p[0], b.p[1], b.p[2]);
            return CGAL::do_intersect(ea, tb) || CGAL::do_intersect(eb, ta);
        }
        default:
            return CGAL::do_intersect(Triangle(a.p[0], a.p[1], a.p[2]),
                                      Triangle(b.p[0], b.p[1], b.p[2]));
    }
}

}  // namespace

bool triangles_meet(const std::array<Vec3, 3>& a,
                    const std::array<int, 3>& a_nodes,
                    const std::array<Vec3, 3>& b,
                    const std::array<int, 3>& b_nodes) {
    FaceRecord ra, rb;
    for (int i = 0; i < 3; ++i) {
        ra.p[i] = to_point(a[i]);
        rb.p[i] = to_point(b[i]);
        ra.node[i] = static_cast<std::uint32_t>(a_nodes[i]);
        rb.node[i] = static_cast<std::uint32_t>(b_nodes[i]);
    }
    return faces_intersect(ra, rb);
}

std::vector<std::array<std::size_t, 4>> self_intersecting_face_pairs(const Model& model) {
    std::vector<std::array<std::size_t, 4>> out;
    count_self_intersections(model, &out, std::numeric_limits<std::size_t>::max());
    return out;
}

std::size_t count_self_intersections(const Model& model,
                                     std::vector<std::array<std::size_t, 4>>* examples,
                                     std::size_t max_examples,
                                     std::size_t* within_surfaces,
                                     std::vector<std::size_t>* per_surface) {
    const detail::NodeKeys keys = detail::node_keys(model);

    std::size_t total_faces = 0;
    for (const Surface& surface : model.surfaces) {
        total_faces += surface.mesh.n_faces();
    }
    std::vector<FaceRecord> faces;
    faces.reserve(total_faces);
    for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
        const TriMesh& mesh = model.surfaces[s].mesh;
        for (const auto f : mesh.faces()) {
            const HalfedgeHandle h0 = mesh.halfedge_handle(f);
            const HalfedgeHandle h1 = mesh.next_halfedge_handle(h0);
            const HalfedgeHandle h2 = mesh.next_halfedge_handle(h1);
            const std::array<VertexHandle, 3> v = {
                mesh.to_vertex_handle(h0), mesh.to_vertex_handle(h1), mesh.to_vertex_handle(h2)};
            const std::array<Vec3, 3> p = {mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2])};
            // Degenerate faces violate the preconditions of CGAL's triangle predicates; they are
            // counted separately (SurfaceQuality::degenerate), not as intersections.
            if (collinear(p[0], p[1], p[2])) {
                continue;
            }
            FaceRecord rec;
            for (int i = 0; i < 3; ++i) {
                rec.p[i] = to_point(p[i]);
                rec.node[i] = keys.of_vertex[s][v[i].idx()];
            }
            if (rec.node[0] == rec.node[1] || rec.node[1] == rec.node[2] ||
                rec.node[0] == rec.node[2]) {
                continue;  // a face on a repeated node is degenerate by the link invariant
            }
            rec.surface = s;
            rec.face = static_cast<std::size_t>(f.idx());
            faces.push_back(rec);
        }
    }

    std::vector<Box> boxes;
    boxes.reserve(faces.size());
    for (const FaceRecord& rec : faces) {
        boxes.emplace_back(rec.p[0].bbox() + rec.p[1].bbox() + rec.p[2].bbox(), &rec);
    }

    // Sorting pointers is cheaper than sorting the boxes themselves (as CGAL's PMP does).
    std::vector<const Box*> box_ptrs;
    box_ptrs.reserve(boxes.size());
    for (const Box& box : boxes) {
        box_ptrs.push_back(&box);
    }

    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    const FaceRecord* base = faces.data();
    auto callback = [&](const Box* x, const Box* y) {
        const FaceRecord& a = *x->handle();
        const FaceRecord& b = *y->handle();
        if (faces_intersect(a, b)) {
            const auto i = static_cast<std::size_t>(&a - base);
            const auto j = static_cast<std::size_t>(&b - base);
            pairs.emplace_back(std::min(i, j), std::max(i, j));
        }
    };
    // Closed boxes: faces that only touch are candidates too (touching is intersecting unless
    // the contact is a shared node or edge). The cutoff is the one CGAL's PMP uses: the
    // segment tree hands small subproblems to a plain scan, which is faster on meshes.
    constexpr std::ptrdiff_t kCutoff = 2000;
    CGAL::box_self_intersection_d(box_ptrs.begin(), box_ptrs.end(), callback, kCutoff);

    // The traversal order of the box intersection is not specified: sort for determinism.
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());

    if (per_surface != nullptr) {
        per_surface->assign(model.surfaces.size(), 0);
        for (const auto& pr : pairs) {
            if (faces[pr.first].surface == faces[pr.second].surface) {
                ++(*per_surface)[faces[pr.first].surface];
            }
        }
    }
    if (within_surfaces != nullptr) {
        *within_surfaces =
            static_cast<std::size_t>(std::count_if(pairs.begin(), pairs.end(), [&](const auto& pr) {
                return faces[pr.first].surface == faces[pr.second].surface;
            }));
    }
    if (examples != nullptr) {
        examples->clear();
        const std::size_t n = std::min(max_examples, pairs.size());
        examples->reserve(n);
        for (std::size_t k = 0; k < n; ++k) {
            const FaceRecord& a = faces[pairs[k].first];
            const FaceRecord& b = faces[pairs[k].second];
            examples->push_back({a.surface, a.face, b.surface, b.face});
        }
    }
    return pairs.size();
}

}  // namespace geomesh
