// Surface intersection (gm-intersect's library): the stress cases of the issue (shallow angle,
// coplanar overlap, a surface ending exactly on another, three surfaces through one line, nearly
// parallel surfaces), domain bounding by a box and a polygon, region counts and names, bad input
// and determinism. Every result is checked for conformity: no self-intersection (exact), no
// open edge inside the domain, valid link layer.

#include "geomesh/intersect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "geomesh/core/assemble.h"
#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "geomesh/quality.h"
#include "intersect/corefine.h"
#include "remesh/remesher.h"
#include "support/shapes.h"

using namespace geomesh;

namespace {

/// A parametric sheet point(u, v), (u, v) in [0,1]^2, as an n x n grid surface of `raw`.
void add_sheet(RawModel& raw,
               const std::string& name,
               SurfaceKind kind,
               int n,
               const std::function<Vec3(double, double)>& point) {
    const int base = static_cast<int>(raw.points.size());
    for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) raw.points.push_back(point(double(i) / n, double(j) / n));
    }
    RawSurface s;
    s.name = name;
    s.kind = kind;
    auto id = [&](int i, int j) { return base + j * (n + 1) + i; };
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    }
    s.triangle_patch.assign(s.triangles.size(), -1);
    raw.surfaces.push_back(std::move(s));
}

Model build(RawModel raw) {
    AssembleOptions opt;
    opt.weld = false;
    return assemble(std::move(raw), opt);
}

/// A horizontal sheet z = z0 over [x0,x1] x [y0,y1] (normal up).
std::function<Vec3(double, double)> horizontal(
    double x0, double x1, double y0, double y1, double z0) {
    return [=](double u, double v) { return Vec3(x0 + (x1 - x0) * u, y0 + (y1 - y0) * v, z0); };
}

int regions_without_universe(const Model& m) {
    int n = 0;
    for (const Region& r : m.regions) n += r.is_universe ? 0 : 1;
    return n;
}

/// The checks every result must pass.
void expect_conforming(const Model& m, const IntersectReport& r) {
    EXPECT_EQ(r.self_intersecting_pairs, 0u);
    EXPECT_EQ(count_self_intersections(m), 0u);
    EXPECT_EQ(r.open_edges, 0u);
    test::expect_valid(m);
    ASSERT_FALSE(m.regions.empty());
    EXPECT_TRUE(m.regions.front().is_universe);
    // Every patch side belongs to exactly one region.
    std::map<std::pair<int, bool>, int> owner;
    for (const Region& reg : m.regions) {
        for (const RegionSide& s : reg.sides)
            EXPECT_TRUE(owner.emplace(std::pair{s.patch, s.front}, reg.id).second);
    }
    EXPECT_EQ(owner.size(), 2 * m.patches.size());
    // Every shared edge is flagged as a curve and a ridge in every surface through it.
    for (const auto& [key, refs] : m.links.shared_edges()) {
        (void)key;
        for (const EdgeRef& e : refs) {
            const Surface& s = m.surfaces[e.surface];
            const auto flags = s.mesh.property(s.prop.edge_flags, e.edge);
            EXPECT_TRUE((flags & kEdgeCurve) && (flags & kEdgeRidge));
        }
    }
}

// The engine alone: these sheets cross on purpose, no stratigraphic rule applies to them.
IntersectParams unit_box(double spacing = 0.125) {
    IntersectParams p;
    p.box = "0,0,0,1,1,1";
    p.spacing = spacing;
    p.stratigraphy = "none";
    p.min_region_volume_rel = 0.0;
    p.min_piece_thickness_rel = 0.0;
    return p;
}

/// Two horizons and a dipping fault crossing both and the whole unit box, not yet intersected.
Model layers_and_a_fault() {
    RawModel raw;
    add_sheet(raw, "h1", SurfaceKind::horizon, 12, horizontal(-0.2, 1.2, -0.2, 1.2, 0.62));
    add_sheet(raw, "h2", SurfaceKind::horizon, 9, horizontal(-0.2, 1.2, -0.2, 1.2, 0.31));
    add_sheet(raw, "f", SurfaceKind::fault, 7, [](double u, double v) {
        return Vec3(0.45 + 0.2 * (v - 0.5), -0.2 + 1.4 * u, -0.2 + 1.4 * v);
    });
    return build(std::move(raw));
}

}  // namespace

