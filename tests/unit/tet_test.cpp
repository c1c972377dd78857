// Volume meshing: the isolated engine process, the surface check, region labelling, volumes,
// sizing, and the finite-element .inp.

#include "geomesh/tet.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <numbers>
#include <set>
#include <sstream>
#include <thread>

#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "geomesh/split.h"
#include "support/shapes.h"
#include "tet/engine_common.h"

using namespace geomesh;

namespace {

/// An n x n grid on the square origin + [0,1] u + [0,1] v (normal u x v), appended to `s`;
/// the patch of each triangle is chosen from its centroid by `patch_of`.
template <class PatchOf>
void add_square(RawModel& raw,
                RawSurface& s,
                const Vec3& origin,
                const Vec3& u,
                const Vec3& v,
                int n,
                PatchOf patch_of) {
    const int base = static_cast<int>(raw.points.size());
    for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
            raw.points.push_back(origin + u * (double(i) / n) + v * (double(j) / n));
        }
    }
    auto id = [&](int i, int j) { return base + j * (n + 1) + i; };
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            for (const std::array<int, 3>& t :
                 {std::array<int, 3>{id(i, j), id(i + 1, j), id(i + 1, j + 1)},
                  std::array<int, 3>{id(i, j), id(i + 1, j + 1), id(i, j + 1)}}) {
                const Vec3 c = (raw.points[static_cast<std::size_t>(t[0])] +
                                raw.points[static_cast<std::size_t>(t[1])] +
                                raw.points[static_cast<std::size_t>(t[2])]) /
                               3.0;
                s.triangles.push_back(t);
                s.triangle_patch.push_back(patch_of(c));
            }
        }
    }
}

/// The unit cube (outward normals) cut by the plane z = 0.5: patches 0 (outer, lower half),
/// 1 (outer, upper half), 2 (the middle plane, normal +z); regions "lower" and "upper" (and the
/// universe) when `with_regions`. `drop` triangles of the outer surface are left out; with
/// `needle`, the bottom has triangles with angles below 1 deg.
Model layered_box(bool with_regions = true, int n = 4, int drop = 0, bool needle = false) {
    RawModel raw;
    raw.source = "layered box";
    raw.indexed_nodes = false;
    raw.patches = {RawPatch{0, "outer_lower"}, RawPatch{1, "outer_upper"}, RawPatch{2, "middle"}};
    RawSurface outer;
    outer.name = "outer";
    outer.kind = SurfaceKind::boundary;
    auto half = [](const Vec3& c) { return c[2] < 0.5 ? 0 : 1; };
    const Vec3 x(1, 0, 0), y(0, 1, 0), z(0, 0, 1), o(0, 0, 0);
    add_square(raw, outer, o, y, x, n, half);  // z = 0, normal -z
    if (needle) {  // a node of the bottom moved next to its neighbour: needles below 1 deg
        raw.points[static_cast<std::size_t>(n + 2)] = Vec3(1.0 / n, (2.0 - 0.004) / n, 0.0);
    }
    add_square(raw, outer, z, x, y, n, half);              // z = 1, +z
    add_square(raw, outer, o, x, z, n, half);              // y = 0, -y
    add_square(raw, outer, Vec3(0, 1, 0), z, x, n, half);  // y = 1, +y
    add_square(raw, outer, o, z, y, n, half);              // x = 0, -x
    add_square(raw, outer, Vec3(1, 0, 0), y, z, n, half);  // x = 1, +x
    outer.triangles.resize(outer.triangles.size() - static_cast<std::size_t>(drop));
    outer.triangle_patch.resize(outer.triangles.size());
    RawSurface middle;
    middle.name = "middle";
    middle.kind = SurfaceKind::horizon;
    add_square(raw, middle, Vec3(0, 0, 0.5), x, y, n, [](const Vec3&) { return 2; });
    raw.surfaces = {outer, middle};
    if (with_regions) {
        Region lower{0, "lower", {{0, false}, {2, false}}, false, "lower"};
        Region upper{1, "upper", {{1, false}, {2, true}}, false, "upper"};
        Region universe{2, "universe", {{0, true}, {1, true}}, true, ""};
        raw.regions = {lower, upper, universe};
    }
    return assemble(std::move(raw));
}

