#include "geomesh/core/topology_ops.h"

#include <gtest/gtest.h>

#include "geomesh/core/error.h"
#include "geomesh/quality.h"
#include "support/shapes.h"

using namespace geomesh;

namespace {
EdgeHandle find_edge(const Surface& s, int a, int b) {
    for (auto e : s.mesh.edges()) {
        auto h = s.mesh.halfedge_handle(e, 0);
        const int u = s.mesh.property(s.prop.node, s.mesh.from_vertex_handle(h));
        const int v = s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(h));
        if ((u == a && v == b) || (u == b && v == a)) return e;
    }
    return EdgeHandle();
}
}  // namespace

TEST(TopologyOpsTest, split_on_a_shared_curve_splits_every_surface) {
    Model m = test::book_model(3);
    const auto nm = m.links.non_manifold_edges(m);
    ASSERT_FALSE(nm.empty());
    const Surface& s0 = m.surfaces[0];
    EdgeHandle e = find_edge(s0, nm[0].a, nm[0].b);
    ASSERT_TRUE(e.is_valid());
    const std::size_t faces = m.face_count();
    const Vec3 mid =
        0.5 * (s0.mesh.point(s0.mesh.from_vertex_handle(s0.mesh.halfedge_handle(e, 0))) +
               s0.mesh.point(s0.mesh.to_vertex_handle(s0.mesh.halfedge_handle(e, 0))));
    const int node = split_edge(m, 0, e, mid);
    EXPECT_EQ(m.links.occurrences(node).size(), 3u);
    EXPECT_EQ(m.face_count(), faces + 3u);
    EXPECT_EQ(m.links.non_manifold_edges(m).size(), nm.size() + 1u);
    test::expect_valid(m);
    for (const Surface& s : m.surfaces) {
        for (auto f : s.mesh.faces()) EXPECT_EQ(s.mesh.property(s.prop.surface_id, f), s.id);
    }
}

TEST(TopologyOpsTest, collapse_along_a_shared_curve_acts_on_every_surface) {
    Model m = test::book_model(3);
    const auto nm = m.links.non_manifold_edges(m);
    const Surface& s0 = m.surfaces[0];
    EdgeHandle e = find_edge(s0, nm[1].a, nm[1].b);
    HalfedgeHandle h = s0.mesh.halfedge_handle(e, 0);
    const int to = s0.mesh.property(s0.prop.node, s0.mesh.to_vertex_handle(h));
    ASSERT_TRUE(can_collapse(m, 0, h));
    const Vec3 p = s0.mesh.point(s0.mesh.to_vertex_handle(h));
    collapse_edge(m, 0, h, p);
    m.garbage_collection();
    test::expect_valid(m);
    EXPECT_EQ(m.links.non_manifold_edges(m).size(), nm.size() - 1u);
    EXPECT_EQ(m.links.occurrences(to).size(), 3u);
}

TEST(TopologyOpsTest, collapse_that_would_crack_a_linked_node_is_refused) {
    Model m = test::book_model(3);
    // An edge of page 0 from a spine node into the page: the spine node is on pages 1 and 2,
    // which do not hold the edge.
    const Surface& s0 = m.surfaces[0];
    HalfedgeHandle bad;
    for (auto h : s0.mesh.halfedges()) {
        const int from = s0.mesh.property(s0.prop.node, s0.mesh.from_vertex_handle(h));
        const int to = s0.mesh.property(s0.prop.node, s0.mesh.to_vertex_handle(h));
        if (m.links.is_linked(from) && !m.links.is_linked(to)) {
            bad = h;
            break;
        }
    }
    ASSERT_TRUE(bad.is_valid());
    EXPECT_FALSE(can_collapse(m, 0, bad));
    EXPECT_THROW(collapse_edge(m, 0, bad, Vec3(0.0)), InvalidInput);
}

TEST(TopologyOpsTest, flip_keeps_ids_and_refuses_shared_edges) {
    Model m = test::grid_model(3);
    Surface& s = m.surfaces[0];
    EdgeHandle interior;
    for (auto e : s.mesh.edges()) {
        if (!s.mesh.is_boundary(e) && can_flip(m, 0, e)) {
            interior = e;
            break;
        }
    }
    ASSERT_TRUE(interior.is_valid());
    flip_edge(m, 0, interior);
    test::expect_valid(m);
    Model book = test::book_model(3);
    const auto nm = book.links.non_manifold_edges(book);
    EXPECT_FALSE(can_flip(book, 0, find_edge(book.surfaces[0], nm[0].a, nm[0].b)));
}

TEST(TopologyOpsTest, move_node_moves_every_occurrence) {
    Model m = test::book_model(2);
    const int node = m.links.non_manifold_edges(m)[0].a;
    move_node(m, node, Vec3(0.0, 0.25, 0.0));
    test::expect_valid(m);
    for (const NodeRef& r : m.links.occurrences(node)) {
        EXPECT_EQ(m.surfaces[static_cast<std::size_t>(r.surface)].mesh.point(r.vertex),
                  Vec3(0.0, 0.25, 0.0));
    }
}

TEST(TopologyOpsTest, split_face_inherits_patch) {
    Model m = test::grid_model(2);
    Surface& s = m.surfaces[0];
    FaceHandle f = *s.mesh.faces().begin();
    const int patch = s.mesh.property(s.prop.patch, f);
    split_face(m, 0, f, s.mesh.calc_face_centroid(f));
    EXPECT_EQ(m.face_count(), 10u);
    for (auto g : s.mesh.faces()) EXPECT_EQ(s.mesh.property(s.prop.patch, g), patch);
    test::expect_valid(m);
}