TEST(IntersectTest, layers_and_a_fault_in_a_box) {
    Model m = layers_and_a_fault();
    const IntersectReport r = intersect(m, unit_box());
    expect_conforming(m, r);
    EXPECT_EQ(r.insertion_order.front(), "f");  // faults first
    EXPECT_EQ(regions_without_universe(m), 6);  // 3 layers x 2 fault blocks
    EXPECT_GT(r.removed_outside, 0u);
    EXPECT_GT(r.curves, 0u);
    // Named after the horizons above and below: two blocks between h1 and h2.
    int between = 0;
    for (const Region& reg : m.regions) between += reg.name.rfind("between_h1_and_h2", 0) == 0;
    EXPECT_EQ(between, 2);
    // Nothing left outside the box.
    for (const Surface& s : m.surfaces) {
        for (auto v : s.mesh.vertices()) {
            const Vec3 p = s.mesh.point(v);
            for (int k = 0; k < 3; ++k) {
                EXPECT_GE(p[k], 0.0);
                EXPECT_LE(p[k], 1.0);
            }
        }
    }
}

TEST(IntersectTest, volumes_closed_outside_the_domain_are_removed) {
    // Two horizons that cross just outside the box enclose a lens there with the box's face.
    RawModel raw;
    add_sheet(raw, "h1", SurfaceKind::horizon, 10, horizontal(-0.2, 1.3, -0.2, 1.2, 0.4));
    add_sheet(raw, "h2", SurfaceKind::horizon, 11, [](double u, double v) {
        const double x = -0.2 + 1.5 * u;
        return Vec3(x, -0.2 + 1.4 * v, 0.6 - (0.2 / 0.9) * (x - 0.2));
    });
    Model m = build(std::move(raw));
    const IntersectReport r = intersect(m, unit_box());
    expect_conforming(m, r);
    EXPECT_EQ(regions_without_universe(m), 3);
    for (const Surface& s : m.surfaces) {
        // (A grid node at x = -0.2 + 1.5 * 0.8 is 1 + 2e-16 in doubles: within rounding.)
        for (auto v : s.mesh.vertices()) EXPECT_LE(s.mesh.point(v)[0], 1.0 + 1e-12) << s.name;
    }
}

TEST(IntersectTest, shallow_crossing_angle) {
    RawModel raw;
    add_sheet(raw, "a", SurfaceKind::horizon, 10, horizontal(-0.1, 1.1, -0.1, 1.1, 0.5));
    const double slope = std::tan(0.5 * M_PI / 180.0);  // half a degree
    add_sheet(raw, "b", SurfaceKind::horizon, 13, [=](double u, double v) {
        const double x = -0.1 + 1.2 * u;
        return Vec3(x, -0.1 + 1.2 * v, 0.5 + slope * (x - 0.43));
    });
    Model m = build(std::move(raw));
    const IntersectReport r = intersect(m, unit_box());
    expect_conforming(m, r);
    EXPECT_EQ(regions_without_universe(m), 4);
}

// pairs where the overlap's border meets the box.
TEST(IntersectTest, coplanar_overlap_keeps_one_copy) {
    RawModel raw;
    add_sheet(raw, "a", SurfaceKind::horizon, 8, horizontal(-0.2, 0.7, -0.2, 1.2, 0.5));
    add_sheet(raw, "b", SurfaceKind::horizon, 11, horizontal(0.3, 1.2, -0.2, 1.2, 0.5));
    Model m = build(std::move(raw));
    const IntersectReport r = intersect(m, unit_box());
    expect_conforming(m, r);
    EXPECT_GT(r.covered_triangles, 0u);
    EXPECT_EQ(regions_without_universe(m), 2);
}

TEST(IntersectTest, surface_ending_exactly_on_another) {
    RawModel raw;
    add_sheet(raw, "fault", SurfaceKind::fault, 6,
              [](double u, double v) { return Vec3(0.5, -0.1 + 1.2 * u, -0.1 + 1.2 * v); });
    // Ends exactly on the fault plane x = 0.5, with nodes that the fault does not have.
    add_sheet(raw, "h", SurfaceKind::horizon, 7, horizontal(-0.1, 0.5, -0.1, 1.1, 0.37));
    Model m = build(std::move(raw));
    const IntersectReport r = intersect(m, unit_box());
    expect_conforming(m, r);
    EXPECT_EQ(regions_without_universe(m), 3);
}