/// The unit cube around the cube [0.3, 0.7]^3 (both with outward normals, patches 0 and 1):
/// region "shell" between them, "core" inside the small one (a lens: the shell's boundary holds
/// the core's).
Model nested_boxes(int n = 4) {
    RawModel raw;
    raw.source = "nested boxes";
    raw.indexed_nodes = false;
    raw.patches = {RawPatch{0, "outer"}, RawPatch{1, "inner"}};
    auto cube = [&](const std::string& name, int patch, const Vec3& o, double a) {
        RawSurface s;
        s.name = name;
        s.kind = SurfaceKind::boundary;
        const Vec3 x(a, 0, 0), y(0, a, 0), z(0, 0, a);
        auto p = [patch](const Vec3&) { return patch; };
        add_square(raw, s, o, y, x, n, p);
        add_square(raw, s, o + z, x, y, n, p);
        add_square(raw, s, o, x, z, n, p);
        add_square(raw, s, o + y, z, x, n, p);
        add_square(raw, s, o, z, y, n, p);
        add_square(raw, s, o + x, y, z, n, p);
        return s;
    };
    raw.surfaces = {cube("outer", 0, Vec3(0, 0, 0), 1.0),
                    cube("inner", 1, Vec3(0.3, 0.3, 0.3), 0.4)};
    Region shell{0, "shell", {{0, false}, {1, true}}, false, "shell"};
    Region core{1, "core", {{1, false}}, false, "core"};
    Region universe{2, "universe", {{0, true}}, true, ""};
    raw.regions = {shell, core, universe};
    return assemble(std::move(raw));
}

double region_volume(const VolumeQuality& q, const std::string& name) {
    for (const RegionVolume& r : q.regions) {
        if (r.name == name) return r.volume;
    }
    return -1.0;
}

}  // namespace

TEST(IsolatedRun, returns_the_data_the_child_writes) {
    const IsolatedRun r = run_isolated(
        [](std::FILE* f) {
            std::fputs("result", f);
            std::printf("a log line\n");
            return 0;
        },
        10.0);
    EXPECT_TRUE(r.ok);
    EXPECT_EQ(r.data, "result");
    EXPECT_NE(r.log.find("a log line"), std::string::npos);
}

TEST(IsolatedRun, survives_an_abort_an_exception_and_a_hang) {
    const IsolatedRun aborted = run_isolated([](std::FILE*) -> int { std::abort(); }, 10.0);
    EXPECT_FALSE(aborted.ok);
    EXPECT_EQ(aborted.signal, SIGABRT);
    EXPECT_NE(aborted.describe().find("SIGABRT"), std::string::npos);
    const IsolatedRun thrown = run_isolated([](std::FILE*) -> int { throw 3; }, 10.0);
    EXPECT_FALSE(thrown.ok);
    EXPECT_EQ(thrown.exit_code, 3);
    const IsolatedRun hung = run_isolated(
        [](std::FILE*) {
            std::this_thread::sleep_for(std::chrono::seconds(30));
            return 0;
        },
        0.3);
    EXPECT_FALSE(hung.ok);
    EXPECT_TRUE(hung.timed_out);
}

// The time limit is that of all the jobs: those still queued when it passes are not started.
TEST(IsolatedRun, the_time_limit_covers_all_the_jobs) {
    auto sleeper = [](std::FILE* f) {
        std::this_thread::sleep_for(std::chrono::seconds(30));
        std::fputs("late", f);
        return 0;
    };
    auto quick = [](std::FILE* f) {
        std::fputs("done", f);
        return 0;
    };
    const std::vector<IsolatedRun> runs =
        run_isolated_all({quick, sleeper, sleeper, quick}, 0.5, 1);
    ASSERT_EQ(runs.size(), 4U);
    EXPECT_TRUE(runs[0].ok);
    EXPECT_EQ(runs[0].data, "done");
    for (std::size_t i = 1; i < 4; ++i) {
        EXPECT_FALSE(runs[i].ok) << i;
        EXPECT_TRUE(runs[i].timed_out) << i;
        EXPECT_TRUE(runs[i].data.empty()) << i;
    }
}

TEST(Tetrahedralize, layered_box_keeps_the_surface_and_labels_the_regions) {
    Model model = layered_box();
    const std::size_t nodes = number_nodes(model).points.size();
    TetParams params;
    const TetReport rep = tetrahedralize(model, params);
    EXPECT_EQ(rep.surface_triangles_missing, 0U);
    EXPECT_EQ(model.volume.surface_points, nodes);
    EXPECT_EQ(rep.quality.inverted, 0U);
    ASSERT_EQ(rep.quality.regions.size(), 2U);
    EXPECT_NEAR(region_volume(rep.quality, "lower"), 0.5, 1e-12);
    EXPECT_NEAR(region_volume(rep.quality, "upper"), 0.5, 1e-12);
    EXPECT_NEAR(rep.quality.surface_volume, 1.0, 1e-12);
    for (const RegionVolume& r : rep.quality.regions) {
        EXPECT_NEAR(r.volume, r.surface_volume, 1e-12) << r.name;
    }
    EXPECT_EQ(model.volume.tets.size(), model.volume.tet_region.size());
    EXPECT_GT(rep.quality.min_dihedral_deg.min, 5.0);
    // Every tet of a region lies on its side of the middle plane.
    for (std::size_t t = 0; t < model.volume.tets.size(); ++t) {
        Vec3 c(0.0);
        for (int k : model.volume.tets[t])
            c += model.volume.points[static_cast<std::size_t>(k)] / 4.0;
        const bool lower = model.volume.tet_region[t] == 0;
        EXPECT_EQ(lower, c[2] < 0.5) << "tet " << t;
    }
}

