#include "geomesh/quality.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "geomesh/core/error.h"
#include "geomesh/core/model.h"
#include "geomesh/core/predicates.h"

namespace geomesh {
namespace {

constexpr double kEps = 1e-9;

// One triangle per call, on surface index `s`, with the given node ids and points.
void add_triangle(Model& model,
                  std::size_t s,
                  const std::array<int, 3>& nodes,
                  const std::array<Vec3, 3>& p) {
    Surface& surface = model.surfaces[s];
    int patch = -1;
    for (const Patch& candidate : model.patches) {
        if (candidate.surface_id == surface.id) {
            patch = candidate.id;
        }
    }
    if (patch < 0) {
        patch = model.add_patch(surface.id);
    }
    std::array<VertexHandle, 3> v;
    for (int i = 0; i < 3; ++i) {
        // Reuse the vertex of a node already in this surface.
        for (const auto vh : surface.mesh.vertices()) {
            if (surface.mesh.property(surface.prop.node, vh) == nodes[i]) {
                v[i] = vh;
            }
        }
        if (!v[i].is_valid()) {
            v[i] = surface.add_vertex(p[i], nodes[i]);
        }
    }
    ASSERT_TRUE(surface.add_face(v[0], v[1], v[2], patch).is_valid());
}

std::size_t add_surface(Model& model, const std::string& name) {
    model.add_surface(name, SurfaceKind::horizon);
    return model.surfaces.size() - 1;
}

// The unit square [0,1]^2 in z = 0 as two triangles with the diagonal (0,0)-(1,1).
Model unit_square() {
    Model model;
    const std::size_t s = add_surface(model, "square");
    const Vec3 p0(0, 0, 0), p1(1, 0, 0), p2(1, 1, 0), p3(0, 1, 0);
    add_triangle(model, s, {0, 1, 2}, {p0, p1, p2});
    add_triangle(model, s, {0, 2, 3}, {p0, p2, p3});
    model.rebuild_links();
    return model;
}

// Two triangles on separate surfaces.
Model two_triangles(const std::array<int, 3>& na,
                    const std::array<Vec3, 3>& pa,
                    const std::array<int, 3>& nb,
                    const std::array<Vec3, 3>& pb) {
    Model model;
    const std::size_t a = add_surface(model, "a");
    const std::size_t b = add_surface(model, "b");
    add_triangle(model, a, na, pa);
    add_triangle(model, b, nb, pb);
    model.rebuild_links();
    return model;
}

QualityParams no_intersections() {
    QualityParams params;
    params.self_intersections = false;
    return params;
}

TEST(QualityTest, equilateral_triangle_has_sixty_degrees) {
    const auto angles =
        triangle_angles_deg(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, std::sqrt(3.0) / 2.0, 0));
    for (const double a : angles) {
        EXPECT_NEAR(a, 60.0, kEps);
    }
}

TEST(QualityTest, right_isosceles_triangle_angles) {
    const auto angles = triangle_angles_deg(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
    EXPECT_NEAR(angles[0], 90.0, kEps);
    EXPECT_NEAR(angles[1], 45.0, kEps);
    EXPECT_NEAR(angles[2], 45.0, kEps);
}

TEST(QualityTest, degenerate_triangle_angles_are_finite) {
    const auto collinear = triangle_angles_deg(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0));
    EXPECT_NEAR(collinear[0], 0.0, kEps);
    EXPECT_NEAR(collinear[1], 180.0, kEps);
    EXPECT_NEAR(collinear[2], 0.0, kEps);
    const auto point = triangle_angles_deg(Vec3(1, 1, 1), Vec3(1, 1, 1), Vec3(1, 1, 1));
    for (const double a : point) {
        EXPECT_FALSE(std::isnan(a));
        EXPECT_EQ(a, 0.0);
    }
}

TEST(QualityTest, regular_tet_min_dihedral_is_arccos_one_third) {
    const double deg =
        tet_min_dihedral_deg(Vec3(1, 1, 1), Vec3(1, -1, -1), Vec3(-1, 1, -1), Vec3(-1, -1, 1));
    EXPECT_NEAR(deg, std::acos(1.0 / 3.0) * 180.0 / std::numbers::pi, 1e-9);
    EXPECT_NEAR(deg, 70.5288, 1e-4);
}

TEST(QualityTest, right_corner_tet_min_dihedral) {
    // Dihedral angles of 90 deg along the axes and arccos(1/sqrt 3) = 54.7356 deg at the slanted
    // face.
    const double deg =
        tet_min_dihedral_deg(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1));
    EXPECT_NEAR(deg, 54.7356103172, 1e-9);
}

