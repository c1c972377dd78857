// The input geometry: projection (CGAL AABB trees), the guard's samples and their search trees.

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "remesh/remesher.h"

namespace geomesh::remesh_detail {

namespace {

// Projection needs no exact predicates (and CGAL's exact distance comparisons would dominate
// the run time): a plain double kernel for the AABB trees.
using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

K::Point_3 P(const Vec3& v) { return K::Point_3(v[0], v[1], v[2]); }
Vec3 V(const K::Point_3& p) { return Vec3(p.x(), p.y(), p.z()); }

}  // namespace

// The input's triangles per surface and their AABB trees (for projection).
struct Reference::Trees {
    std::vector<std::vector<Triangle>> tris;
    std::vector<std::unique_ptr<Tree>> trees;
};

Reference::~Reference() = default;

Reference::Reference(const Model& m,
                     const std::map<std::uint64_t, int>& curve_of_pair,
                     const std::function<double(int, const Vec3&)>& step) {
    cgal_ = std::make_unique<Trees>();
    cgal_->trees.resize(m.surfaces.size());
    cgal_->tris.resize(m.surfaces.size());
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
                cgal_->tris[si].emplace_back(P(a), P(b), P(c));
                tri_corners_[si].push_back({a, b, c});
            }
        }
        if (!cgal_->tris[si].empty()) {
            auto& tree = cgal_->trees[si];
            tree = std::make_unique<Tree>(cgal_->tris[si].begin(), cgal_->tris[si].end());
            tree->accelerate_distance_queries();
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

Vec3 Reference::onto_surface(int s, const Vec3& p) const {
    const auto& tree = cgal_->trees[static_cast<std::size_t>(s)];
    return tree ? V(tree->closest_point(P(p))) : p;
}

Vec3 Reference::onto_curve(int curve, const Vec3& p, double radius) const {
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

void Reference::index_samples() {
    const std::size_t n = tri_corners_.size();
    if (samples_.size() >= std::numeric_limits<std::uint32_t>::max()) {
        throw InvalidInput("the input has too many nodes and faces to remesh (" +
                           std::to_string(samples_.size()) + " samples of its geometry)");
    }
    // The samples were made surface by surface.
    first_sample_.assign(n + 1, static_cast<std::uint32_t>(samples_.size()));
    for (std::size_t i = samples_.size(); i-- > 0;) {
        first_sample_[samples_[i].surface] = static_cast<std::uint32_t>(i);
    }
    for (std::size_t si = n; si-- > 0;) {
        first_sample_[si] = std::min(first_sample_[si], first_sample_[si + 1]);
    }
    sample_tree_.resize(n);
    tri_tree_.resize(n);
    tri_boxes_.resize(n);
    std::vector<Box3> boxes;
    for (std::size_t si = 0; si < n; ++si) {
        const std::size_t first = first_sample_[si], count = first_sample_[si + 1] - first;
        boxes.assign(count, Box3());
        for (std::size_t i = 0; i < count; ++i) boxes[i].extend(samples_[first + i].at);
        sample_tree_[si] = BoxTree(boxes);
        const std::vector<Sample> unordered(
            samples_.begin() + static_cast<std::ptrdiff_t>(first),
            samples_.begin() + static_cast<std::ptrdiff_t>(first + count));
        for (std::size_t slot = 0; slot < count; ++slot) {
            samples_[first + slot] = unordered[sample_tree_[si].order()[slot]];
        }
        auto& corners = tri_corners_[si];
        boxes.assign(corners.size(), Box3());
        for (std::size_t t = 0; t < boxes.size(); ++t) {
            for (const Vec3& q : corners[t]) boxes[t].extend(q);
        }
        tri_tree_[si] = BoxTree(boxes);
        const std::vector<std::array<Vec3, 3>> as_read = corners;
        auto& closest_boxes = tri_boxes_[si];
        closest_boxes.resize(corners.size());
        for (std::size_t slot = 0; slot < corners.size(); ++slot) {
            corners[slot] = as_read[tri_tree_[si].order()[slot]];
            closest_boxes[slot] = closest_point_box(corners[slot]);
        }
    }
}

}  // namespace geomesh::remesh_detail
