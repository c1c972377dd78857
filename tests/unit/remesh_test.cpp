#include "geomesh/remesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "geomesh/core/analysis.h"
#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/io/io.h"
#include "geomesh/quality.h"
#include "remesh/remesher.h"
#include "support/data.h"
#include "support/shapes.h"

using namespace geomesh;

namespace {

// A cylinder patch (radius 10, quarter turn, height 20) from a stretched structured grid, the
// kind of triangulation seismic-derived surfaces have.
Model stretched_cylinder() {
    RawModel raw;
    raw.source = "cylinder";
    const int nu = 60, nv = 4;
    for (int j = 0; j <= nv; ++j) {
        for (int i = 0; i <= nu; ++i) {
            const double a = 0.5 * std::numbers::pi * i / nu;
            raw.points.emplace_back(10.0 * std::cos(a), 10.0 * std::sin(a), 20.0 * j / nv);
        }
    }
    RawSurface s;
    s.name = "cylinder";
    for (int j = 0; j < nv; ++j) {
        for (int i = 0; i < nu; ++i) {
            const int a = j * (nu + 1) + i;
            s.triangles.push_back({a, a + 1, a + nu + 2});
            s.triangles.push_back({a, a + nu + 2, a + nu + 1});
        }
    }
    raw.surfaces.push_back(s);
    return assemble(raw);
}

// A 20 x 20 sheet on a fine jittered grid (cells 0.25) with a narrow bump (height 0.6, width
// 0.5) at (7, 7) and a saw-tooth on its y = 0 border (teeth 0.5 apart, 0.3 deep): details
// that edges of length 2 cannot follow.
Model bumpy_sheet() {
    RawModel raw;
    raw.source = "bumpy";
    const int n = 80;
    test::add_grid(raw, "bumpy", n, 20.0, 0.0);
    for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
            Vec3& q = raw.points[static_cast<std::size_t>(j * (n + 1) + i)];
            if (j == 0) q[1] = (i % 2) ? -0.3 : 0.0;
            const double r2 = (q[0] - 7.0) * (q[0] - 7.0) + (q[1] - 7.0) * (q[1] - 7.0);
            q[2] = 0.6 * std::exp(-r2 / (2.0 * 0.25 * 0.25));
        }
    }
    return assemble(raw);
}

// Two undulating horizons over a 10 km square that pinch out along x = 0, where they share
// their nodes, and stay closer than `gap` (at x = 10 km) everywhere else, the way Drogon's
// horizons run a few metres apart. Both are triangulated on the same 100 m grid, so the upper
// one is the lower one lifted by gap * x / 10 km on every triangle: the input cannot cross. Any
// coarser chord of the undulation (200 m high, 5 km wavelength) cuts far deeper than the gap,
// so a remesher that does not check every operation against the other surface makes them cross.
Model pinching_horizons(double gap) {
    RawModel raw;
    raw.source = "pinch-out";
    const int n = 100;
    const double size = 10000.0;
    test::add_grid(raw, "lower", n, size, 0.0, SurfaceKind::horizon);
    test::add_grid(raw, "upper", n, size, 0.0, SurfaceKind::horizon);
    const std::size_t per = static_cast<std::size_t>((n + 1) * (n + 1));
    for (std::size_t k = 0; k < 2 * per; ++k) {
        Vec3& q = raw.points[k];
        q[2] = 200.0 * std::sin(2.0 * std::numbers::pi * q[0] / 5000.0) *
               std::cos(2.0 * std::numbers::pi * q[1] / 5000.0);
        if (k >= per) q[2] += gap * q[0] / size;
    }
    return assemble(raw);  // the x = 0 column is the same points: welded into a shared curve
}

RemeshParams uniform(double h) {
    RemeshParams p;
    p.sizing.spacing = h;
    return p;
}

}  // namespace

TEST(RemeshTest, uniform_spacing_on_a_stretched_grid_reaches_the_bands) {
    Model m = stretched_cylinder();
    const Model input = m;
    const RemeshReport r = remesh(m, uniform(1.0));
    test::expect_valid(m);
    QualityParams qp;
    qp.spacing = 1.0;
    const QualityReport q = measure_quality(m, qp);
    EXPECT_GE(q.overall.edge_length.share_in_band(), 0.97);
    EXPECT_GE(q.overall.min_angle_deg.share_in_band(), 0.97);
    EXPECT_EQ(q.self_intersecting_pairs, 0u);
    EXPECT_LT(r.hausdorff, 0.05);  // chord error of 1-unit edges on radius 10 is 1/80
    EXPECT_EQ(model_edge_counts(m).non_manifold, 0u);
    // The boundary is kept: same length within the chord error, corners in place.
    double before = 0.0, after = 0.0;
    for (const auto& l : boundary_loops(input, 0)) before += l.length;
    for (const auto& l : boundary_loops(m, 0)) after += l.length;
    EXPECT_NEAR(after, before, 0.01 * before);
}