TEST(QualityTest, degenerate_tet_min_dihedral_is_zero) {
    EXPECT_EQ(tet_min_dihedral_deg(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)),
              0.0);
    EXPECT_EQ(tet_min_dihedral_deg(Vec3(0, 0, 0), Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)),
              0.0);
    EXPECT_EQ(tet_min_dihedral_deg(Vec3(2, 2, 2), Vec3(2, 2, 2), Vec3(2, 2, 2), Vec3(2, 2, 2)),
              0.0);
}

TEST(QualityTest, histogram_bins_clamp_values_outside_the_range) {
    DistributionBuilder builder(0.0, 1.0, 0.0, 1.0, 4);
    for (const double v : {-1.0, 0.3, 1.0, 5.0, 0.5, 0.0}) {
        builder.add(v);
    }
    const Distribution d = builder.finish();
    EXPECT_EQ(d.count, 6u);
    EXPECT_EQ(d.min, -1.0);
    EXPECT_EQ(d.max, 5.0);
    EXPECT_NEAR(d.mean, 5.8 / 6.0, kEps);
    EXPECT_EQ(d.in_band, 4u);  // 0.3, 1.0, 0.5, 0.0: the band is inclusive
    EXPECT_NEAR(d.share_in_band(), 4.0 / 6.0, kEps);
    ASSERT_EQ(d.bins.size(), 4u);
    EXPECT_EQ(d.bins[0], 2u);  // -1 (clamped) and 0
    EXPECT_EQ(d.bins[1], 1u);  // 0.3
    EXPECT_EQ(d.bins[2], 1u);  // 0.5
    EXPECT_EQ(d.bins[3], 2u);  // 1.0 (upper end) and 5 (clamped)
}

TEST(QualityTest, empty_distribution_has_nan_statistics) {
    const Distribution d = DistributionBuilder(0.5, 1.0, 0.0, 1.0, 10).finish();
    EXPECT_EQ(d.count, 0u);
    EXPECT_TRUE(std::isnan(d.min));
    EXPECT_TRUE(std::isnan(d.mean));
    EXPECT_EQ(d.share_in_band(), 0.0);
    const nlohmann::json j = to_json(d);
    EXPECT_TRUE(j["min"].is_null());
    EXPECT_TRUE(j["max"].is_null());
    EXPECT_TRUE(j["mean"].is_null());
    EXPECT_EQ(j["histogram"]["bins"].size(), 10u);
}

TEST(QualityTest, right_isosceles_triangle_measures) {
    Model model;
    const std::size_t s = add_surface(model, "t");
    add_triangle(model, s, {0, 1, 2}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)});
    model.rebuild_links();
    const QualityReport r = measure_quality(model);
    ASSERT_EQ(r.surfaces.size(), 1u);
    const SurfaceQuality& q = r.surfaces[0];
    EXPECT_EQ(q.vertices, 3u);
    EXPECT_EQ(q.triangles, 1u);
    EXPECT_EQ(q.degenerate, 0u);
    EXPECT_NEAR(q.min_angle_deg.min, 45.0, kEps);
    EXPECT_EQ(q.min_angle_deg.in_band, 1u);
    EXPECT_EQ(q.edges.edges, 3u);
    EXPECT_EQ(q.edges.open, 3u);
    EXPECT_EQ(q.edges.manifold, 0u);
    // Node ratios: 1 at the right angle, 1/sqrt 2 at the two others.
    EXPECT_EQ(q.node_ratio.count, 3u);
    EXPECT_NEAR(q.node_ratio.min, 1.0 / std::sqrt(2.0), kEps);
    EXPECT_NEAR(q.node_ratio.max, 1.0, kEps);
    EXPECT_EQ(q.node_ratio.in_band, 3u);
    EXPECT_EQ(r.self_intersecting_pairs, 0u);
}