TEST(Tetrahedralize, hxt_engine_keeps_the_surface_and_labels_the_regions) {
#ifdef __SANITIZE_ADDRESS__
    GTEST_SKIP() << "AddressSanitizer cannot dlopen Gmsh with RTLD_DEEPBIND";
#endif
    Model model = layered_box();
    TetParams params;
    params.engine = "hxt";
    const TetReport rep = tetrahedralize(model, params);
    EXPECT_EQ(rep.surface_triangles_missing, 0U);
    EXPECT_EQ(rep.quality.inverted, 0U);
    ASSERT_EQ(rep.quality.regions.size(), 2U);
    EXPECT_NEAR(region_volume(rep.quality, "lower"), 0.5, 1e-12);
    EXPECT_NEAR(region_volume(rep.quality, "upper"), 0.5, 1e-12);
    // HXT meshes region by region: a model without regions is refused with a reason.
    Model plain = layered_box(false);
    EXPECT_THROW(tetrahedralize(plain, params), InvalidInput);
}

// TetGen meshes each region in a process of its own: the regions meet face to face, a region
// around another (the shell around the core) keeps only its own side, and the mesh is the same
// for any number of processes at a time and close to the one of the whole model at once.
TEST(Tetrahedralize, region_by_region_fills_each_region_once) {
    TetParams one;
    one.engine_processes = 1;
    TetParams two = one;
    two.engine_processes = 2;
    TetParams whole = one;
    whole.engine_regions = false;
    Model a = nested_boxes(), b = nested_boxes(), c = nested_boxes();
    const TetReport ra = tetrahedralize(a, one);
    const TetReport rb = tetrahedralize(b, two);
    const TetReport rc = tetrahedralize(c, whole);
    EXPECT_EQ(a.volume.tets, b.volume.tets);
    EXPECT_EQ(a.volume.points, b.volume.points);
    for (const TetReport* r : {&ra, &rc}) {
        EXPECT_EQ(r->surface_triangles_missing, 0U);
        EXPECT_EQ(r->quality.inverted, 0U);
        EXPECT_EQ(r->dropped_tets, 0U);
        ASSERT_EQ(r->quality.regions.size(), 2U);
        EXPECT_NEAR(region_volume(r->quality, "shell"), 1.0 - 0.064, 1e-12);
        EXPECT_NEAR(region_volume(r->quality, "core"), 0.064, 1e-12);
        EXPECT_NEAR(r->quality.volume, 1.0, 1e-12);
        EXPECT_TRUE(r->quality.validation.ok);
    }
    EXPECT_EQ(ra.engine_runs, 2U);
    EXPECT_EQ(rc.engine_runs, 1U);
    EXPECT_TRUE(ra.warnings.empty());
    EXPECT_NE(a.volume.tets, c.volume.tets);  // the two ways differ (else this proves nothing)
}

// A region's run that fails (its process aborts) makes TetGen mesh the whole model at once, with
// a warning saying which region and why; a run that outlasts the time limit ends the engine: the
// limit is that of all the runs together.
TEST(Tetrahedralize, a_failed_region_run_falls_back_to_the_whole_model) {
    struct Reset {
        ~Reset() { detail::engine_faults_for_tests() = {}; }
    } reset;
    TetParams params;
    params.engine_processes = 2;
    Model whole = nested_boxes();
    TetParams at_once = params;
    at_once.engine_regions = false;
    tetrahedralize(whole, at_once);
    for (int run = 0; run < 2; ++run) {
        detail::engine_faults_for_tests() = {};
        detail::engine_faults_for_tests().abort_region_run = run;
        Model m = nested_boxes();
        const TetReport rep = tetrahedralize(m, params);
        EXPECT_EQ(rep.engine_runs, 1U) << "run " << run;
        ASSERT_FALSE(rep.warnings.empty()) << "run " << run;
        const bool said = std::any_of(rep.warnings.begin(), rep.warnings.end(), [](auto& w) {
            return w.find("could not mesh the regions one by one") != std::string::npos &&
                   w.find("SIGABRT") != std::string::npos && w.find("region ") != std::string::npos;
        });
        EXPECT_TRUE(said) << "run " << run << ": " << rep.warnings.front();
        EXPECT_EQ(m.volume.tets, whole.volume.tets) << "run " << run;
        EXPECT_NEAR(region_volume(rep.quality, "core"), 0.064, 1e-12);
        EXPECT_TRUE(rep.quality.validation.ok);
    }
    detail::engine_faults_for_tests() = {};
    detail::engine_faults_for_tests().hang_region_run = 1;
    params.timeout_s = 2.0;
    Model hung = nested_boxes();
    try {
        tetrahedralize(hung, params);
        ADD_FAILURE() << "a run past the time limit was not reported";
    } catch (const AlgorithmFailure& e) {
        EXPECT_NE(std::string(e.what()).find("within the time limit"), std::string::npos)
            << e.what();
    }
}