// The report's JSON (gm-remesh --report) has every key its readers use, with the values of the
// report: the counters, the maps, the examples and the timings.
TEST(RemeshTest, report_json_has_every_key_with_its_value) {
    Model m = stretched_cylinder();
    RemeshReport r = remesh(m, uniform(1.0));
    r.below_10_examples.push_back({"s", Vec3(1.0, 2.0, 3.0), 7.5, "not_forced", 0.5, 0.0});
    const nlohmann::ordered_json j = to_json(r);
    std::vector<std::string> keys;
    for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
    const std::vector<std::string> want = {"input_triangles",
                                           "output_triangles",
                                           "iterations",
                                           "splits",
                                           "collapses",
                                           "flips",
                                           "moves",
                                           "refused_collapses",
                                           "refused_by_intersection",
                                           "refused_by_intersection_by_operator",
                                           "refused_by_intersection_by_kind",
                                           "refused_splits_by_angle",
                                           "refused_by_deviation",
                                           "feature_edges",
                                           "corners",
                                           "curves",
                                           "below_15_deg_at_features",
                                           "below_15_deg_interior",
                                           "below_10_deg_by_reason",
                                           "below_10_deg_examples",
                                           "max_spacing_ratio",
                                           "thickness",
                                           "hausdorff",
                                           "deviation",
                                           "input_self_intersecting_pairs",
                                           "self_intersecting_pairs",
                                           "new_crossing_pairs",
                                           "new_crossing_examples",
                                           "new_side_conflicts",
                                           "new_side_conflict_examples",
                                           "crossings_after_operation",
                                           "first_crossings",
                                           "warnings",
                                           "timings"};
    EXPECT_EQ(keys, want);
    EXPECT_EQ(j["splits"], r.splits);
    EXPECT_EQ(j["collapses"], r.collapses);
    EXPECT_EQ(j["output_triangles"], r.output_triangles);
    EXPECT_EQ(j["new_side_conflicts"], r.new_side_conflicts);
    EXPECT_EQ(j["below_15_deg_interior"], r.below_15_interior);
    EXPECT_DOUBLE_EQ(j["hausdorff"].get<double>(), r.hausdorff);
    EXPECT_DOUBLE_EQ(j["timings"]["total"].get<double>(), r.seconds_total);
    EXPECT_DOUBLE_EQ(j["timings"]["refine"].get<double>(), r.seconds_refine);
    EXPECT_EQ(j["timings"].size(), 5u);
    EXPECT_DOUBLE_EQ(j["timings"]["certify"].get<double>(), r.seconds_certify);
    EXPECT_EQ(j["deviation"]["certified"].get<bool>(), r.deviation_certified);
    EXPECT_EQ(j["deviation"]["repairs"], r.deviation_repairs);
    EXPECT_EQ(j["deviation"]["left"], r.deviation_left);
    EXPECT_EQ(j["deviation"]["relax_moves"], r.deviation_relax_moves);
    EXPECT_EQ(j["deviation"]["relax_flips"], r.deviation_relax_flips);
    EXPECT_EQ(j["deviation"]["relax_collapses"], r.deviation_relax_collapses);
    EXPECT_DOUBLE_EQ(j["deviation"]["bound"].get<double>(), r.deviation_bound);
    const auto& ex = j["below_10_deg_examples"].back();
    EXPECT_EQ(ex["surface"], "s");
    EXPECT_EQ(ex["reason"], "not_forced");
    EXPECT_DOUBLE_EQ(ex["at"][2].get<double>(), 3.0);
    EXPECT_DOUBLE_EQ(ex["min_angle_deg"].get<double>(), 7.5);
}

// With the thickness control, two plates 50 m apart are remeshed at 50 m, one 350 m from them
// at the uniform 200 m; the report names the thinnest place.
TEST(RemeshTest, thickness_control_meshes_a_thin_layer_at_its_thickness) {
    RawModel raw;
    raw.source = "layer";
    test::add_grid(raw, "low", 10, 1000.0, 0.0, SurfaceKind::horizon);
    test::add_grid(raw, "high", 10, 1000.0, 50.0, SurfaceKind::horizon);
    test::add_grid(raw, "far", 10, 1000.0, 400.0, SurfaceKind::horizon);
    Model m = assemble(std::move(raw));
    RemeshParams p = uniform(200.0);
    p.sizing.thickness = 1.0;
    const RemeshReport r = remesh(m, p);
    test::expect_valid(m);
    for (std::size_t s = 0; s < 3; ++s) {
        const TriMesh& mesh = m.surfaces[s].mesh;
        const double h = s < 2 ? 50.0 : 200.0;
        std::size_t in_band = 0;
        for (auto e : mesh.edges()) {
            const double l = mesh.calc_edge_length(e) / h;
            in_band += l >= std::sqrt(0.5) && l <= std::sqrt(2.0);
        }
        EXPECT_GE(static_cast<double>(in_band) / static_cast<double>(mesh.n_edges()), 0.9)
            << m.surfaces[s].name;
    }
    EXPECT_GT(r.thickness_limited, 0u);
    EXPECT_NEAR(r.thickness_min_spacing, 50.0, 1e-9);
    EXPECT_NE(r.thickness_thinnest.find("facing"), std::string::npos) << r.thickness_thinnest;
    const auto j = to_json(r);
    EXPECT_EQ(j["thickness"]["limited"], r.thickness_limited);
    EXPECT_EQ(j["thickness"]["thinnest"], r.thickness_thinnest);
}

TEST(RemeshTest, preserves_surface_ids_patches_and_names) {
    Model m = test::book_model(6);
    m.surfaces[1].id = 41;
    for (auto f : m.surfaces[1].mesh.faces())
        m.surfaces[1].mesh.property(m.surfaces[1].prop.surface_id, f) = 41;
    for (Patch& p : m.patches) {
        if (p.surface_id == 1) p.surface_id = 41;
    }
    remesh(m, uniform(0.1));
    test::expect_valid(m);
    EXPECT_EQ(m.surfaces[1].id, 41);
    EXPECT_EQ(m.surfaces[2].name, "page2");
}

TEST(RemeshTest, shared_curve_is_remeshed_once_for_every_surface) {
    Model m = test::book_model(4);
    remesh(m, uniform(0.1));
    test::expect_valid(m);
    // The spine (x = z = 0, y in [0, 1]) is refined to ~10 edges, each held by all 3 pages.
    const auto nm = m.links.non_manifold_edges(m);
    EXPECT_GE(nm.size(), 7u);
    EXPECT_LE(nm.size(), 14u);
    for (const NodePair& e : nm) {
        EXPECT_EQ(m.links.fan_size(m, e), 3);
        EXPECT_EQ(m.links.edge_occurrences(m, e).size(), 3u);
    }
    const auto curves = m.links.curves(m);
    ASSERT_EQ(curves.size(), 1u);
    EXPECT_EQ(curves[0].surfaces.size(), 3u);
    EXPECT_EQ(model_edge_counts(m).non_manifold, nm.size());
}