TEST(QualityTest, unit_square_with_spacing_one_is_all_in_band) {
    const Model model = unit_square();
    QualityParams params;
    params.spacing = 1.0;
    const QualityReport r = measure_quality(model, params);
    EXPECT_TRUE(r.normalised);
    const SurfaceQuality& q = r.surfaces[0];
    // Lengths 1, 1, 1, 1, sqrt 2, all within [1/sqrt 2, sqrt 2].
    EXPECT_EQ(q.edge_length.count, 5u);
    EXPECT_NEAR(q.edge_length.min, 1.0, kEps);
    EXPECT_NEAR(q.edge_length.max, std::sqrt(2.0), kEps);
    EXPECT_NEAR(q.edge_length.mean, (4.0 + std::sqrt(2.0)) / 5.0, kEps);
    EXPECT_NEAR(q.edge_length.share_in_band(), 1.0, kEps);
    EXPECT_NEAR(q.edge_length.band_lo, 1.0 / std::sqrt(2.0), kEps);
    EXPECT_NEAR(q.edge_length.band_hi, std::sqrt(2.0), kEps);
    // 20 bins over [0, 2.5]: width 0.125, so 1 -> bin 8 and sqrt 2 -> bin 11.
    ASSERT_EQ(q.edge_length.bins.size(), 20u);
    EXPECT_EQ(q.edge_length.bins[8], 4u);
    EXPECT_EQ(q.edge_length.bins[11], 1u);
    // Node ratios: 1/sqrt 2 at the diagonal's ends, 1 at the two other corners.
    EXPECT_EQ(q.node_ratio.count, 4u);
    EXPECT_NEAR(q.node_ratio.mean, (std::sqrt(2.0) + 2.0) / 4.0, kEps);
    EXPECT_EQ(q.node_ratio.in_band, 4u);
    // Both triangles are right isosceles.
    EXPECT_EQ(q.min_angle_deg.count, 2u);
    EXPECT_NEAR(q.min_angle_deg.min, 45.0, kEps);
    EXPECT_NEAR(q.min_angle_deg.max, 45.0, kEps);
    EXPECT_EQ(q.edges.edges, 5u);
    EXPECT_EQ(q.edges.open, 4u);
    EXPECT_EQ(q.edges.manifold, 1u);
    EXPECT_EQ(r.overall.edges.edges, 5u);
    EXPECT_EQ(r.overall.edge_length.count, 5u);
    EXPECT_EQ(r.overall.vertices, 4u);
    EXPECT_EQ(r.overall.triangles, 2u);
}

TEST(QualityTest, unit_square_with_spacing_two_is_out_of_band) {
    const Model model = unit_square();
    QualityParams params;
    params.spacing = 0.5;
    const QualityReport r = measure_quality(model, params);
    const SurfaceQuality& q = r.surfaces[0];
    EXPECT_NEAR(q.edge_length.min, 2.0, kEps);
    EXPECT_EQ(q.edge_length.in_band, 0u);
    EXPECT_EQ(q.edge_length.bins.back(), 1u);  // 2 sqrt 2 > 2.5 is clamped into the last bin
}