// Surface triangles below 1 deg keep TetGen from refining the regions on their sides only: the
// other regions are refined as if they were not there (TetGen region by region); meshing the
// whole model at once, no region is.
TEST(Tetrahedralize, a_needle_on_the_surface_leaves_only_its_regions_unrefined) {
    auto region = [](const TetReport& r, const std::string& name) {
        for (const RegionVolume& x : r.quality.regions) {
            if (x.name == name) return x;
        }
        ADD_FAILURE() << "no region " << name;
        return RegionVolume{};
    };
    auto said = [](const TetReport& r, const std::string& text) {
        return std::any_of(r.warnings.begin(), r.warnings.end(),
                           [&](const std::string& w) { return w.find(text) != std::string::npos; });
    };
    Model plain = layered_box(true, 4), needled = layered_box(true, 4, 0, true),
          whole = layered_box(true, 4, 0, true);
    const TetReport rp = tetrahedralize(plain, TetParams{});
    const TetReport rn = tetrahedralize(needled, TetParams{});
    TetParams at_once;
    at_once.engine_regions = false;
    const TetReport rw = tetrahedralize(whole, at_once);
    ASSERT_GT(rn.check.below_warn_angle, 0U);
    EXPECT_TRUE(said(rn, "off in the regions beside surface triangles")) << rn.warnings.back();
    EXPECT_TRUE(said(rn, "deg (lower), which") && said(rn, "1 of 2 regions are refined"))
        << rn.warnings.back();
    EXPECT_EQ(rn.engine_runs, 2U);
    // The upper region is the same as without the needle; the lower one is not refined.
    EXPECT_EQ(region(rn, "upper").tets, region(rp, "upper").tets);
    EXPECT_EQ(region(rn, "upper").min_dihedral_deg, region(rp, "upper").min_dihedral_deg);
    EXPECT_LT(region(rn, "lower").tets, region(rp, "lower").tets);
    // At once: nothing refined, the upper region included.
    EXPECT_TRUE(said(rw, "quality refinement and sizing are off because"));
    EXPECT_LT(region(rw, "upper").tets, region(rp, "upper").tets);
    for (const TetReport* r : {&rn, &rw}) {
        EXPECT_NEAR(region(*r, "lower").volume, 0.5, 1e-12);
        EXPECT_NEAR(region(*r, "upper").volume, 0.5, 1e-12);
        EXPECT_EQ(r->surface_triangles_missing, 0U);
    }
}

TEST(Tetrahedralize, is_deterministic) {
    Model a = layered_box(), b = layered_box();
    tetrahedralize(a, TetParams{});
    tetrahedralize(b, TetParams{});
    EXPECT_EQ(a.volume.tets, b.volume.tets);
    EXPECT_EQ(a.volume.points, b.volume.points);
}

TEST(Tetrahedralize, without_regions_each_closed_volume_becomes_one) {
    Model model = layered_box(false);
    const TetReport rep = tetrahedralize(model, TetParams{});
    ASSERT_EQ(rep.quality.regions.size(), 2U);
    EXPECT_NEAR(rep.quality.regions[0].volume, 0.5, 1e-12);
    EXPECT_NEAR(rep.quality.regions[1].volume, 0.5, 1e-12);
    EXPECT_EQ(model.regions.size(), 2U);
    EXPECT_EQ(model.regions[0].name, "region_0");
}

TEST(Tetrahedralize, sizing_refines_the_volume) {
    Model coarse = layered_box(true, 8);
    TetParams params;
    const TetReport a = tetrahedralize(coarse, params);
    Model fine = layered_box(true, 8);
    SizingParams sp;
    sp.spacing = 0.06;
    const SizingField field(sp, fine);
    const TetReport b = tetrahedralize(fine, params, &field);
    EXPECT_GT(b.tets, 5 * a.tets);
    ASSERT_TRUE(b.quality.normalised);
    // Edges of the interior near the requested spacing (the surface keeps its 0.5 edges).
    EXPECT_LT(b.quality.edge_length.mean, 1.6);
    EXPECT_NEAR(b.quality.volume, 1.0, 1e-12);
}