// regions instead of 6 (faces coplanar along the common line).
TEST(IntersectTest, three_surfaces_through_one_line) {
    RawModel raw;
    for (int k = 0; k < 3; ++k) {
        const double a = k * M_PI / 3.0;
        add_sheet(raw, "s" + std::to_string(k), SurfaceKind::horizon, 6 + k,
                  [=](double u, double v) {
                      const double t = -0.8 + 1.6 * v;
                      return Vec3(-0.1 + 1.2 * u, 0.5 + t * std::cos(a), 0.5 + t * std::sin(a));
                  });
    }
    Model m = build(std::move(raw));
    const IntersectReport r = intersect(m, unit_box());
    expect_conforming(m, r);
    EXPECT_EQ(regions_without_universe(m), 6);
    EXPECT_GT(r.non_manifold_edges, 0u);
}

// self-intersection after snapping.
TEST(IntersectTest, nearly_parallel_surfaces) {
    RawModel raw;
    add_sheet(raw, "a", SurfaceKind::horizon, 8, horizontal(-0.1, 1.1, -0.1, 1.1, 0.5));
    add_sheet(raw, "b", SurfaceKind::horizon, 9, horizontal(-0.1, 1.1, -0.1, 1.1, 0.5 + 1e-9));
    Model m = build(std::move(raw));
    const IntersectReport r = intersect(m, unit_box());
    expect_conforming(m, r);
    // Either merged (snapped within the tolerance) or a thin layer: never crossing.
    EXPECT_GE(regions_without_universe(m), 2);
    EXPECT_LE(regions_without_universe(m), 3);
}

TEST(IntersectTest, polygon_domain) {
    const std::string path = ::testing::TempDir() + "/square.pol";
    {
        std::ofstream out(path);
        // Clockwise on purpose (made counter-clockwise on reading), RMS terminator.
        out << "0 0 0\n0 1 0\n1 1 0\n1 0 0\n999 999 999\n";
    }
    RawModel raw;
    add_sheet(raw, "h", SurfaceKind::horizon, 9, horizontal(-0.3, 1.3, -0.3, 1.3, 0.4));
    Model m = build(std::move(raw));
    IntersectParams p;
    p.polygon = path;
    p.top = 1.0;
    p.bottom = 0.0;
    p.spacing = 0.2;
    const IntersectReport r = intersect(m, p);
    expect_conforming(m, r);
    EXPECT_EQ(regions_without_universe(m), 2);
    EXPECT_GE(m.find_surface("domain_walls"), 0);
    EXPECT_GE(m.find_surface("domain_zmax"), 0);
    // Below and above the horizon: with z up, the region under it is "below_h".
    bool below = false, above = false;
    for (const Region& reg : m.regions) {
        below = below || reg.name == "below_h";
        above = above || reg.name == "above_h";
    }
    EXPECT_TRUE(below && above);
}

TEST(IntersectTest, region_names_from_the_config) {
    RawModel raw;
    add_sheet(raw, "h", SurfaceKind::horizon, 5, horizontal(-0.2, 1.2, -0.2, 1.2, 0.5));
    Model m = build(std::move(raw));
    IntersectParams p = unit_box(0.25);
    p.region_names = {{"below_h", "reservoir"}};
    intersect(m, p);
    EXPECT_NE(std::find_if(m.regions.begin(), m.regions.end(),
                           [](const Region& r) { return r.name == "reservoir"; }),
              m.regions.end());
    Model m2 = build([] {
        RawModel raw2;
        add_sheet(raw2, "h", SurfaceKind::horizon, 5, horizontal(-0.2, 1.2, -0.2, 1.2, 0.5));
        return raw2;
    }());
    p.region_names = {{"no_such_region", "x"}};
    EXPECT_THROW(intersect(m2, p), InvalidInput);
}