TEST(QualityTest, vertex_spacing_normalises_edge_lengths) {
    Model model = unit_square();
    Surface& s = model.surfaces[0];
    for (const auto v : s.mesh.vertices()) {
        s.mesh.property(s.prop.spacing, v) = 2.0;
    }
    const QualityReport r = measure_quality(model, no_intersections());
    EXPECT_TRUE(r.normalised);
    EXPECT_NEAR(r.surfaces[0].edge_length.min, 0.5, kEps);
    EXPECT_NEAR(r.overall.edge_length.max, std::sqrt(2.0) / 2.0, kEps);
}

TEST(QualityTest, partial_vertex_spacing_keeps_lengths_absolute) {
    Model model = unit_square();
    Surface& s = model.surfaces[0];
    s.mesh.property(s.prop.spacing, VertexHandle(0)) = 2.0;
    const QualityReport r = measure_quality(model, no_intersections());
    EXPECT_FALSE(r.normalised);
    EXPECT_NEAR(r.surfaces[0].edge_length.min, 1.0, kEps);
}

TEST(QualityTest, without_spacing_lengths_are_absolute) {
    const Model model = unit_square();
    const QualityReport r = measure_quality(model, no_intersections());
    EXPECT_FALSE(r.normalised);
    const Distribution& d = r.surfaces[0].edge_length;
    EXPECT_EQ(d.band_lo, 0.0);
    EXPECT_TRUE(std::isinf(d.band_hi));
    EXPECT_EQ(d.in_band, 5u);
    EXPECT_EQ(d.hist_lo, 0.0);
    EXPECT_NEAR(d.hist_hi, std::sqrt(2.0), kEps);
    EXPECT_EQ(d.bins.back(), 1u);
    const nlohmann::json j = to_json(d);
    EXPECT_TRUE(j["band"][1].is_null());
}

TEST(QualityTest, degenerate_triangle_is_counted) {
    Model model;
    const std::size_t s = add_surface(model, "flat");
    add_triangle(model, s, {0, 1, 2}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 0, 0)});
    add_triangle(model, s, {0, 3, 1}, {Vec3(0, 0, 0), Vec3(0.5, -1, 0), Vec3(1, 0, 0)});
    model.rebuild_links();
    const QualityReport r = measure_quality(model);
    EXPECT_EQ(r.surfaces[0].degenerate, 1u);
    EXPECT_EQ(r.overall.degenerate, 1u);
    EXPECT_NEAR(r.surfaces[0].min_angle_deg.min, 0.0, kEps);
    // The degenerate face is not a self-intersection even though it lies on the edge (0, 1).
    EXPECT_EQ(r.self_intersecting_pairs, 0u);
}

TEST(QualityTest, crossing_triangles_intersect) {
    const Model model =
        two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)}, {3, 4, 5},
                      {Vec3(0.5, 0.5, -1), Vec3(0.5, 0.5, 1), Vec3(3, 3, 0)});
    std::vector<std::array<std::size_t, 4>> examples;
    EXPECT_EQ(count_self_intersections(model, &examples), 1u);
    ASSERT_EQ(examples.size(), 1u);
    EXPECT_EQ(examples[0], (std::array<std::size_t, 4>{0, 0, 1, 0}));
    const QualityReport r = measure_quality(model);
    EXPECT_EQ(r.self_intersecting_pairs, 1u);
    EXPECT_EQ(r.self_intersection_examples.size(), 1u);
    // The report agrees with itself: overall counts every pair, each surface the pairs it is
    // in (none within one surface here, one with the other surface).
    EXPECT_EQ(r.overall.self_intersecting_pairs, 1u);
    EXPECT_EQ(r.self_intersecting_within, 0u);
    ASSERT_EQ(r.surfaces.size(), 2u);
    for (const SurfaceQuality& q : r.surfaces) {
        EXPECT_EQ(q.self_intersecting_pairs, 0u);
        EXPECT_EQ(q.crossing_pairs_with_others, 1u);
    }
    EXPECT_EQ(self_intersecting_face_pairs(model),
              (std::vector<std::array<std::size_t, 4>>{{0, 0, 1, 0}}));
}