// The report's figures per region, against a brute-force count over each region's own tets:
// an edge on the boundary between two regions counts in both.
TEST(Tetrahedralize, quality_per_region_counts_each_regions_tets_and_edges) {
    Model model = layered_box(true, 8);
    SizingParams sp;
    sp.spacing = 0.15;
    const SizingField field(sp, model);
    tetrahedralize(model, TetParams{}, &field);
    const VolumeMesh& vm = model.volume;
    const double h = 0.2;  // a uniform target other than the one meshed to: some edges out
    const VolumeQuality q = measure_volume(model, std::vector<double>(vm.points.size(), h));
    ASSERT_EQ(q.regions.size(), 2U);
    std::size_t edges = 0, below_30 = 0;
    for (const RegionVolume& r : q.regions) {
        std::set<std::pair<int, int>> own;
        double worst = 180.0;
        std::size_t tets = 0, poor = 0;
        for (std::size_t t = 0; t < vm.tets.size(); ++t) {
            if (vm.tet_region[t] != r.id) continue;
            const auto& c = vm.tets[t];
            ++tets;
            const double m = tet_min_dihedral_deg(vm.points[static_cast<std::size_t>(c[0])],
                                                  vm.points[static_cast<std::size_t>(c[1])],
                                                  vm.points[static_cast<std::size_t>(c[2])],
                                                  vm.points[static_cast<std::size_t>(c[3])]);
            worst = std::min(worst, m);
            poor += m < 30.0 ? 1 : 0;
            for (int i = 0; i < 4; ++i) {
                for (int j = i + 1; j < 4; ++j) {
                    own.insert(std::minmax(c[static_cast<std::size_t>(i)],
                                           c[static_cast<std::size_t>(j)]));
                }
            }
        }
        std::size_t in_band = 0;
        for (const auto& [a, b] : own) {
            const double l =
                (vm.points[static_cast<std::size_t>(a)] - vm.points[static_cast<std::size_t>(b)])
                    .norm() /
                h;
            in_band += l >= std::numbers::sqrt2 / 2.0 && l <= std::numbers::sqrt2 ? 1 : 0;
        }
        EXPECT_EQ(r.tets, tets) << r.name;
        EXPECT_EQ(r.edges, own.size()) << r.name;
        EXPECT_EQ(r.edges_in_band, in_band) << r.name;
        EXPECT_GT(in_band, 0U) << r.name;
        EXPECT_LT(in_band, own.size()) << r.name;
        EXPECT_DOUBLE_EQ(r.min_dihedral_deg, worst) << r.name;
        EXPECT_EQ(r.below_30, poor) << r.name;
        edges += r.edges;
        below_30 += r.below_30;
    }
    EXPECT_GT(edges, q.edge_length.count);  // the edges on the middle plane, twice
    EXPECT_EQ(below_30, q.below_30);
}

// A point source inside a layer, away from every surface (issue 18: sources drive the volume,
// not only where the surface nodes carry them). The edges by it follow the source's spacing;
// with the uniform spacing alone they are three times as long there.
TEST(Tetrahedralize, a_source_inside_the_volume_refines_the_tets_by_it) {
    const Vec3 centre(0.5, 0.5, 0.25);  // 0.25 from the middle horizon and the bottom
    auto median_edge_by_centre = [&](const Model& m) {
        const VolumeMesh& vm = m.volume;
        std::vector<double> lengths;
        for (const auto& t : vm.tets) {
            for (int i = 0; i < 4; ++i) {
                for (int j = i + 1; j < 4; ++j) {
                    const Vec3& a =
                        vm.points[static_cast<std::size_t>(t[static_cast<std::size_t>(i)])];
                    const Vec3& b =
                        vm.points[static_cast<std::size_t>(t[static_cast<std::size_t>(j)])];
                    if (((a + b) / 2.0 - centre).norm() < 0.06) lengths.push_back((a - b).norm());
                }
            }
        }
        if (lengths.empty()) return 0.0;
        std::sort(lengths.begin(), lengths.end());
        return lengths[lengths.size() / 2];
    };
    SizingParams sp;
    sp.spacing = 0.125;  // the surface's own edges
    Model uniform = layered_box(true, 8);
    const SizingField plain(sp, uniform);
    TetParams params;
    tetrahedralize(uniform, params, &plain);
    Source src;
    src.a = centre;
    src.spacing = 0.03;
    src.inner_radius = 0.06;
    src.outer_radius = 0.12;  // 0.27 at the nearest surface: the surface nodes ask for 0.125
    sp.sources = {src};
    Model sourced = layered_box(true, 8);
    const SizingField field(sp, sourced);
    ASSERT_TRUE(field.volume_varies());
    ASSERT_FALSE(plain.volume_varies());
    const TetReport r = tetrahedralize(sourced, params, &field);
    const double by_source = median_edge_by_centre(sourced);
    const double without = median_edge_by_centre(uniform);
    EXPECT_GT(by_source, 0.03 / std::numbers::sqrt2);
    EXPECT_LT(by_source, 0.03 * std::numbers::sqrt2);
    EXPECT_GT(without, 3.0 * by_source);
    // The report's share in band is against the field asked, the source's included.
    ASSERT_TRUE(r.quality.normalised);
    EXPECT_GT(r.quality.edge_length.share_in_band(), 0.95);
    EXPECT_NEAR(r.quality.volume, 1.0, 1e-12);
    // The engine alone (no optimiser) refines toward the source too, part of the way: TetGen
    // asks the field of each tet it checks (it refuses points closer than half the size it
    // interpolates from the surface nodes, so the adaptation does the rest): 0.076 against 0.180.
    TetParams engine_only;
    engine_only.optimise = false;
    Model plain_engine = layered_box(true, 8);
    tetrahedralize(plain_engine, engine_only, &plain);
    Model sourced_engine = layered_box(true, 8);
    tetrahedralize(sourced_engine, engine_only, &field);
    EXPECT_LT(median_edge_by_centre(sourced_engine), 0.6 * median_edge_by_centre(plain_engine));
}