TEST(RemeshTest, coarsening_keeps_corners_and_the_domain) {
    Model m = test::grid_model(40, 1.0);
    remesh(m, uniform(0.25));
    test::expect_valid(m);
    const auto loops = boundary_loops(m, 0);
    ASSERT_EQ(loops.size(), 1u);
    EXPECT_NEAR(loops[0].length, 4.0, 1e-9);  // the square stays a square
    EXPECT_EQ(loops[0].corners.size(), 4u);
    EXPECT_LT(m.face_count(), 2u * 40 * 40 / 8);
}

TEST(RemeshTest, curvature_control_refines_where_the_surface_bends) {
    Model m = stretched_cylinder();
    RemeshParams p;
    p.sizing.spacing = 4.0;
    p.sizing.curvature_tolerance = 0.05;  // radius 10: chord 2 sqrt(0.05 * 19.95) ~ 2
    p.sizing.min_spacing = 0.5;
    p.sizing.max_spacing = 4.0;
    const RemeshReport r = remesh(m, p);
    test::expect_valid(m);
    const Surface& s = m.surfaces[0];
    double mean = 0.0;
    std::size_t n = 0;
    for (auto v : s.mesh.vertices()) {
        mean += s.mesh.property(s.prop.spacing, v);
        ++n;
    }
    mean /= static_cast<double>(n);
    EXPECT_NEAR(mean, 2.0, 0.3);  // the curvature spacing, not the 4.0 uniform one
    EXPECT_LE(r.max_spacing_ratio, 1.5);
}

TEST(RemeshTest, bad_parameters_are_refused) {
    Model m = test::grid_model(2);
    RemeshParams p;
    EXPECT_THROW(remesh(m, p), InvalidInput);  // no spacing
    p.sizing.spacing = 1.0;
    p.relaxation = 0.0;
    EXPECT_THROW(remesh(m, p), InvalidInput);
    p.relaxation = 0.5;
    p.ridge_angle_deg = 200.0;
    EXPECT_THROW(remesh(m, p), InvalidInput);
    RemeshParams q;
    EXPECT_THROW(remesh_from_json(q, nlohmann::json::parse(R"({"spacing": 1, "bogus": 2})")),
                 InvalidInput);
    remesh_from_json(q, nlohmann::json::parse(R"({"spacing": 2, "smooth_iterations": 3})"));
    EXPECT_EQ(q.sizing.spacing, 2.0);
    EXPECT_EQ(q.smooth_iterations, 3);
}

// A flat 20 x 20 plate whose border x = 0 has V notches 0.25 deep and 2 wide every 4 units
// (its nodes 0.25 apart): the border turns by 28 degrees at a notch's tip, so no corner is kept
// there, and a border edge of the result from one side of a notch to the other lies 0.24 from
// the input at the notch's mouth, while every node and centroid of the input is on the result.
// The plate is flat, so the distances lie at the borders.
Model notched_plate() {
    RawModel raw;
    raw.source = "notched";
    const int n = 80;
    test::add_grid(raw, "plate", n, 20.0, 0.0);
    for (int j = 0; j <= n; ++j) {
        Vec3& q = raw.points[static_cast<std::size_t>(j * (n + 1))];
        const double y = q[1], centre = 4.0 * std::floor(y / 4.0) + 2.0;
        q[0] = 0.25 * std::max(0.0, 1.0 - std::abs(y - centre));
    }
    return assemble(raw);
}

// The guard bounds every point of the result, not only its nodes and face centroids: a border
// edge of the result that cuts across a notch of the input is checked along its length. The
// distance is certified both ways (hausdorff_sample's upper bound, by refinement).
TEST(RemeshTest, hausdorff_guard_holds_along_border_edges_over_notches) {
    for (double h : {1.0, 2.0, 3.0}) {
        const Model input = notched_plate();
        Model m = input;
        const RemeshReport r = remesh(m, uniform(h));
        test::expect_valid(m);
        EXPECT_GT(r.refused_by_deviation, 0u);
        const HausdorffSample d = hausdorff_sample(m, input, 4, 0.01);
        EXPECT_LE(d.distance, d.upper);
        EXPECT_LE(d.upper, 0.05 * h * 1.01) << "h " << h << ": " << d.distance << " at " << d.at
                                            << (d.from_first ? " (result)" : " (input)");
    }
}

// A 20 x 20 sheet on a fine grid (cells 0.25) folded in egg-box waves 0.3 high, `wave` long in x
// and 1.3 x that in y: remeshed at 1 with wave = 3, faces span half a wave, and between the
// guard's samples they pass up to 0.064 from the input (tolerance 0.05).
Model egg_box(double wave) {
    RawModel raw;
    raw.source = "egg-box";
    test::add_grid(raw, "egg-box", 80, 20.0, 0.0);
    for (Vec3& q : raw.points) {
        q[2] = 0.3 * std::sin(2.0 * std::numbers::pi * q[0] / wave) *
               std::cos(2.0 * std::numbers::pi * q[1] / (1.3 * wave));
    }
    return assemble(raw);
}

namespace {

// Surfaces the guard's samples leave farther than the tolerance between them: the egg box at
// 1, the bumpy sheet at 2.
struct DeviationCase {
    Model input;
    double h;
};
std::vector<DeviationCase> deviation_cases() {
    std::vector<DeviationCase> cases;
    cases.push_back({egg_box(3.0), 1.0});
    cases.push_back({bumpy_sheet(), 2.0});
    return cases;
}

}  // namespace