TEST(QualityTest, separate_triangles_do_not_intersect) {
    const Model model = two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)},
                                      {3, 4, 5}, {Vec3(0, 0, 1), Vec3(2, 0, 1), Vec3(0, 2, 1)});
    EXPECT_EQ(count_self_intersections(model), 0u);
}

TEST(QualityTest, touching_triangles_without_shared_nodes_intersect) {
    // The same corner point under two node ids: a contact the link layer does not know.
    const Model model = two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)},
                                      {3, 4, 5}, {Vec3(0, 0, 0), Vec3(-2, 0, 1), Vec3(0, -2, 1)});
    EXPECT_EQ(count_self_intersections(model), 1u);
}

TEST(QualityTest, triangles_folded_over_a_shared_edge_intersect) {
    // Coplanar, on the same side of the shared edge (0, 1): overlapping.
    const Model model = two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)},
                                      {1, 0, 3}, {Vec3(2, 0, 0), Vec3(0, 0, 0), Vec3(1, 1, 0)});
    EXPECT_EQ(count_self_intersections(model), 1u);
}

TEST(QualityTest, folded_triangles_in_one_surface_intersect) {
    Model model;
    const std::size_t s = add_surface(model, "fold");
    add_triangle(model, s, {0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)});
    add_triangle(model, s, {1, 0, 3}, {Vec3(2, 0, 0), Vec3(0, 0, 0), Vec3(1, 1, 0)});
    model.rebuild_links();
    EXPECT_EQ(count_self_intersections(model), 1u);
}

TEST(QualityTest, triangles_sharing_an_edge_without_overlap_do_not_intersect) {
    // Flat: on opposite sides of the shared edge.
    EXPECT_EQ(count_self_intersections(unit_square()), 0u);
    // Bent along the shared edge, on two surfaces.
    const Model bent = two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)},
                                     {1, 0, 3}, {Vec3(2, 0, 0), Vec3(0, 0, 0), Vec3(1, 1, 1)});
    EXPECT_EQ(count_self_intersections(bent), 0u);
}

TEST(QualityTest, triangles_sharing_a_vertex_and_piercing_intersect) {
    // The edge opposite the shared vertex of the second triangle crosses z = 0 at (0.75, 0.75),
    // inside the first triangle.
    const Model model =
        two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)}, {0, 3, 4},
                      {Vec3(0, 0, 0), Vec3(1, 0.5, -1), Vec3(0.5, 1, 1)});
    EXPECT_EQ(count_self_intersections(model), 1u);
}

TEST(QualityTest, triangles_sharing_a_vertex_only_do_not_intersect) {
    const Model model = two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)},
                                      {0, 3, 4}, {Vec3(0, 0, 0), Vec3(-1, 0, 1), Vec3(0, -1, 1)});
    EXPECT_EQ(count_self_intersections(model), 0u);
}

TEST(QualityTest, coplanar_triangles_sharing_a_vertex_and_overlapping_intersect) {
    const Model model =
        two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)}, {0, 3, 4},
                      {Vec3(0, 0, 0), Vec3(0.5, 0.2, 0), Vec3(0.2, 0.5, 0)});
    EXPECT_EQ(count_self_intersections(model), 1u);
}

TEST(QualityTest, identical_triangles_on_two_surfaces_intersect) {
    const std::array<Vec3, 3> p = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)};
    const Model model = two_triangles({0, 1, 2}, p, {0, 1, 2}, p);
    EXPECT_EQ(count_self_intersections(model), 1u);
}