TEST(SurfaceCheck, an_open_region_is_named) {
    Model model = layered_box(true, 4, 2);
    const SurfaceCheck c = check_surface_for_volume(model, TetParams{});
    ASSERT_FALSE(c.problems.empty());
    EXPECT_NE(c.problems[0].find("region 'upper' is not closed"), std::string::npos)
        << c.problems[0];
    EXPECT_NE(c.problems[0].find("surface 'outer'"), std::string::npos) << c.problems[0];
    EXPECT_GT(c.open_edges, 0U);
    EXPECT_THROW(tetrahedralize(model, TetParams{}), InvalidInput);
}

TEST(SurfaceCheck, a_self_intersection_is_named) {
    Model model = layered_box();
    // A plane through the box that does not share its nodes.
    RawModel raw;
    raw.source = "cut";
    test::add_grid(raw, "cut", 2, 2.0, 0.3);
    for (Vec3& p : raw.points) p += Vec3(-0.5, -0.5, 0.0);
    Model cut = assemble(std::move(raw));
    Surface& s = model.add_surface("cut", SurfaceKind::fault);
    const int patch = model.add_patch(s.id);
    std::vector<VertexHandle> vh;
    int node = 100000;
    for (auto v : cut.surfaces[0].mesh.vertices())
        vh.push_back(s.add_vertex(cut.surfaces[0].mesh.point(v), node++));
    for (auto f : cut.surfaces[0].mesh.faces()) {
        std::vector<VertexHandle> c;
        for (auto v : cut.surfaces[0].mesh.fv_range(f))
            c.push_back(vh[static_cast<std::size_t>(v.idx())]);
        s.add_face(c[0], c[1], c[2], patch);
    }
    model.rebuild_links();
    const SurfaceCheck c = check_surface_for_volume(model, TetParams{});
    bool named = false;
    for (const std::string& p : c.problems)
        named = named || p.find("intersects surface 'cut'") != std::string::npos ||
                (p.find("surface 'cut'") != std::string::npos &&
                 p.find("intersects") != std::string::npos);
    EXPECT_TRUE(named) << (c.problems.empty() ? std::string("no problem") : c.problems[0]);
    EXPECT_GT(c.self_intersecting, 0U);
    // The model has regions, so it was conforming once: the advice is to redo the step that
    // made the crossing, not to intersect again (which would cut it into slivers).
    const std::string& advice = c.problems.back();
    EXPECT_NE(advice.find("Remesh gm-intersect's output again"), std::string::npos) << advice;
    EXPECT_NE(advice.find("running gm-intersect on this model again would cut"), std::string::npos);
}

TEST(SurfaceCheck, sliver_triangles_turn_refinement_off) {
    Model model = layered_box(true, 2);
    TetParams params;
    params.warn_angle_deg = 50.0;  // every triangle of the grid (45 deg) counts as poor here
    const TetReport rep = tetrahedralize(model, params);
    EXPECT_GT(rep.check.below_warn_angle, 0U);
    EXPECT_EQ(rep.switches.find('q'), std::string::npos) << rep.switches;
    bool warned = false;
    for (const std::string& w : rep.warnings)
        warned = warned || w.find("quality refinement") != std::string::npos;
    EXPECT_TRUE(warned);
}

TEST(TetParams, validation) {
    TetParams p;
    EXPECT_NO_THROW(validate(p));
    p.radius_edge = 0.9;
    EXPECT_THROW(validate(p), InvalidInput);
    p = TetParams{};
    p.engine = "nope";
    EXPECT_THROW(validate(p), InvalidInput);
    EXPECT_THROW(make_engine("nope"), InvalidInput);
    p = TetParams{};
    p.timeout_s = 0.0;
    EXPECT_THROW(validate(p), InvalidInput);
}