// The last pass proves the deviation at every point, both ways (issue 17): where the guard's
// samples alone let the result pass farther than the tolerance from the input (inside faces
// over a fold, between the samples of the input), it finds the place and mends it, and the
// bound it reports holds against gm-quality's own branch and bound (hausdorff_sample).
TEST(RemeshTest, last_pass_proves_the_deviation_at_every_point) {
    for (const DeviationCase& c : deviation_cases()) {
        const double tol = 0.05 * c.h;
        RemeshParams p = uniform(c.h);
        p.certify = false;
        Model off = c.input;
        const RemeshReport r_off = remesh(off, p);
        EXPECT_FALSE(r_off.deviation_certified);
        const HausdorffSample d_off = hausdorff_sample(off, c.input, 4, 0.01);
        EXPECT_GT(d_off.distance, 1.1 * tol) << "the pass has something to do: the test can fail";
        p.certify = true;
        Model on = c.input;
        const RemeshReport r = remesh(on, p);
        test::expect_valid(on);
        EXPECT_TRUE(r.deviation_certified);
        EXPECT_GT(r.deviation_repairs, 0u);
        // Some places lie within a quarter of the spacing of a corner, which moves there
        // (egg box: 7 of 125 repairs; bumpy sheet: 1 of 2).
        EXPECT_GT(r.deviation_moves, 0u);
        EXPECT_LE(r.deviation_moves, r.deviation_repairs);
        EXPECT_EQ(r.deviation_left, 0u);
        EXPECT_LE(r.deviation_bound, tol * 1.01 * (1.0 + 1e-12));
        const HausdorffSample d = hausdorff_sample(on, c.input, 4, 0.01);
        EXPECT_LE(d.distance, r.deviation_bound)
            << d.at << (d.from_first ? " (result)" : " (input)");
        EXPECT_LE(d.upper, tol * 1.01 * 1.01);
        EXPECT_EQ(r.new_crossing_pairs, 0u);
    }
}

// After the proof, the nodes the mends made and their neighbours are smoothed, swapped and
// collapsed where that improves them; each change is proven again, so the bound still holds at
// every point (hausdorff_sample's own bound, not the report's), and the triangles are better
// than as mended.
TEST(RemeshTest, relaxing_the_mends_keeps_the_proof_and_betters_the_triangles) {
    for (const DeviationCase& c : deviation_cases()) {
        const double tol = 0.05 * c.h;
        RemeshParams p = uniform(c.h);
        QualityParams qp;
        qp.spacing = c.h;
        p.relax_mends = false;
        Model off = c.input;
        const RemeshReport r_off = remesh(off, p);
        const QualityReport q_off = measure_quality(off, qp);
        p.relax_mends = true;
        Model on = c.input;
        const RemeshReport r = remesh(on, p);
        test::expect_valid(on);
        const QualityReport q = measure_quality(on, qp);
        EXPECT_EQ(r.deviation_repairs, r_off.deviation_repairs) << "the same mends, then relaxed";
        EXPECT_GT(r.deviation_relax_moves + r.deviation_relax_flips + r.deviation_relax_collapses,
                  0u);
        EXPECT_TRUE(r.deviation_certified);
        EXPECT_EQ(r.deviation_left, 0u);
        EXPECT_LE(r.deviation_bound, tol * 1.01 * (1.0 + 1e-12));
        const HausdorffSample d = hausdorff_sample(on, c.input, 4, 0.01);
        EXPECT_LE(d.upper, tol * 1.01 * 1.01) << d.at << (d.from_first ? " (result)" : " (input)");
        EXPECT_EQ(r.new_crossing_pairs, 0u);
        const double a_off = q_off.overall.min_angle_deg.share_in_band(),
                     a_on = q.overall.min_angle_deg.share_in_band();
        const double e_off = q_off.overall.edge_length.share_in_band(),
                     e_on = q.overall.edge_length.share_in_band();
        EXPECT_GE(a_on, a_off);
        EXPECT_GE(e_on, e_off);
        EXPECT_GT(a_on + e_on, a_off + e_off);
        std::printf(
            "relaxed mends (h %.0f): angles in band %.4f -> %.4f, edges %.4f -> %.4f, "
            "%zu moves, %zu swaps, %zu collapses\n",
            c.h, a_off, a_on, e_off, e_on, r.deviation_relax_moves, r.deviation_relax_flips,
            r.deviation_relax_collapses);
    }
}

// The pass runs on several threads; the result is the same for any number of them.
TEST(RemeshTest, last_pass_gives_the_same_result_on_any_number_of_threads) {
    const Model input = egg_box(3.0);
    std::vector<std::vector<Vec3>> points;
    for (int threads : {1, 2, 5}) {
        RemeshParams p = uniform(1.0);
        p.threads = threads;
        Model m = input;
        const RemeshReport r = remesh(m, p);
        EXPECT_GT(r.deviation_repairs, 0u);
        std::vector<Vec3> pts;
        for (auto f : m.surfaces[0].mesh.faces()) {
            for (auto v : m.surfaces[0].mesh.fv_range(f))
                pts.push_back(m.surfaces[0].mesh.point(v));
        }
        points.push_back(pts);
    }
    EXPECT_EQ(points[0], points[1]);
    EXPECT_EQ(points[0], points[2]);
}