TEST(QualityTest, three_surfaces_around_one_edge_make_a_non_manifold_edge) {
    Model model;
    const Vec3 a(0, 0, 0), b(1, 0, 0);
    const std::array<Vec3, 3> apex = {Vec3(0.5, 1, 0), Vec3(0.5, -0.5, 0.8), Vec3(0.5, -0.5, -0.8)};
    for (int i = 0; i < 3; ++i) {
        const std::size_t s = add_surface(model, "s" + std::to_string(i));
        add_triangle(model, s, {100, 101, 200 + i}, {a, b, apex[i]});
    }
    model.rebuild_links();
    const EdgeCounts counts = model_edge_counts(model);
    EXPECT_EQ(counts.edges, 7u);
    EXPECT_EQ(counts.non_manifold, 1u);
    EXPECT_EQ(counts.open, 6u);
    EXPECT_EQ(counts.manifold, 0u);

    const QualityReport r = measure_quality(model);
    EXPECT_EQ(r.overall.edges.non_manifold, 1u);
    EXPECT_EQ(r.overall.edges.edges, 7u);
    EXPECT_EQ(r.overall.edge_length.count, 7u);  // the shared edge once
    EXPECT_EQ(r.overall.vertices, 5u);
    EXPECT_EQ(r.overall.triangles, 3u);
    for (const SurfaceQuality& q : r.surfaces) {
        EXPECT_EQ(q.edges.edges, 3u);
        EXPECT_EQ(q.edges.open, 3u);
        EXPECT_EQ(q.edges.non_manifold, 0u);
    }
    EXPECT_EQ(r.self_intersecting_pairs, 0u);
}

TEST(QualityTest, two_surfaces_sharing_an_edge_make_it_manifold) {
    const Model model = two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)},
                                      {1, 0, 3}, {Vec3(1, 0, 0), Vec3(0, 0, 0), Vec3(0.5, -1, 0)});
    const EdgeCounts counts = model_edge_counts(model);
    EXPECT_EQ(counts.edges, 5u);
    EXPECT_EQ(counts.manifold, 1u);
    EXPECT_EQ(counts.open, 4u);
    EXPECT_EQ(counts.non_manifold, 0u);
}

TEST(QualityTest, overall_node_ratio_spans_all_surfaces) {
    // Node 0 has edges of length 1 on surface a and of length 4 on surface b.
    const Model model = two_triangles({0, 1, 2}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)},
                                      {0, 3, 4}, {Vec3(0, 0, 0), Vec3(-4, 0, 0), Vec3(0, -4, 0)});
    const QualityReport r = measure_quality(model, no_intersections());
    EXPECT_EQ(r.overall.vertices, 5u);
    EXPECT_EQ(r.overall.node_ratio.count, 5u);
    EXPECT_NEAR(r.overall.node_ratio.min, 0.25, kEps);
    EXPECT_NEAR(r.surfaces[0].node_ratio.min, 1.0 / std::sqrt(2.0), kEps);
}

TEST(QualityTest, report_json_has_every_key) {
    Model model = unit_square();
    model.regions.push_back(Region{});
    const QualityReport r = measure_quality(model);
    const nlohmann::json j = to_json(r);
    for (const char* key : {"normalised", "overall", "surfaces", "self_intersecting_pairs",
                            "self_intersection_examples", "regions"}) {
        EXPECT_TRUE(j.contains(key)) << key;
    }
    EXPECT_EQ(j["regions"], 1);
    ASSERT_EQ(j["surfaces"].size(), 1u);
    const nlohmann::json& s = j["surfaces"][0];
    for (const char* key : {"id", "name", "vertices", "triangles", "degenerate", "edge_length",
                            "node_ratio", "min_angle_deg", "edges"}) {
        EXPECT_TRUE(s.contains(key)) << key;
    }
    EXPECT_EQ(s["name"], "square");
    for (const char* key : {"edges", "open", "manifold", "non_manifold"}) {
        EXPECT_TRUE(s["edges"].contains(key)) << key;
    }
    const nlohmann::json& d = s["min_angle_deg"];
    for (const char* key :
         {"count", "min", "max", "mean", "band", "in_band", "share_in_band", "histogram"}) {
        EXPECT_TRUE(d.contains(key)) << key;
    }
    ASSERT_TRUE(d["band"].is_array());
    EXPECT_EQ(d["band"][0], 30.0);
    EXPECT_EQ(d["band"][1], 60.0);
    EXPECT_TRUE(d["histogram"].contains("lo"));
    EXPECT_TRUE(d["histogram"].contains("hi"));
    EXPECT_EQ(d["histogram"]["bins"].size(), 20u);
    EXPECT_EQ(j["overall"]["id"], -1);
    // Deterministic text.
    EXPECT_EQ(to_json(measure_quality(model)).dump(), j.dump());
}