// A fault that crosses itself (a nodal cubic, extruded: a loop with two free tails) and a
// horizon through the crossing line. Resolved as a whole the fault would touch itself along
// that line, which corefinement does not allow as input (CGAL 5.5 read out of bounds on it,
// under ASan, on the CFM): it is corefined as pieces free of self-intersections instead, with
// CGAL's own check of that precondition on.
TEST(IntersectTest, repaired_self_crossing_meets_the_others) {
    RawModel raw;
    // Both tails leave the box; t = +-1 meet near (0.5, 0.5), between grid nodes; no row of
    // nodes on the horizon or a box face.
    const auto loop = [](double u, double v) {
        const double t = -1.7 + 3.45 * u;
        return Vec3(0.5 + 0.3 * (t * t - 1.0), 0.5 + 0.25 * t * (t * t - 1.0), -0.13 + 1.24 * v);
    };
    add_sheet(raw, "loop", SurfaceKind::fault, 24, loop);
    add_sheet(raw, "h", SurfaceKind::horizon, 9, horizontal(-0.1, 1.1, -0.1, 1.1, 0.47));
    Model m = build(std::move(raw));
    IntersectParams p = unit_box();
    EXPECT_THROW(intersect(m, p), InvalidInput);  // refused without the repair
    p.repair_self_intersections = true;
    const IntersectReport r = intersect(m, p);
    expect_conforming(m, r);
    // Above and below the horizon: inside the loop, between the tails and the wall x = 1 they
    // leave by, and the rest.
    EXPECT_EQ(regions_without_universe(m), 6);
    EXPECT_GE(r.pairs_intersecting, 2u);  // the fault with the horizon and with the box
    EXPECT_EQ(r.repaired_surfaces, 1u);
    EXPECT_GE(r.repaired_pieces, 2u);
    // The fault's own crossing line is a curve of the output: its nodes are held twice by the
    // fault, once by each sheet through it.
    std::map<std::array<double, 3>, int> count;
    for (const Surface& s : m.surfaces) {
        if (s.name != "loop") continue;
        for (auto v : s.mesh.vertices()) {
            const Vec3 q = s.mesh.point(v);
            ++count[{q[0], q[1], q[2]}];
        }
    }
    int on_crossing = 0;
    for (const auto& [q, n] : count) {
        if (n >= 2 && std::abs(q[0] - 0.5) < 0.02 && std::abs(q[1] - 0.5) < 0.02) ++on_crossing;
    }
    EXPECT_GE(on_crossing, 3);  // the line from the bottom to the top, through the horizon
    // Deterministic: the same model again gives the same surfaces.
    RawModel raw2;
    add_sheet(raw2, "loop", SurfaceKind::fault, 24, loop);
    add_sheet(raw2, "h", SurfaceKind::horizon, 9, horizontal(-0.1, 1.1, -0.1, 1.1, 0.47));
    Model m2 = build(std::move(raw2));
    intersect(m2, p);
    ASSERT_EQ(m2.surfaces.size(), m.surfaces.size());
    for (std::size_t k = 0; k < m.surfaces.size(); ++k) {
        EXPECT_EQ(m2.surfaces[k].mesh.n_faces(), m.surfaces[k].mesh.n_faces());
        EXPECT_EQ(m2.surfaces[k].mesh.n_vertices(), m.surfaces[k].mesh.n_vertices());
    }
}

// A horizon folded back onto itself in its own plane: with the repair, the overlap is kept once.
TEST(IntersectTest, repaired_fold_keeps_one_copy) {
    RawModel raw;
    add_sheet(raw, "folded", SurfaceKind::horizon, 8, [](double u, double v) {
        const double x = u <= 0.5 ? -0.1 + 2.4 * u : 1.1 - 1.2 * (u - 0.5);
        return Vec3(x, -0.1 + 1.2 * v, 0.53);
    });
    Model m = build(std::move(raw));
    IntersectParams p = unit_box();
    p.repair_self_intersections = true;
    const IntersectReport r = intersect(m, p);
    expect_conforming(m, r);
    EXPECT_GT(r.covered_triangles, 0u);
    EXPECT_EQ(regions_without_universe(m), 2);
}