// points_beyond against brute force: a coarse sheet (32 triangles) through the egg box's waves,
// each triangle sampled on a barycentric grid and every sample's distance taken to every
// triangle; each triangle's tolerance 3% below or above its sampled largest distance, so that
// a bound too small, or a proof too eager, shows. A triangle left out is within its tolerance
// (times 1 + slack) at every sample; one returned has a point beyond its tolerance at the
// distance it says and no sample beyond its bound. With a budget of one piece, the triangles it
// cannot settle come back unsettled with a bound no sample exceeds.
TEST(RemeshTest, points_beyond_agrees_with_brute_force) {
    const Model box = egg_box(5.0);
    std::vector<std::array<Vec3, 3>> to;
    for (auto f : box.surfaces[0].mesh.faces()) {
        std::array<Vec3, 3> t;
        int k = 0;
        for (auto v : box.surfaces[0].mesh.fv_range(f)) {
            t[static_cast<std::size_t>(k++)] = box.surfaces[0].mesh.point(v);
        }
        to.push_back(t);
    }
    const TriangleGrid grid(to);
    std::vector<std::array<Vec3, 3>> from;
    const int n = 4;
    const double step = 20.0 / n;
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            const double z = 0.1 * (i + j);  // a tilted sheet through the waves
            const Vec3 a(i * step, j * step, z), b((i + 1) * step, j * step, z + 0.1),
                c((i + 1) * step, (j + 1) * step, z + 0.2), d(i * step, (j + 1) * step, z + 0.1);
            from.push_back({a, b, c});
            from.push_back({a, c, d});
        }
    }
    auto exact = [&](const Vec3& x) {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& t : to) {
            best = std::min(best, (closest_on_triangle(x, t[0], t[1], t[2]).point - x).norm());
        }
        return best;
    };
    std::vector<double> sampled(from.size(), 0.0), tols(from.size());
    for (std::size_t i = 0; i < from.size(); ++i) {
        const auto& t = from[i];
        const int m = 24;
        for (int u = 0; u <= m; ++u) {
            for (int v = 0; u + v <= m; ++v) {
                sampled[i] = std::max(sampled[i], exact(t[0] + (t[1] - t[0]) * (double(u) / m) +
                                                        (t[2] - t[0]) * (double(v) / m)));
            }
        }
        tols[i] = sampled[i] * (i % 2 ? 0.97 : 1.03);
    }
    const double slack = 0.01;
    double upper = 0.0;
    const std::vector<FarPoint> far = points_beyond(from, tols, grid, 1u << 16, slack, &upper);
    std::size_t proven = 0;
    for (std::size_t i = 0; i < from.size(); ++i) {
        auto it = std::find_if(far.begin(), far.end(),
                               [&](const FarPoint& p) { return p.triangle == i; });
        if (it == far.end()) {
            ++proven;
            EXPECT_LE(sampled[i], tols[i] * (1.0 + slack) + 1e-12) << "triangle " << i;
            EXPECT_LE(sampled[i], upper + 1e-12);
            continue;
        }
        EXPECT_FALSE(it->unsettled) << "triangle " << i;
        EXPECT_GT(it->distance, tols[i]);
        EXPECT_NEAR(exact(it->at), it->distance, 1e-12);
        EXPECT_LE(sampled[i], it->bound + 1e-12) << "triangle " << i;
        EXPECT_LE(it->distance, it->bound);
    }
    // Those 3% below their largest distance are all beyond (a proof there would be false);
    // some 3% above are proven.
    for (std::size_t i = 1; i < from.size(); i += 2) {
        EXPECT_TRUE(
            std::any_of(far.begin(), far.end(), [&](const FarPoint& p) { return p.triangle == i; }))
            << "triangle " << i;
    }
    EXPECT_GT(proven, 0u);
    // One piece each: unsettled where the first bound does not settle, never proven wrongly.
    const std::vector<FarPoint> rough = points_beyond(from, tols, grid, 1, slack);
    std::size_t unsettled = 0;
    for (const FarPoint& p : rough) {
        unsettled += p.unsettled;
        EXPECT_LE(sampled[p.triangle], p.bound + 1e-12) << "triangle " << p.triangle;
    }
    for (std::size_t i = 0; i < from.size(); ++i) {
        if (std::none_of(rough.begin(), rough.end(),
                         [&](const FarPoint& p) { return p.triangle == i; })) {
            EXPECT_LE(sampled[i], tols[i] * (1.0 + slack) + 1e-12) << "triangle " << i;
        }
    }
    EXPECT_GT(unsettled, 0u);
    // Nothing to be near: every triangle back, unsettled.
    const TriangleGrid none(std::vector<std::array<Vec3, 3>>{});
    const std::vector<FarPoint> all = points_beyond(from, tols, none, 16, slack);
    EXPECT_EQ(all.size(), from.size());
}

// The Hausdorff guard: no operation may leave a node or face centroid of the input farther
// than max_deviation_rel x spacing from the result (nor a new face centroid from the input).
TEST(RemeshTest, hausdorff_guard_keeps_bumps_and_jagged_borders) {
    RemeshParams p = uniform(2.0);
    Model guarded = bumpy_sheet();
    const RemeshReport r = remesh(guarded, p);
    test::expect_valid(guarded);
    EXPECT_LE(r.hausdorff, 0.05 * 2.0 * (1.0 + 1e-9));
    EXPECT_GT(r.refused_by_deviation, 0u);
    EXPECT_EQ(count_self_intersections(guarded), 0u);
    // The bump's top node and the teeth survive.
    bool top = false;
    std::size_t teeth = 0;
    for (auto v : guarded.surfaces[0].mesh.vertices()) {
        const Vec3 q = guarded.surfaces[0].mesh.point(v);
        top = top || q[2] > 0.6 - 0.1;
        teeth += q[1] < -0.3 + 0.1;
    }
    EXPECT_TRUE(top);
    EXPECT_GE(teeth, 20u);
    // Without the guard the same run cuts them off: the test can fail.
    p.max_deviation_rel = 0.0;
    Model free = bumpy_sheet();
    const RemeshReport rf = remesh(free, p);
    EXPECT_GT(rf.hausdorff, 2.0 * r.hausdorff);
    EXPECT_EQ(rf.refused_by_deviation, 0u);
    // Away from the details the guard changes nothing: the edges there are in the band.
    const TriMesh& mesh = guarded.surfaces[0].mesh;
    std::size_t away = 0, in_band = 0;
    for (auto e : mesh.edges()) {
        auto h = mesh.halfedge_handle(e, 0);
        const Vec3 mid =
            0.5 * (mesh.point(mesh.from_vertex_handle(h)) + mesh.point(mesh.to_vertex_handle(h)));
        if (mid[1] < 3.0 || (mid - Vec3(7.0, 7.0, 0.0)).norm() < 3.0) continue;
        ++away;
        const double l = mesh.calc_edge_length(e) / 2.0;
        in_band += l >= 1.0 / std::numbers::sqrt2 && l <= std::numbers::sqrt2;
    }
    EXPECT_GT(away, 100u);
    EXPECT_GE(static_cast<double>(in_band), 0.95 * static_cast<double>(away));
}