TEST(QualityTest, histogram_svg_has_title_bars_and_band_share) {
    DistributionBuilder builder(30.0, 60.0, 0.0, 60.0, 12);
    for (const double v : {10.0, 35.0, 40.0, 45.0, 59.0}) {
        builder.add(v);
    }
    const Distribution d = builder.finish();
    const std::string svg = histogram_svg(d, "Minimum angle <triangles>", "angle [deg]");
    EXPECT_NE(svg.find("<svg"), std::string::npos);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    EXPECT_NE(svg.find("Minimum angle &lt;triangles&gt;"), std::string::npos);
    EXPECT_NE(svg.find("angle [deg]"), std::string::npos);
    EXPECT_NE(svg.find("in band: 80.0%"), std::string::npos);
    EXPECT_NE(svg.find("class=\"band\""), std::string::npos);
    EXPECT_NE(svg.find("class=\"bar\""), std::string::npos);
    EXPECT_EQ(svg, histogram_svg(d, "Minimum angle <triangles>", "angle [deg]"));
}

TEST(QualityTest, histogram_svg_of_empty_distribution) {
    const Distribution d = DistributionBuilder(0.5, 1.0, 0.0, 1.0, 10).finish();
    const std::string svg = histogram_svg(d, "Node ratio", "ratio");
    EXPECT_NE(svg.find("<svg"), std::string::npos);
    EXPECT_NE(svg.find("in band: 0.0%"), std::string::npos);
    EXPECT_EQ(svg.find("nan"), std::string::npos);
}

TEST(QualityTest, invalid_params_are_rejected) {
    QualityParams params;
    EXPECT_NO_THROW(validate(params));
    params.spacing = -1.0;
    EXPECT_THROW(validate(params), InvalidInput);
    params.spacing = std::nan("");
    EXPECT_THROW(validate(params), InvalidInput);
    params = QualityParams{};
    params.bins = 0;
    EXPECT_THROW(validate(params), InvalidInput);
    EXPECT_THROW(measure_quality(Model{}, params), InvalidInput);
}

TEST(QualityTest, empty_model_has_empty_report) {
    const QualityReport r = measure_quality(Model{});
    EXPECT_TRUE(r.surfaces.empty());
    EXPECT_EQ(r.overall.triangles, 0u);
    EXPECT_EQ(r.overall.edge_length.count, 0u);
    EXPECT_EQ(r.self_intersecting_pairs, 0u);
    EXPECT_NO_THROW((void)to_json(r).dump());
}

TEST(QualityTest, large_wavy_grid_has_no_self_intersections) {
    // About 100k triangles: the box intersection keeps this fast.
    constexpr int kN = 224;
    Model model;
    const std::size_t s = add_surface(model, "grid");
    Surface& surface = model.surfaces[s];
    const int patch = model.add_patch(surface.id);
    std::vector<VertexHandle> v;
    for (int j = 0; j <= kN; ++j) {
        for (int i = 0; i <= kN; ++i) {
            const double z = 0.3 * std::sin(0.2 * i) * std::cos(0.15 * j);
            v.push_back(surface.add_vertex(Vec3(i, j, z), j * (kN + 1) + i));
        }
    }
    for (int j = 0; j < kN; ++j) {
        for (int i = 0; i < kN; ++i) {
            const int a = j * (kN + 1) + i;
            surface.add_face(v[a], v[a + 1], v[a + kN + 2], patch);
            surface.add_face(v[a], v[a + kN + 2], v[a + kN + 1], patch);
        }
    }
    model.rebuild_links();
    EXPECT_EQ(count_self_intersections(model), 0u);
    // A fold: one more surface through the middle of the grid.
    const std::size_t t = add_surface(model, "cut");
    add_triangle(model, t, {1000000, 1000001, 1000002},
                 {Vec3(100.2, 100.3, -5), Vec3(100.4, 100.1, 5), Vec3(100.6, 100.7, 0)});
    model.rebuild_links();
    EXPECT_GE(count_self_intersections(model), 1u);
}