TEST(VolumeInp, writes_sets_surfaces_and_materials_and_reads_back) {
    Model model = layered_box(true, 2);
    model.volume.materials[0] = Material{"sand", 2300.0, 1e10, 0.25, 0.2};
    model.volume.materials[1] = Material{"shale", 2500.0, 2e10, 0.3, -1.0};
    tetrahedralize(model, TetParams{});
    std::ostringstream out;
    write_model(model, out, Format::inp);
    const std::string text = out.str();
    EXPECT_NE(text.find("*ELEMENT, TYPE=C3D4, ELSET=lower"), std::string::npos);
    EXPECT_NE(text.find("*ELEMENT, TYPE=C3D4, ELSET=upper"), std::string::npos);
    EXPECT_NE(text.find("*NSET, NSET=N_middle"), std::string::npos);
    EXPECT_NE(text.find("*SURFACE, NAME=S_middle_FRONT, TYPE=ELEMENT"), std::string::npos);
    EXPECT_NE(text.find("*SURFACE, NAME=S_middle_BACK, TYPE=ELEMENT"), std::string::npos);
    EXPECT_NE(text.find("*SURFACE, NAME=S_outer_BACK, TYPE=ELEMENT"), std::string::npos);
    EXPECT_EQ(text.find("S_outer_FRONT"), std::string::npos);  // nothing outside the box
    // Each material under its name, once; a section per region.
    EXPECT_NE(text.find("*MATERIAL, NAME=sand\n*ELASTIC\n1e+10, 0.25\n*DENSITY\n2300\n"),
              std::string::npos);
    EXPECT_NE(text.find("*SOLID SECTION, ELSET=upper, MATERIAL=shale"), std::string::npos);
    {
        // One name for two different materials: each region's own (M_<set>) instead.
        Model two = model;
        two.volume.materials[1].name = "sand";
        std::ostringstream o2;
        write_model(two, o2, Format::inp);
        EXPECT_NE(o2.str().find("*MATERIAL, NAME=M_lower"), std::string::npos);
        EXPECT_NE(o2.str().find("*SOLID SECTION, ELSET=upper, MATERIAL=M_upper"),
                  std::string::npos);
        // Names that become the same Abaqus name, different materials: kept apart too.
        two.volume.materials[0].name = "sand stone";
        two.volume.materials[1].name = "sand_stone";
        std::ostringstream o3;
        write_model(two, o3, Format::inp);
        EXPECT_NE(o3.str().find("*SOLID SECTION, ELSET=lower, MATERIAL=sand_stone"),
                  std::string::npos);
        EXPECT_NE(o3.str().find("*SOLID SECTION, ELSET=upper, MATERIAL=M_upper"),
                  std::string::npos);
    }
    EXPECT_EQ(text.find("TYPE=S3"), std::string::npos);  // no shell elements in the FE model
    // The middle plane's tet faces: as many on each side as it has triangles.
    const std::size_t at = text.find("*SURFACE, NAME=S_middle_FRONT");
    const std::size_t end = text.find('*', at + 1);
    std::size_t lines = 0;
    for (std::size_t i = text.find('\n', at) + 1; i < end; i = text.find('\n', i) + 1) ++lines;
    EXPECT_EQ(lines, 8U);  // 2 x 2 grid, 2 triangles per cell
    std::istringstream in(text);
    const Model back = read_model(in, Format::inp, "volume.inp");
    EXPECT_EQ(back.volume.tets.size(), model.volume.tets.size());
}