TEST(RemeshTest, horizons_closer_than_the_spacing_never_cross) {
    // 2 m apart at most: under 1% of every spacing below.
    const Model input = pinching_horizons(2.0);
    ASSERT_EQ(count_self_intersections(input), 0u);
    ASSERT_EQ(input.links.shared_edges().size(), 100u);  // the pinch-out line
    for (double h : {250.0, 500.0, 1000.0}) {
        Model m = input;
        RemeshParams p = uniform(h);
        // The diagnosis at the middle spacing: no operator may make a crossing at any step.
        p.check_every_operation = h == 500.0;
        const RemeshReport r = remesh(m, p);
        test::expect_valid(m);
        // Counted on the result, not by the remesher's bookkeeping.
        std::vector<std::array<std::size_t, 4>> examples;
        EXPECT_EQ(count_self_intersections(m, &examples, 1), 0u) << "spacing " << h;
        EXPECT_EQ(r.self_intersecting_pairs, 0u);
        EXPECT_EQ(r.new_crossing_pairs, 0u);
        EXPECT_TRUE(r.crossings_after_operation.empty())
            << r.crossings_after_operation.begin()->first << ": " << r.first_crossings.front();
        // A regression test per cause of the crossings gm-remesh made on Drogon: each operator's
        // check (flips and split projections were not checked at all) and each kind of contact
        // (the new fans of the two surfaces at a shared node were not checked against each
        // other; faces of another surface were excused where they touched the old fan; faces
        // sharing a node were skipped in moves) had crossings to refuse here, and refused them.
        for (const char* op : {"collapse", "flip", "move", "split"})
            EXPECT_GT(r.refused_by_intersection_by_operator.count(op), 0u) << op << " at " << h;
        for (const char* kind : {"new faces of two surfaces", "a face of another surface",
                                 "a face of another surface sharing a node"}) {
            EXPECT_GT(r.refused_by_intersection_by_kind.count(kind), 0u) << kind << " at " << h;
        }
        // Still a remeshing: the spacing is reached over most of the surfaces (at 1000 m, 80%:
        // chords that keep 2 m apart over a 200 m undulation need nodes at both surfaces).
        QualityParams qp;
        qp.spacing = h;
        EXPECT_GE(measure_quality(m, qp).overall.edge_length.share_in_band(), 0.75) << h;
    }
}

TEST(RemeshTest, surfaces_that_crossed_in_the_input_may_cross_and_it_is_said) {
    // Two perpendicular sheets crossing along x = 5.3 (raw faults before gm-intersect): a finer
    // mesh crosses in more triangle pairs along the same line. Nothing new crosses, so the
    // result is kept, but the larger count is a warning.
    RawModel raw;
    raw.source = "crossing sheets";
    test::add_grid(raw, "flat", 2, 10.0, 0.0);
    test::add_grid(raw, "wall", 2, 10.0, 0.0);
    const std::size_t per = 9;
    for (std::size_t k = per; k < 2 * per; ++k) {
        Vec3& q = raw.points[k];
        q = Vec3(5.3, q[1], q[0] - 5.2);  // the plane x = 5.3, z from -5.2 to 4.8
    }
    Model m = assemble(raw);
    const RemeshReport r = remesh(m, uniform(1.0));
    test::expect_valid(m);
    EXPECT_GT(r.input_self_intersecting_pairs, 0u);
    EXPECT_EQ(r.new_crossing_pairs, 0u);
    EXPECT_GT(r.self_intersecting_pairs, r.input_self_intersecting_pairs);
    EXPECT_EQ(r.self_intersecting_pairs, count_self_intersections(m));
    ASSERT_EQ(r.warnings.size(), 1u);
    EXPECT_NE(r.warnings[0].find("more than the input's"), std::string::npos) << r.warnings[0];
}

TEST(RemeshTest, output_is_deterministic) {
    Model a = stretched_cylinder(), b = stretched_cylinder();
    remesh(a, uniform(1.5));
    remesh(b, uniform(1.5));
    std::ostringstream sa, sb;
    write_model(a, sa, Format::inp);
    write_model(b, sb, Format::inp);
    EXPECT_EQ(sa.str(), sb.str());
}

// Real data: a multi-surface model whose surfaces share curves stays conforming.
class RemeshRingTest : public ::testing::TestWithParam<double> {};

TEST_P(RemeshRingTest, model_a2_stays_conforming) {
    GM_REQUIRE_DATA("ringmesh-models/modelA2.ml");
    Model m = read_model((test::shared_data() / "ringmesh-models/modelA2.ml").string());
    const std::size_t regions = m.regions.size();
    const RemeshReport r = remesh(m, uniform(GetParam()));
    test::expect_valid(m);
    const EdgeCounts e = model_edge_counts(m);
    EXPECT_EQ(e.open, 0u);          // every region stays closed
    EXPECT_GT(e.non_manifold, 0u);  // faults and horizons still meet on shared curves
    EXPECT_EQ(e.non_manifold, m.links.non_manifold_edges(m).size());
    EXPECT_EQ(m.regions.size(), regions);
    EXPECT_EQ(count_self_intersections(m), 0u);
    EXPECT_LT(r.hausdorff, 0.05 * GetParam());
    // Every region is still bounded by closed patches: each side's faces exist.
    m.assign_face_regions();
    for (const Region& reg : m.regions) {
        for (const RegionSide& side : reg.sides) {
            EXPECT_NE(m.find_patch(side.patch), nullptr);
        }
    }
}