// PlaneSide's filter must give orientation()'s sign for every point, above all those within
// rounding of the plane at real-world coordinates (UTM metres), where the filter has to hand
// over to the exact predicate.
TEST(QualityTest, plane_side_agrees_with_the_exact_orientation) {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    int near_plane = 0, on_plane = 0;
    for (int trial = 0; trial < 200; ++trial) {
        const Vec3 origin(550000.0 + 1000.0 * unit(rng), 7816000.0 + 1000.0 * unit(rng),
                          -9000.0 + 100.0 * unit(rng));
        const double size = trial % 2 ? 100.0 : 1e-3;  // ordinary faces and slivers' scale
        // Half the planes are level (z exactly equal): points on it exactly, and an ulp off.
        const bool level = trial % 4 < 2;
        const Vec3 a = origin,
                   b = origin + size * Vec3(unit(rng), unit(rng), level ? 0.0 : unit(rng)),
                   c = origin + size * Vec3(unit(rng), unit(rng), level ? 0.0 : 0.01 * unit(rng));
        if (collinear(a, b, c)) continue;
        const PlaneSide side(a, b, c);
        for (int k = 0; k < 200; ++k) {
            // A point in the plane's span, pushed off it by 0, a few ulps or a clear distance.
            const double u = 2.0 * unit(rng), v = 2.0 * unit(rng);
            Vec3 d = a + u * (b - a) + v * (c - a);
            if (level) d[2] = a[2];
            const int mode = k % 4;
            if (mode == 1) d[2] = std::nextafter(d[2], 1e300);
            if (mode == 2) d[2] = std::nextafter(std::nextafter(d[2], -1e300), -1e300);
            if (mode == 3) d[2] += size * unit(rng);
            const int exact = orientation(a, b, c, d);
            ASSERT_EQ(side(d), exact) << "trial " << trial << " point " << k;
            near_plane += mode != 3;
            on_plane += exact == 0;
        }
    }
    // Integer planes and points: lattice points of the plane lie on it exactly, though the
    // determinant's products exceed 2^53 and round (the case the filter must hand over).
    std::uniform_int_distribution<int> big(-1000000, 1000000), small(-3, 3);
    for (int trial = 0; trial < 200; ++trial) {
        const Vec3 a(550000.0 + big(rng), 7816000.0 + big(rng), -9000.0 + big(rng));
        const Vec3 b = a + Vec3(big(rng), big(rng), big(rng));
        const Vec3 c = a + Vec3(big(rng), big(rng), big(rng));
        if (collinear(a, b, c)) continue;
        const PlaneSide side(a, b, c);
        for (int k = 0; k < 50; ++k) {
            Vec3 d = a + double(small(rng)) * (b - a) + double(small(rng)) * (c - a);
            d[k % 3] += static_cast<double>(k % 5 - 2);  // on the plane for k % 5 == 2
            const int exact = orientation(a, b, c, d);
            ASSERT_EQ(side(d), exact) << "integer trial " << trial << " point " << k;
            on_plane += exact == 0;
        }
    }
    // Points off the plane by an ulp or two were tried; many lay exactly on it.
    EXPECT_GT(near_plane, 10000);
    EXPECT_GT(on_plane, 1000);
}

}  // namespace
}  // namespace geomesh