// The simulator checks (issue 19): a tet with its four corners on a kinked fault is named (PyLith
// refuses such a cell), its two faces that are on no surface count as untagged boundary, and the
// aspect ratio is 1 for the regular tet.
TEST(TetTest, validation_names_a_tet_on_one_fault) {
    for (const SurfaceKind kind : {SurfaceKind::fault, SurfaceKind::horizon}) {
        RawModel raw;
        raw.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.3, 0.3, 0.8)};
        RawSurface s;
        s.name = "kinked";
        s.kind = kind;
        s.triangles = {{0, 1, 2}, {1, 3, 2}};
        s.triangle_patch = {-1, -1};
        raw.surfaces.push_back(s);
        AssembleOptions opt;
        opt.weld = false;
        Model m = assemble(std::move(raw), opt);
        m.volume.points = number_nodes(m).points;
        ASSERT_EQ(m.volume.points.size(), 4u);
        m.volume.surface_points = 4;
        m.volume.tets = {{0, 1, 2, 3}};
        m.volume.tet_region = {7};
        Region r;
        r.id = 7;
        r.name = "r";
        m.regions.push_back(r);
        const VolumeValidation v = validate_volume(m, 0);
        EXPECT_EQ(v.on_one_fault, kind == SurfaceKind::fault ? 1u : 0u);
        EXPECT_EQ(v.untagged_boundary_faces, 2);
        EXPECT_EQ(v.overshared_faces, 0u);
        EXPECT_EQ(v.tets_without_region, 0u);
        EXPECT_FALSE(v.ok);
        if (kind == SurfaceKind::fault) {
            ASSERT_EQ(v.on_one_fault_examples.size(), 1u);
            EXPECT_NE(v.on_one_fault_examples[0].find("'kinked'"), std::string::npos);
        }
    }
    // The regular tet: aspect ratio 1; a region id the model does not have is counted.
    Model m;
    const double h = std::sqrt(2.0 / 3.0);
    m.volume.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, std::sqrt(3.0) / 2, 0),
                       Vec3(0.5, std::sqrt(3.0) / 6, h)};
    m.volume.tets = {{0, 1, 2, 3}};
    m.volume.tet_region = {3};
    const VolumeValidation v = validate_volume(m, 0);
    EXPECT_NEAR(v.aspect_ratio.max, 1.0, 1e-12);
    EXPECT_NEAR(v.min_inradius, 1.0 / std::sqrt(24.0), 1e-12);
    EXPECT_EQ(v.tets_without_region, 1u);
    EXPECT_EQ(v.untagged_boundary_faces, -1);  // no surface numbering shared: not checked
    EXPECT_FALSE(v.ok);
}

// Splitting (issue 19): two tets that touch only through a fault triangle come apart at all
// three corners (nothing else joins them around a corner): three twins, used by the back tet,
// at the same coordinates; the front tet keeps the nodes. A surface with tets on one side only
// is refused, and so is an unknown name. (Tips that stay joined: tests/cli/test_split.py.)
TEST(TetTest, split_separates_two_tets_at_a_fault) {
    RawModel raw;
    raw.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.3, 0.3, 1),
                  Vec3(0.3, 0.3, -1)};
    RawSurface f;
    f.name = "f";
    f.kind = SurfaceKind::fault;
    f.triangles = {{0, 1, 2}};
    f.triangle_patch = {-1};
    RawSurface top;
    top.name = "top";
    top.kind = SurfaceKind::boundary;
    top.triangles = {{0, 1, 3}};
    top.triangle_patch = {-1};
    raw.surfaces = {f, top};
    AssembleOptions opt;
    opt.weld = false;
    Model m = assemble(std::move(raw), opt);
    m.volume.points = number_nodes(m).points;
    m.volume.surface_points = m.volume.points.size();
    ASSERT_EQ(m.volume.points.size(), 4u);  // point 4 is on no surface: add it as interior
    m.volume.points.push_back(Vec3(0.3, 0.3, -1));
    m.volume.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
    m.volume.tet_region = {1, 1};
    const SplitReport r = split_surfaces(m, split_selection(m, "all"));
    ASSERT_EQ(r.surfaces.size(), 1u);
    EXPECT_EQ(r.surfaces[0].triangles, 1u);
    EXPECT_EQ(r.surfaces[0].twins, 3u);
    EXPECT_EQ(r.surfaces[0].kept_joined, 0u);
    EXPECT_EQ(r.surfaces[0].joined_faces, 0u);
    ASSERT_EQ(m.volume.twins.size(), 3u);
    ASSERT_EQ(m.volume.points.size(), 8u);
    // The fault's normal (0 0 1) points to tet 0 (corner 3 above): it keeps 0 1 2.
    EXPECT_EQ(m.volume.tets[0], (std::array<int, 4>{0, 1, 2, 3}));
    EXPECT_EQ(m.volume.tets[1], (std::array<int, 4>{5, 7, 6, 4}));
    for (const auto& [p, t] : m.volume.twins) EXPECT_EQ(m.volume.points[p], m.volume.points[t]);
    const SurfaceFaceSides sides = surface_face_sides(m);
    ASSERT_EQ(sides.triangles.size(), 2u);
    EXPECT_EQ(sides.triangles[0].side[0].tet, 0);
    EXPECT_EQ(sides.triangles[0].side[1].tet, 1);
    EXPECT_EQ(sides.triangles[0].side[1].points, (std::array<int, 3>{5, 6, 7}));
    EXPECT_THROW(split_surfaces(m, split_selection(m, "top")), InvalidInput);  // one-sided
    EXPECT_THROW(split_selection(m, "nosuch"), InvalidInput);
    EXPECT_THROW(split_surfaces(m, split_selection(m, "f")), InvalidInput);  // split already
    const VolumeValidation v = validate_volume(m, 0);
    EXPECT_EQ(v.untagged_boundary_faces, 5);  // 8 faces: the fault twice and `top` are tagged
    EXPECT_EQ(v.faces_in_two_surfaces, 0u);
    EXPECT_EQ(v.overshared_faces, 0u);
}