// Real data: RING A4 at 300 m with the thickness control, which there asks for 40-75 m on
// long input triangles of the horizons near the model's top and faults. Before the split pass
// refused splits that halve a poor triangle's height over an edge it could not split, it drove
// nodes onto such edges some fifty times over and left triangles of 1e-14 deg (and TetGen
// crashed on them); what stays below 10 deg now is a handful, the smallest the 3.1-deg corner
// where two curves meet on F2.
TEST(RemeshRealDataTest, thickness_control_on_ring_a4_leaves_no_degenerate_triangles) {
    GM_REQUIRE_DATA("ringmesh-models/modelA4.ml");
    Model m = read_model((test::shared_data() / "ringmesh-models/modelA4.ml").string());
    RemeshParams p = uniform(300.0);
    p.sizing.thickness = 1.0;
    const RemeshReport r = remesh(m, p);
    test::expect_valid(m);
    EXPECT_GT(r.thickness_limited, 0u);
    EXPECT_GT(r.refused_splits_by_angle, 0u);
    EXPECT_EQ(count_self_intersections(m), 0u);
    const QualityReport q = measure_quality(m, QualityParams{});
    EXPECT_GE(q.overall.min_angle_deg.min, 3.0);
    std::size_t below_10 = 0;
    for (const auto& [reason, n] : r.below_10_by_reason) below_10 += n;
    EXPECT_LE(below_10, 20u);
    EXPECT_LE(r.below_10_by_reason.count("not_forced") ? r.below_10_by_reason.at("not_forced") : 0u,
              6u);
}

INSTANTIATE_TEST_SUITE_P(Spacings,
                         RemeshRingTest,
                         ::testing::Values(800.0, 1200.0),
                         [](const ::testing::TestParamInfo<double>& p) {
                             return "h" + std::to_string(static_cast<int>(p.param));
                         });

TEST(RemeshRealDataTest, cfm_faults_at_1000m) {
    GM_REQUIRE_DATA("scec-cfm7-wtra/native");
    std::vector<std::string> files;
    for (const auto& f :
         std::filesystem::directory_iterator(test::shared_data() / "scec-cfm7-wtra/native")) {
        files.push_back(f.path().string());
    }
    std::sort(files.begin(), files.end());
    const Model input = read_models(files);
    Model m = input;
    std::vector<std::size_t> before;
    count_self_intersections(m, nullptr, 0, nullptr, &before);
    const RemeshReport r = remesh(m, uniform(1000.0));
    test::expect_valid(m);
    QualityParams qp;
    qp.spacing = 1000.0;
    const QualityReport q = measure_quality(m, qp);
    // The issue's figures, with the Hausdorff guard on (the default). It keeps the input's folds
    // and jagged borders (Santa Monica thrust, Santa Susana), which 1000 m edges cannot follow
    // within 50 m: the edges there stay shorter. Since the guard checks the result's border
    // edges along their length and the input's long edges between their ends, 98.9% of the
    // edges were in band and 99.3% of the angles (99.3% and 99.5% when the result was 268 m off
    // the input between the guard's samples; 99.6% with the guard off, 435 m off); since the
    // last pass proves the distance at every point and puts nodes in where it is beyond (about
    // 550 of them, issue 17), 98.0% and 98.0%.
    EXPECT_GE(q.overall.edge_length.share_in_band(), 0.975);
    EXPECT_GE(q.overall.min_angle_deg.share_in_band(), 0.975);
    // The triangles below 15 degrees touch a border, ridge or shared node, but for a few (4
    // before the last pass, 22 with it).
    EXPECT_LE(r.below_15_interior, 30u);
    // No new self-intersection in any fault (two CFM faults intersect themselves already).
    for (std::size_t i = 0; i < q.surfaces.size(); ++i) {
        EXPECT_LE(q.surfaces[i].self_intersecting_pairs, before[i]) << q.surfaces[i].name;
    }
    // Faults that did not cross one another (or themselves) in the input do not after.
    EXPECT_EQ(r.new_crossing_pairs, 0u);
    EXPECT_LE(r.self_intersecting_pairs, r.input_self_intersecting_pairs);
    EXPECT_EQ(r.input_triangles, 79483u);
    // The guard's bound: 5% of the spacing, at the input's nodes and face centroids.
    EXPECT_LE(r.hausdorff, 0.05 * 1000.0 * (1.0 + 1e-9));
    EXPECT_GT(r.refused_by_deviation, 0u);
    // At every point, certified: 63.7 m before the last pass (268 m before the guard checked
    // along edges); with it 52.4 m (9 places left beyond 50 m, on Sierra Madre and San
    // Fernando, where no change passes the checks). The report's bound, surface by surface,
    // holds against gm-quality's own branch and bound.
    EXPECT_LE(r.deviation_bound, 0.053 * 1000.0);
    EXPECT_LE(r.deviation_left, 15u);
    // Places left beyond the tolerance are a warning (gm-remesh --strict exits 5), and only they.
    ASSERT_EQ(r.warnings.size(), r.deviation_left > 0 ? 1u : 0u);
    if (r.deviation_left > 0) {
        EXPECT_NE(r.warnings[0].find("deviation tolerance"), std::string::npos) << r.warnings[0];
        EXPECT_NE(r.warnings[0].find(std::to_string(r.deviation_left) + " places"),
                  std::string::npos)
            << r.warnings[0];
    }
    EXPECT_GT(r.deviation_repairs, 100u);
    const HausdorffSample d = hausdorff_sample(m, input, 4, 0.01);
    EXPECT_LE(d.distance, d.upper);
    EXPECT_LE(d.distance, r.deviation_bound);
    EXPECT_LE(d.upper, 0.054 * 1000.0) << d.distance << " at " << d.at << " on " << d.surface;
}