TEST(IntersectTest, bad_input_is_refused_by_name) {
    // A surface that folds through itself.
    RawModel raw;
    // Folds back onto itself in its own plane: its second half overlaps the first.
    add_sheet(raw, "folded", SurfaceKind::horizon, 8, [](double u, double v) {
        const double x = u <= 0.5 ? u : 0.5 - 0.6 * (u - 0.5);
        return Vec3(x, -0.1 + 1.2 * v, 0.5);
    });
    Model m = build(std::move(raw));
    try {
        intersect(m, unit_box());
        FAIL() << "a self-intersecting surface was accepted";
    } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("'folded' intersects itself"), std::string::npos)
            << e.what();
    }
    // Wholly outside the domain.
    RawModel far;
    add_sheet(far, "far", SurfaceKind::horizon, 3, horizontal(5, 6, 5, 6, 0.5));
    Model mf = build(std::move(far));
    try {
        intersect(mf, unit_box());
        FAIL() << "an empty intersection with the domain was accepted";
    } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("no input surface reaches into the domain"),
                  std::string::npos)
            << e.what();
    }
    // A polygon that is not simple (a bow tie).
    const std::string path = ::testing::TempDir() + "/bowtie.pol";
    {
        std::ofstream out(path);
        out << "0 0\n1 1\n1 0\n0 1\n";
    }
    IntersectParams p;
    p.polygon = path;
    p.top = 1;
    p.bottom = 0;
    try {
        make_domain(p);
        FAIL() << "a bow tie polygon was accepted";
    } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("is not simple"), std::string::npos) << e.what();
    }
    IntersectParams bad;
    bad.box = "0,0,0,1,1";
    EXPECT_THROW(make_domain(bad), InvalidInput);
    bad.box = "0,0,1,1,1,0";
    EXPECT_THROW(make_domain(bad), InvalidInput);
}

TEST(IntersectTest, deterministic) {
    auto run = [] {
        RawModel raw;
        add_sheet(raw, "h1", SurfaceKind::horizon, 10, horizontal(-0.2, 1.2, -0.2, 1.2, 0.55));
        add_sheet(raw, "f", SurfaceKind::fault, 7, [](double u, double v) {
            return Vec3(0.4 + 0.3 * v, -0.2 + 1.4 * u, -0.2 + 1.4 * v);
        });
        Model m = build(std::move(raw));
        intersect(m, unit_box(0.2));
        std::ostringstream out;
        write_inp(m, out);
        return out.str();
    };
    EXPECT_EQ(run(), run());
}

TEST(IntersectTest, polygon_triangulation_keeps_the_boundary) {
    const std::vector<std::array<double, 2>> ring = {{0, 0}, {0.5, 0}, {1, 0}, {1, 1}, {0, 1}};
    const auto tris = detail::triangulate_polygon(ring, {{0.5, 0.5}});
    double area = 0.0;
    for (const auto& t : tris) {
        std::array<std::array<double, 2>, 3> p;
        for (int k = 0; k < 3; ++k) p[k] = t[k] < 5 ? ring[t[k]] : std::array<double, 2>{0.5, 0.5};
        const double a = 0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) -
                                (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]));
        EXPECT_GT(a, 0.0);  // counter-clockwise
        area += a;
    }
    EXPECT_DOUBLE_EQ(area, 1.0);
    EXPECT_EQ(detail::polygon_crossing(ring)[0], -1);
    EXPECT_EQ(detail::polygon_orientation(ring), 1);
}

// The regions agree with the geometry of gm-intersect's model: around every shared edge, the
// two faces beside each wedge name one region on the sides facing it. With one patch's sides
// swapped in the regions (what a lens turned inside out does to the geometry), the wedges along
// that patch's borders name two.
TEST(IntersectTest, every_wedge_around_a_shared_edge_faces_one_region) {
    Model m = layers_and_a_fault();
    intersect(m, unit_box());
    EXPECT_TRUE(remesh_detail::side_conflicts(m).empty());
    // Swap the two sides of h1's first patch in the regions.
    const int h1 = m.find_surface("h1");
    ASSERT_GE(h1, 0);
    const Surface& s = m.surfaces[static_cast<std::size_t>(h1)];
    const int patch = s.mesh.property(s.prop.patch, *s.mesh.faces().begin());
    for (Region& r : m.regions) {
        for (RegionSide& side : r.sides) {
            if (side.patch == patch) side.front = !side.front;
        }
    }
    const auto conflicts = remesh_detail::side_conflicts(m);
    ASSERT_FALSE(conflicts.empty());
    for (const auto& c : conflicts) {
        EXPECT_TRUE(c.sides[0].first == patch || c.sides[1].first == patch);
    }
}