TEST(RemeshRealDataTest, curvature_control_on_a_gfm_block_shell) {
    const std::string file = "scec-gfm/web/gfm_data/GFM_2020_tsurfs/block_boundaries/r20.ts";
    GM_REQUIRE_DATA(file);
    Model m = read_model((test::shared_data() / file).string());
    Box3 box;
    for (auto v : m.surfaces[0].mesh.vertices()) box.extend(m.surfaces[0].mesh.point(v));
    const double d = box.diagonal();
    RemeshParams p;
    p.sizing.spacing = d / 15.0;
    p.sizing.max_spacing = d / 15.0;
    p.sizing.min_spacing = d / 300.0;
    p.sizing.curvature_tolerance = d / 2000.0;
    const RemeshReport r = remesh(m, p);
    test::expect_valid(m);
    EXPECT_EQ(model_edge_counts(m).open, 0u);  // the shell stays closed
    // Spacing follows curvature: nodes of high curvature get smaller spacing.
    const Surface& s = m.surfaces[0];
    std::vector<std::pair<double, double>> kh;
    for (auto v : s.mesh.vertices()) {
        kh.emplace_back(s.mesh.property(s.prop.curvature, v), s.mesh.property(s.prop.spacing, v));
    }
    std::sort(kh.begin(), kh.end());
    const std::size_t n = kh.size();
    double low = 0.0, high = 0.0;
    for (std::size_t i = 0; i < n / 4; ++i) low += kh[i].second;
    for (std::size_t i = n - n / 4; i < n; ++i) high += kh[i].second;
    EXPECT_LT(high, 0.8 * low) << "spacing at the most curved quarter of the nodes";
    // Gradation holds: neighbouring spacings differ by at most 15% of the edge length.
    for (auto e : s.mesh.edges()) {
        auto h = s.mesh.halfedge_handle(e, 0);
        const double a = s.mesh.property(s.prop.spacing, s.mesh.from_vertex_handle(h));
        const double b = s.mesh.property(s.prop.spacing, s.mesh.to_vertex_handle(h));
        EXPECT_LE(std::abs(a - b), 0.15 * s.mesh.calc_edge_length(e) * (1.0 + 1e-9) + 1e-9);
    }
    RecordProperty("max_spacing_ratio", std::to_string(r.max_spacing_ratio));
    std::cout << "r20 curvature control: " << s.mesh.n_faces() << " triangles, spacing "
              << kh.front().second << " .. " << kh.back().second
              << ", largest neighbour spacing ratio " << r.max_spacing_ratio << "\n";
    EXPECT_LT(r.max_spacing_ratio, 2.0);
}

// The faces around a shared edge keep their cyclic order: a face of another surface that ends
// at the edge may swing within its wedge of the sheet, not past the sheet into the other wedge
// (it would meet no face but at the edge, yet the volumes on its sides would change); two
// sheets that touch at the edge may not come to alternate around it (cross there), nor two that
// cross stop alternating.
TEST(RemeshTest, the_faces_around_a_shared_edge_keep_their_cyclic_order) {
    using remesh_detail::fan_order_kept;
    using remesh_detail::FanFace;
    const Vec3 u(0, 0, 0), v(1, 0, 0);
    auto sheet = [](int s) {
        return std::vector<FanFace>{{s, true, Vec3(0.5, 1, 0)}, {s, false, Vec3(0.5, -1, 0)}};
    };
    auto with = [](std::vector<FanFace> fan, std::initializer_list<FanFace> more) {
        fan.insert(fan.end(), more);
        return fan;
    };
    const auto above = with(sheet(0), {{1, true, Vec3(0.5, 0.3, 0.2)}});
    EXPECT_TRUE(
        fan_order_kept(above, u, v, with(sheet(0), {{1, true, Vec3(0.5, 0.5, 0.4)}}), u, v));
    EXPECT_TRUE(fan_order_kept(above, u, v, with(sheet(0), {{1, true, Vec3(0.5, -0.3, 0.2)}}), u,
                               v));  // still above the sheet
    EXPECT_FALSE(fan_order_kept(above, u, v, with(sheet(0), {{1, true, Vec3(0.5, 0.3, -0.2)}}), u,
                                v));  // swung through the sheet
    // The same with the edge's ends moved (a move of a curve node) and the fan listed in
    // another order.
    const Vec3 u2(0.1, 0.05, 0.02), v2(1.2, -0.02, 0.01);
    const std::vector<FanFace> shuffled{
        {1, true, Vec3(0.5, 0.5, 0.4)}, {0, false, Vec3(0.5, -1, 0)}, {0, true, Vec3(0.5, 1, 0)}};
    EXPECT_TRUE(fan_order_kept(above, u, v, shuffled, u2, v2));
    // Two sheets touching along the edge (the second above the first on both sides) and the
    // second turned through the first on one side: they cross there.
    const auto touching =
        with(sheet(0), {{1, true, Vec3(0.5, 1, 0.1)}, {1, false, Vec3(0.5, -1, 0.1)}});
    const auto crossing =
        with(sheet(0), {{1, true, Vec3(0.5, 1, -0.1)}, {1, false, Vec3(0.5, -1, 0.1)}});
    EXPECT_TRUE(fan_order_kept(touching, u, v, touching, u, v));
    EXPECT_FALSE(fan_order_kept(touching, u, v, crossing, u, v));
    EXPECT_FALSE(fan_order_kept(crossing, u, v, touching, u, v));
    // An order that is not decided after (two faces in one half-plane) is refused; one not
    // decided before is not kept.
    EXPECT_FALSE(fan_order_kept(above, u, v, with(sheet(0), {{1, true, Vec3(0.5, 2, 0)}}), u, v));
    EXPECT_TRUE(fan_order_kept(with(sheet(0), {{1, true, Vec3(0.5, 2, 0)}}), u, v, above, u, v));
    // Fans of different sizes are not compared.
    EXPECT_TRUE(fan_order_kept(sheet(0), u, v, above, u, v));
}
