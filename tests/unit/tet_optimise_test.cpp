#include "geomesh/tet_optimise.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <vector>

#include "geomesh/core/error.h"
#include "geomesh/core/predicates.h"
#include "geomesh/quality.h"

using namespace geomesh;

namespace {

using Tet = std::array<int, 4>;
using Tri = std::array<int, 3>;

Tri sorted(Tri t) {
    std::sort(t.begin(), t.end());
    return t;
}

double volume(const VolumeMesh& vm, std::size_t t) {
    const auto& c = vm.tets[t];
    const Vec3& a = vm.points[static_cast<std::size_t>(c[0])];
    return OpenMesh::dot(OpenMesh::cross(vm.points[static_cast<std::size_t>(c[1])] - a,
                                         vm.points[static_cast<std::size_t>(c[2])] - a),
                         vm.points[static_cast<std::size_t>(c[3])] - a) /
           6.0;
}

double min_dihedral(const VolumeMesh& vm, std::size_t t) {
    const auto& c = vm.tets[t];
    return tet_min_dihedral_deg(
        vm.points[static_cast<std::size_t>(c[0])], vm.points[static_cast<std::size_t>(c[1])],
        vm.points[static_cast<std::size_t>(c[2])], vm.points[static_cast<std::size_t>(c[3])]);
}

double mesh_min_dihedral(const VolumeMesh& vm) {
    double m = 180.0;
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        m = std::min(m, min_dihedral(vm, t));
    }
    return m;
}

std::size_t count_below(const VolumeMesh& vm, double deg) {
    std::size_t n = 0;
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        n += min_dihedral(vm, t) < deg ? 1 : 0;
    }
    return n;
}

// Every face of the tets with the number of tets it bounds.
std::map<Tri, int> face_counts(const VolumeMesh& vm) {
    std::map<Tri, int> faces;
    for (const auto& c : vm.tets) {
        for (int i = 0; i < 4; ++i) {
            ++faces[sorted({c[static_cast<std::size_t>((i + 1) % 4)],
                            c[static_cast<std::size_t>((i + 2) % 4)],
                            c[static_cast<std::size_t>((i + 3) % 4)]})];
        }
    }
    return faces;
}

std::map<int, double> region_volumes(const VolumeMesh& vm) {
    std::map<int, double> v;
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        v[vm.tet_region[t]] += volume(vm, t);
    }
    return v;
}

// The invariants optimise_tets() promises, checked against the input mesh.
void expect_valid_result(const VolumeMesh& before,
                         const VolumeMesh& after,
                         const std::vector<Tri>& fixed_faces,
                         const std::vector<int>& fixed_points = {}) {
    ASSERT_EQ(after.tets.size(), after.tet_region.size());
    // Surface points keep their indices (insertion appends points, size adaptation may also
    // remove free ones).
    ASSERT_GE(after.points.size(), before.surface_points);
    for (std::size_t t = 0; t < after.tets.size(); ++t) {
        const auto& c = after.tets[t];
        for (int v : c) {
            ASSERT_GE(v, 0);
            ASSERT_LT(static_cast<std::size_t>(v), after.points.size());
        }
        EXPECT_GT(orientation(after.points[static_cast<std::size_t>(c[0])],
                              after.points[static_cast<std::size_t>(c[1])],
                              after.points[static_cast<std::size_t>(c[2])],
                              after.points[static_cast<std::size_t>(c[3])]),
                  0)
            << "tet " << t;
    }
    for (std::size_t v = 0; v < before.surface_points; ++v) {
        EXPECT_EQ(after.points[v], before.points[v]) << "surface point " << v;
    }
    for (int v : fixed_points) {
        EXPECT_EQ(after.points[static_cast<std::size_t>(v)],
                  before.points[static_cast<std::size_t>(v)])
            << "fixed point " << v;
    }
    // Conforming: no face bounds more than two tets, and the boundary (faces of one tet) is
    // the same set of triangles.
    const std::map<Tri, int> f0 = face_counts(before);
    const std::map<Tri, int> f1 = face_counts(after);
    std::vector<Tri> boundary0, boundary1;
    for (const auto& [f, n] : f0) {
        if (n == 1) {
            boundary0.push_back(f);
        }
    }
    for (const auto& [f, n] : f1) {
        EXPECT_LE(n, 2);
        if (n == 1) {
            boundary1.push_back(f);
        }
    }
    EXPECT_EQ(boundary0, boundary1);
    for (const Tri& f : fixed_faces) {
        EXPECT_TRUE(f1.count(sorted(f))) << "fixed face " << f[0] << " " << f[1] << " " << f[2];
    }
    const std::map<int, double> r0 = region_volumes(before);
    const std::map<int, double> r1 = region_volumes(after);
    ASSERT_EQ(r0.size(), r1.size());
    double total0 = 0.0, total1 = 0.0;
    for (const auto& [r, v] : r0) {
        ASSERT_TRUE(r1.count(r));
        EXPECT_NEAR(r1.at(r), v, 1e-9 * std::abs(v)) << "region " << r;
        total0 += v;
        total1 += r1.at(r);
    }
    EXPECT_NEAR(total1, total0, 1e-9 * std::abs(total0));
}

// Two tets on the triangle (a, b, c) = points 0, 1, 2 in z = 0, with apexes 3 above and 4
// below at height h: flat for small h, and then the 2-3 flip through the edge (3, 4) is better.
VolumeMesh two_tets(double h) {
    VolumeMesh vm;
    const double s = std::sqrt(3.0) / 2.0;
    vm.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, s, 0), Vec3(0.5, s / 3, h),
                 Vec3(0.5, s / 3, -h)};
    vm.tets = {{0, 1, 2, 3}, {1, 0, 2, 4}};
    vm.tet_region = {1, 1};
    vm.surface_points = 5;
    return vm;
}

// Three tets around the edge (3, 4) through the triangle 0, 1, 2: long for large h, where the
// 3-2 flip to the two tets on the triangle is better.
VolumeMesh three_tets(double h) {
    VolumeMesh vm;
    const double s = std::sqrt(3.0) / 2.0;
    vm.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, s, 0), Vec3(0.5, s / 3, h),
                 Vec3(0.5, s / 3, -h)};
    vm.tets = {{3, 4, 1, 0}, {3, 4, 2, 1}, {3, 4, 0, 2}};
    vm.tet_region = {1, 1, 1};
    vm.surface_points = 5;
    return vm;
}

// Deterministic pseudo-random numbers in [-1, 1] (a 64-bit LCG; portable unlike the standard
// distributions).
struct Lcg {
    std::uint64_t s;
    double next() {
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        return static_cast<double>(s >> 11) / static_cast<double>(1ULL << 52) - 1.0;
    }
};

// A unit cube of n^3 cells, each cut into the six Kuhn tets around its main diagonal (a
// conforming subdivision), in two regions (the cells below and above z = 1/2) with the boundary
// and, for even n, the interface plane as fixed faces (for odd n the interface is the grid plane
// just above z = 1/2 and not fixed: only the region rules keep it). The boundary points come first
// (surface_points), and the interior points are then jittered by up to `jitter` cells, which makes
// slivers; a point's jitter is halved until none of its tets inverts.
struct Cube {
    VolumeMesh vm;
    std::vector<Tri> fixed_faces;
};
Cube jittered_cube(int n, double jitter, std::uint64_t seed) {
    Cube cube;
    VolumeMesh& vm = cube.vm;
    const int m = n + 1;
    auto on_boundary = [&](int i, int j, int k) {
        return i == 0 || j == 0 || k == 0 || i == n || j == n || k == n;
    };
    std::vector<int> id(static_cast<std::size_t>(m * m * m), -1);
    auto grid = [&](int i, int j, int k) -> int& {
        return id[static_cast<std::size_t>((k * m + j) * m + i)];
    };
    for (int pass = 0; pass < 2; ++pass) {
        for (int k = 0; k < m; ++k) {
            for (int j = 0; j < m; ++j) {
                for (int i = 0; i < m; ++i) {
                    if (on_boundary(i, j, k) == (pass == 0)) {
                        grid(i, j, k) = static_cast<int>(vm.points.size());
                        vm.points.emplace_back(double(i) / n, double(j) / n, double(k) / n);
                    }
                }
            }
        }
        if (pass == 0) {
            vm.surface_points = vm.points.size();
        }
    }
    // Kuhn subdivision: the paths from corner 0 to corner 7 through the cube's corners.
    static constexpr int kPaths[6][3] = {{1, 3, 7}, {1, 5, 7}, {2, 3, 7},
                                         {2, 6, 7}, {4, 5, 7}, {4, 6, 7}};
    for (int k = 0; k < n; ++k) {
        for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
                auto corner = [&](int c) {
                    return grid(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
                };
                for (const auto& p : kPaths) {
                    Tet t{corner(0), corner(p[0]), corner(p[1]), corner(p[2])};
                    const auto& q = vm.points;
                    if (orientation(q[static_cast<std::size_t>(t[0])],
                                    q[static_cast<std::size_t>(t[1])],
                                    q[static_cast<std::size_t>(t[2])],
                                    q[static_cast<std::size_t>(t[3])]) < 0) {
                        std::swap(t[0], t[1]);
                    }
                    vm.tets.push_back(t);
                    vm.tet_region.push_back(2 * k < n ? 1 : 2);
                }
            }
        }
    }
    for (const auto& [f, count] : face_counts(vm)) {
        const Vec3& a = vm.points[static_cast<std::size_t>(f[0])];
        const Vec3& b = vm.points[static_cast<std::size_t>(f[1])];
        const Vec3& c = vm.points[static_cast<std::size_t>(f[2])];
        const bool interface = a[2] == 0.5 && b[2] == 0.5 && c[2] == 0.5;
        if (count == 1 || interface) {
            cube.fixed_faces.push_back({f[2], f[0], f[1]});
        }
    }
    std::vector<std::vector<std::size_t>> incident(vm.points.size());
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        for (int v : vm.tets[t]) {
            incident[static_cast<std::size_t>(v)].push_back(t);
        }
    }
    Lcg rng{seed};
    for (std::size_t v = vm.surface_points; v < vm.points.size(); ++v) {
        const Vec3 home = vm.points[v];
        if (home[2] == 0.5) {
            continue;  // on the interface
        }
        const Vec3 d(rng.next(), rng.next(), rng.next());
        for (double s = jitter / n; s > 1e-6; s *= 0.5) {
            vm.points[v] = home + s * d;
            const bool ok = std::all_of(incident[v].begin(), incident[v].end(), [&](std::size_t t) {
                const auto& c = vm.tets[t];
                return orientation(vm.points[static_cast<std::size_t>(c[0])],
                                   vm.points[static_cast<std::size_t>(c[1])],
                                   vm.points[static_cast<std::size_t>(c[2])],
                                   vm.points[static_cast<std::size_t>(c[3])]) > 0 &&
                       min_dihedral(vm, t) > 0.5;
            });
            if (ok) {
                break;
            }
            vm.points[v] = home;
        }
    }
    return cube;
}

// A sliver (a, b, c, d) = points 0..3: a, b on the x axis at z = 0, c, d on the y axis at z = h
// (its edges (a, b) and (c, d) have dihedral angles near 180 deg), capped by the apexes 4 above
// (on the faces of (c, d)) and 5 below (on the faces of (a, b)): five tets filling an
// octahedron. All points are surface points and the faces (a, c, d), (b, c, d) are fixed, so
// neither smoothing nor a flip touching them can help; (a, b) is an interior edge.
VolumeMesh capped_sliver(double h) {
    VolumeMesh vm;
    vm.points = {Vec3(1, 0, 0),  Vec3(-1, 0, 0),  Vec3(0, 1, h),
                 Vec3(0, -1, h), Vec3(0, 0, 1.5), Vec3(0, 0, -1.5)};
    vm.tets = {{0, 1, 2, 3}, {4, 0, 2, 3}, {4, 1, 2, 3}, {5, 0, 1, 2}, {5, 0, 1, 3}};
    for (Tet& t : vm.tets) {
        const auto& q = vm.points;
        if (orientation(q[static_cast<std::size_t>(t[0])], q[static_cast<std::size_t>(t[1])],
                        q[static_cast<std::size_t>(t[2])], q[static_cast<std::size_t>(t[3])]) < 0) {
            std::swap(t[0], t[1]);
        }
    }
    vm.tet_region = {1, 1, 1, 1, 1};
    vm.surface_points = 6;
    return vm;
}

// Every point added by insertion is used by a tet.
void expect_new_points_used(const VolumeMesh& before, const VolumeMesh& after) {
    std::vector<bool> used(after.points.size(), false);
    for (const auto& c : after.tets) {
        for (int v : c) {
            used[static_cast<std::size_t>(v)] = true;
        }
    }
    for (std::size_t v = before.points.size(); v < after.points.size(); ++v) {
        EXPECT_TRUE(used[v]) << "new point " << v;
    }
}

}  // namespace

TEST(TetOptimiseTest, params_defaults_validate_and_round_trip) {
    TetOptimiseParams p;
    EXPECT_NO_THROW(validate(p));
    p.target_dihedral_deg = 25.0;
    p.passes = 3;
    p.flips = false;
    p.max_edge_ring = 5;
    p.insertion = false;
    TetOptimiseParams q;
    params_from_json(q, tet_optimise_fields(), nlohmann::json::parse(to_json(p).dump()));
    EXPECT_EQ(q.target_dihedral_deg, 25.0);
    EXPECT_EQ(q.passes, 3);
    EXPECT_FALSE(q.flips);
    EXPECT_TRUE(q.smoothing);
    EXPECT_EQ(q.max_edge_ring, 5);
    EXPECT_FALSE(q.insertion);
    EXPECT_TRUE(TetOptimiseParams{}.insertion);
    EXPECT_THROW(params_from_json(q, tet_optimise_fields(), nlohmann::json{{"passe", 2}}),
                 InvalidInput);
}

TEST(TetOptimiseTest, validate_rejects_out_of_range_params) {
    TetOptimiseParams p;
    p.size_floor_deg = 61.0;
    EXPECT_THROW(validate(p), InvalidInput);
    p = {};
    p.size_passes = -1;
    EXPECT_THROW(validate(p), InvalidInput);
    p = {};
    p.target_dihedral_deg = 0.0;
    EXPECT_THROW(validate(p), InvalidInput);
    p = {};
    p.passes = -1;
    EXPECT_THROW(validate(p), InvalidInput);
    p = {};
    p.max_edge_ring = 2;
    EXPECT_THROW(validate(p), InvalidInput);
    p = {};
    p.min_gain_deg = std::nan("");
    EXPECT_THROW(validate(p), InvalidInput);
    VolumeMesh vm = two_tets(0.1);
    EXPECT_THROW(optimise_tets(vm, {}, p), InvalidInput);
}

TEST(TetOptimiseTest, flip_23_replaces_two_flat_tets) {
    VolumeMesh vm = two_tets(0.1);
    const VolumeMesh before = vm;
    const TetOptimiseReport r = optimise_tets(vm, {});
    EXPECT_EQ(r.flips_23, 1u);
    EXPECT_EQ(r.flips_32 + r.flips_other, 0u);
    EXPECT_EQ(r.moves, 0u);  // no free point
    ASSERT_EQ(vm.tets.size(), 3u);
    // The three new tets share the edge (3, 4).
    for (const auto& c : vm.tets) {
        EXPECT_NE(std::find(c.begin(), c.end(), 3), c.end());
        EXPECT_NE(std::find(c.begin(), c.end(), 4), c.end());
    }
    expect_valid_result(before, vm, {});
    EXPECT_GT(r.min_dihedral_after, r.min_dihedral_before);
    EXPECT_NEAR(r.min_dihedral_before, mesh_min_dihedral(before), 1e-9);
    EXPECT_NEAR(r.min_dihedral_after, mesh_min_dihedral(vm), 1e-9);
}

TEST(TetOptimiseTest, flip_23_is_refused_when_it_would_not_improve) {
    // Apexes far out: two good tets, and the three around (3, 4) would be needles. A target
    // above every tet's angle makes both candidates.
    VolumeMesh vm = two_tets(0.8);
    const VolumeMesh before = vm;
    TetOptimiseParams p;
    p.target_dihedral_deg = 90.0;
    const TetOptimiseReport r = optimise_tets(vm, {}, p);
    EXPECT_EQ(r.below_target_before, 2u);
    EXPECT_EQ(r.flips_23 + r.flips_32 + r.flips_other, 0u);
    EXPECT_EQ(vm.tets, before.tets);
}

TEST(TetOptimiseTest, flip_23_is_refused_across_a_fixed_face) {
    VolumeMesh vm = two_tets(0.1);
    const VolumeMesh before = vm;
    const std::vector<Tri> fixed = {{2, 1, 0}};
    const TetOptimiseReport r = optimise_tets(vm, fixed);
    EXPECT_EQ(r.flips_23 + r.flips_32 + r.flips_other, 0u);
    EXPECT_EQ(vm.tets, before.tets);
    EXPECT_EQ(r.min_dihedral_after, r.min_dihedral_before);
    expect_valid_result(before, vm, fixed);
}

TEST(TetOptimiseTest, flip_23_is_refused_between_regions) {
    VolumeMesh vm = two_tets(0.1);
    vm.tet_region = {1, 2};
    const VolumeMesh before = vm;
    const TetOptimiseReport r = optimise_tets(vm, {});
    EXPECT_EQ(r.flips_23 + r.flips_32 + r.flips_other, 0u);
    EXPECT_EQ(vm.tets, before.tets);
}

TEST(TetOptimiseTest, flip_32_replaces_three_tets_around_a_long_edge) {
    // Their worst angle is 33.7 deg, that of the two tets on the triangle 67.4 deg.
    VolumeMesh vm = three_tets(1.0);
    const VolumeMesh before = vm;
    TetOptimiseParams p;
    p.target_dihedral_deg = 40.0;
    const TetOptimiseReport r = optimise_tets(vm, {}, p);
    EXPECT_EQ(r.below_target_before, 3u);
    EXPECT_EQ(r.flips_32, 1u);
    ASSERT_EQ(vm.tets.size(), 2u);
    expect_valid_result(before, vm, {});
    EXPECT_GT(r.min_dihedral_after, r.min_dihedral_before + 1.0);
    EXPECT_EQ(face_counts(vm).count(Tri{0, 1, 2}), 1u);
}

TEST(TetOptimiseTest, flip_32_keeps_the_edges_of_fixed_faces) {
    // (3, 4, 0) is one of the three faces around the edge: the flip would remove it and the
    // edge (3, 4). Fixing only (0, 1, 4), a boundary face, leaves the flip possible.
    VolumeMesh vm = three_tets(1.0);
    const VolumeMesh before = vm;
    TetOptimiseParams p;
    p.target_dihedral_deg = 40.0;
    EXPECT_EQ(optimise_tets(vm, {{3, 4, 0}}, p).flips_32, 0u);
    EXPECT_EQ(vm.tets, before.tets);
    EXPECT_EQ(optimise_tets(vm, {{0, 1, 4}}, p).flips_32, 1u);
    expect_valid_result(before, vm, {{0, 1, 4}});
}

TEST(TetOptimiseTest, flip_32_is_refused_between_regions) {
    VolumeMesh vm = three_tets(1.0);
    vm.tet_region = {1, 1, 2};
    const VolumeMesh before = vm;
    TetOptimiseParams p;
    p.target_dihedral_deg = 40.0;
    EXPECT_EQ(optimise_tets(vm, {}, p).flips_32, 0u);
    EXPECT_EQ(vm.tets, before.tets);
}

TEST(TetOptimiseTest, rejects_invalid_input) {
    VolumeMesh vm = two_tets(0.1);
    EXPECT_THROW(optimise_tets(vm, {{0, 1, 3}, {0, 3, 4}}), InvalidInput);  // (0, 3, 4) no face
    EXPECT_THROW(optimise_tets(vm, {{0, 1, 9}}), InvalidInput);
    EXPECT_THROW(optimise_tets(vm, {}, {}, {7}), InvalidInput);
    VolumeMesh inverted = vm;
    std::swap(inverted.tets[1][0], inverted.tets[1][1]);
    EXPECT_THROW(optimise_tets(inverted, {}), InvalidInput);
    VolumeMesh unlabelled = vm;
    unlabelled.tet_region.pop_back();
    EXPECT_THROW(optimise_tets(unlabelled, {}), InvalidInput);
    VolumeMesh three = vm;  // a face of three tets
    three.points.push_back(Vec3(0.5, 0.3, 0.5));
    three.tets.push_back({0, 1, 2, 5});
    three.tet_region.push_back(1);
    EXPECT_THROW(optimise_tets(three, {}), InvalidInput);
    EXPECT_EQ(vm.tets, two_tets(0.1).tets);  // untouched by the failed calls
}

// The check of the whole mesh pairs its faces on several threads when the mesh is large: a
// face of three tets is still found, and the one named is the one a single thread finds first
// (here two such faces, in the first and the last of the point ranges).
TEST(TetOptimiseTest, faces_of_three_tets_are_found_on_any_number_of_threads) {
    const Cube cube = jittered_cube(20, 0.0, 1);  // 9261 points: several ranges
    ASSERT_GT(cube.vm.points.size(), 2u * 4096u);
    VolumeMesh vm = cube.vm;
    // A tet over face (a, b, c) of tet t, on the side of t's fourth point: the face then has three.
    auto overlap = [&](std::size_t t) {
        const Tet c = vm.tets[t];
        const auto at = [&](int k) {
            return vm.points[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])];
        };
        const Vec3 centre = (at(0) + at(1) + at(2)) / 3.0;
        vm.points.push_back(centre + 0.5 * (at(3) - centre));
        vm.tets.push_back({c[0], c[1], c[2], static_cast<int>(vm.points.size() - 1)});
        vm.tet_region.push_back(vm.tet_region[t]);
    };
    // An interior face with a small smallest point and one with a large one.
    std::size_t low = 0, high = 0;
    auto face_min = [&](std::size_t t) {
        return std::min({vm.tets[t][0], vm.tets[t][1], vm.tets[t][2]});
    };
    auto interior = [&](std::size_t t) {
        return std::min({vm.tets[t][0], vm.tets[t][1], vm.tets[t][2]}) >=
               static_cast<int>(vm.surface_points);
    };
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        if (!interior(t)) continue;
        if (!interior(low) || face_min(t) < face_min(low)) low = t;
        if (!interior(high) || face_min(t) > face_min(high)) high = t;
    }
    ASSERT_GT(face_min(high), face_min(low) + 4096);
    overlap(high);
    overlap(low);
    std::vector<std::string> messages;
    for (const int threads : {1, 2, 3}) {
        VolumeMesh copy = vm;
        TetOptimiseParams p;
        p.threads = threads;
        try {
            optimise_tets(copy, cube.fixed_faces, p);
            ADD_FAILURE() << "no error on " << threads << " threads";
        } catch (const InvalidInput& e) {
            messages.emplace_back(e.what());
        }
    }
    ASSERT_EQ(messages.size(), 3u);
    EXPECT_NE(messages[0].find("is shared by 3 tets"), std::string::npos) << messages[0];
    EXPECT_NE(messages[0].find("(" + std::to_string(face_min(low))), std::string::npos)
        << messages[0];
    EXPECT_EQ(messages[1], messages[0]);
    EXPECT_EQ(messages[2], messages[0]);
}

TEST(TetOptimiseTest, jittered_cube_improves_and_keeps_invariants) {
    Cube cube = jittered_cube(6, 0.45, 42);
    const VolumeMesh before = cube.vm;
    const std::size_t bad_before = count_below(before, 30.0);
    ASSERT_GT(bad_before, 50u);  // the jitter made slivers
    const std::vector<int> fixed_points = {static_cast<int>(before.points.size()) - 1};
    const TetOptimiseReport r = optimise_tets(cube.vm, cube.fixed_faces, {}, fixed_points);
    expect_valid_result(before, cube.vm, cube.fixed_faces, fixed_points);
    EXPECT_EQ(r.below_target_before, bad_before);
    EXPECT_EQ(r.below_target_after, count_below(cube.vm, 30.0));
    EXPECT_LT(r.below_target_after, bad_before / 2);
    EXPECT_GT(r.min_dihedral_after, r.min_dihedral_before + 5.0);
    EXPECT_NEAR(r.min_dihedral_after, mesh_min_dihedral(cube.vm), 1e-9);
    EXPECT_GT(r.flips_23 + r.flips_32 + r.flips_other, 0u);
    EXPECT_GT(r.moves, 0u);
}

TEST(TetOptimiseTest, each_operation_alone_keeps_invariants) {
    const Cube cube = jittered_cube(5, 0.45, 7);
    for (int mode = 0; mode < 2; ++mode) {
        VolumeMesh vm = cube.vm;
        TetOptimiseParams p;
        p.flips = mode == 0;
        p.smoothing = mode == 1;
        p.max_edge_ring = 3;
        p.insertion = false;
        const TetOptimiseReport r = optimise_tets(vm, cube.fixed_faces, p);
        expect_valid_result(cube.vm, vm, cube.fixed_faces);
        // The worst tet may have no improving flip, or no free corner.
        EXPECT_GE(r.min_dihedral_after, r.min_dihedral_before) << "mode " << mode;
        EXPECT_LT(r.below_target_after, r.below_target_before) << "mode " << mode;
        if (mode == 0) {
            EXPECT_EQ(r.moves, 0u);
            EXPECT_EQ(r.flips_other, 0u);
            EXPECT_EQ(vm.points, cube.vm.points);
        } else {
            EXPECT_EQ(r.flips_23 + r.flips_32 + r.flips_other, 0u);
            EXPECT_EQ(vm.tets, cube.vm.tets);
        }
    }
}

TEST(TetOptimiseTest, interface_points_and_regions_stay) {
    Cube cube = jittered_cube(4, 0.45, 3);
    const VolumeMesh before = cube.vm;
    optimise_tets(cube.vm, cube.fixed_faces);
    for (std::size_t v = 0; v < before.points.size(); ++v) {
        if (before.points[v][2] == 0.5) {
            EXPECT_EQ(cube.vm.points[v], before.points[v]);
        }
    }
    for (std::size_t t = 0; t < cube.vm.tets.size(); ++t) {
        // Every tet lies on its region's side of the interface.
        for (int v : cube.vm.tets[t]) {
            const double z = cube.vm.points[static_cast<std::size_t>(v)][2];
            EXPECT_TRUE(cube.vm.tet_region[t] == 1 ? z <= 0.5 : z >= 0.5);
        }
    }
}

TEST(TetOptimiseTest, boundary_and_fixed_face_points_stay_even_when_not_surface_points) {
    // One region, no surface points: only the boundary rule keeps the cube's faces in place and
    // only the fixed interface (now inside the region) keeps the points of the plane z = 1/2.
    Cube cube = jittered_cube(4, 0.45, 9);
    VolumeMesh& vm = cube.vm;
    std::fill(vm.tet_region.begin(), vm.tet_region.end(), 1);
    vm.surface_points = 0;
    std::vector<Tri> interface;
    for (const Tri& f : cube.fixed_faces) {
        if (vm.points[static_cast<std::size_t>(f[0])][2] == 0.5 &&
            vm.points[static_cast<std::size_t>(f[1])][2] == 0.5 &&
            vm.points[static_cast<std::size_t>(f[2])][2] == 0.5) {
            interface.push_back(f);
        }
    }
    ASSERT_EQ(interface.size(), 32u);
    const VolumeMesh before = vm;
    const TetOptimiseReport r = optimise_tets(vm, interface);
    EXPECT_GT(r.moves, 0u);
    expect_valid_result(before, vm, interface);
    for (std::size_t v = 0; v < vm.points.size(); ++v) {
        const Vec3& p = before.points[v];
        const bool on_boundary =
            p[0] == 0.0 || p[0] == 1.0 || p[1] == 0.0 || p[1] == 1.0 || p[2] == 0.0 || p[2] == 1.0;
        if (on_boundary || p[2] == 0.5) {
            EXPECT_EQ(vm.points[v], p) << "point " << v;
        }
    }
}

TEST(TetOptimiseTest, strongly_jittered_cubes_stay_valid) {
    // Large jitter makes stars far from convex: moves and flips must check orientation.
    for (std::uint64_t seed = 1; seed <= 12; ++seed) {
        const Cube cube = jittered_cube(5, 0.9, seed);
        for (const bool flips : {false, true}) {
            VolumeMesh vm = cube.vm;
            TetOptimiseParams p;
            p.flips = flips;
            const TetOptimiseReport r = optimise_tets(vm, cube.fixed_faces, p);
            expect_valid_result(cube.vm, vm, cube.fixed_faces);
            EXPECT_GE(r.min_dihedral_after, r.min_dihedral_before) << "seed " << seed;
        }
    }
}

TEST(TetOptimiseTest, is_deterministic) {
    const Cube cube = jittered_cube(5, 0.45, 11);
    VolumeMesh a = cube.vm;
    VolumeMesh b = cube.vm;
    const TetOptimiseReport ra = optimise_tets(a, cube.fixed_faces);
    const TetOptimiseReport rb = optimise_tets(b, cube.fixed_faces);
    EXPECT_EQ(a.tets, b.tets);
    EXPECT_EQ(a.tet_region, b.tet_region);
    EXPECT_EQ(a.points, b.points);
    EXPECT_EQ(ra.flips_23, rb.flips_23);
    EXPECT_EQ(ra.moves, rb.moves);
    EXPECT_EQ(ra.min_dihedral_after, rb.min_dihedral_after);
}

TEST(TetOptimiseTest, empty_mesh_is_a_no_op) {
    VolumeMesh vm;
    const TetOptimiseReport r = optimise_tets(vm, {});
    EXPECT_TRUE(vm.tets.empty());
    EXPECT_EQ(r.below_target_after, 0u);
    EXPECT_EQ(r.flips_23 + r.flips_32 + r.flips_other + r.moves, 0u);
}

TEST(TetOptimiseTest, zero_passes_change_nothing) {
    const Cube cube = jittered_cube(3, 0.45, 5);
    VolumeMesh vm = cube.vm;
    TetOptimiseParams p;
    p.passes = 0;
    const TetOptimiseReport r = optimise_tets(vm, cube.fixed_faces, p);
    EXPECT_EQ(vm.tets, cube.vm.tets);
    EXPECT_EQ(vm.points, cube.vm.points);
    EXPECT_EQ(r.min_dihedral_after, r.min_dihedral_before);
    EXPECT_EQ(r.below_target_after, r.below_target_before);
}

TEST(TetOptimiseTest, insertion_fixes_a_sliver_of_four_fixed_points) {
    const VolumeMesh before = capped_sliver(0.05);
    const std::vector<Tri> fixed = {{0, 2, 3}, {1, 2, 3}};
    ASSERT_LT(mesh_min_dihedral(before), 10.0);
    TetOptimiseParams p;
    p.flips = false;  // the 3-2 flip of (a, b) would do as well
    p.insertion = false;
    VolumeMesh vm = before;
    TetOptimiseReport r = optimise_tets(vm, fixed, p);
    EXPECT_EQ(r.insertions, 0u);
    EXPECT_EQ(vm.tets, before.tets);
    p.insertion = true;
    vm = before;
    r = optimise_tets(vm, fixed, p);
    EXPECT_GE(r.insertions, 1u);
    EXPECT_EQ(vm.points.size(), before.points.size() + r.insertions);
    expect_valid_result(before, vm, fixed);
    expect_new_points_used(before, vm);
    EXPECT_GT(r.min_dihedral_after, 3.0 * r.min_dihedral_before);
    EXPECT_NEAR(r.min_dihedral_after, mesh_min_dihedral(vm), 1e-9);
    // The split point left the segment (a, b), off the sliver's plane.
    EXPECT_LT(vm.points[6][2], -0.05);
}

TEST(TetOptimiseTest, insertion_splits_no_edge_of_a_fixed_face_or_between_regions) {
    const VolumeMesh before = capped_sliver(0.05);
    TetOptimiseParams p;
    p.flips = false;
    VolumeMesh vm = before;
    // (0, 1, 2) makes (a, b) an edge of a fixed face.
    const std::vector<Tri> fixed = {{0, 2, 3}, {1, 2, 3}, {0, 1, 2}};
    TetOptimiseReport r = optimise_tets(vm, fixed, p);
    EXPECT_EQ(r.insertions, 0u);
    EXPECT_EQ(vm.points, before.points);
    EXPECT_EQ(vm.tets, before.tets);
    // A second region below (a, b): its ring mixes regions.
    vm = before;
    vm.tet_region = {1, 1, 1, 2, 2};
    r = optimise_tets(vm, {{0, 2, 3}, {1, 2, 3}}, p);
    EXPECT_EQ(r.insertions, 0u);
    EXPECT_EQ(vm.points, before.points);
}

TEST(TetOptimiseTest, insertion_improves_cubes_of_fixed_points_and_keeps_invariants) {
    // Every point fixed: only flips and insertion can work.
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
        Cube cube = jittered_cube(5, 0.9, seed);
        cube.vm.surface_points = cube.vm.points.size();
        VolumeMesh without = cube.vm;
        TetOptimiseParams p;
        p.insertion = false;
        const TetOptimiseReport r0 = optimise_tets(without, cube.fixed_faces, p);
        VolumeMesh with = cube.vm;
        p.insertion = true;
        const TetOptimiseReport r1 = optimise_tets(with, cube.fixed_faces, p);
        expect_valid_result(cube.vm, with, cube.fixed_faces);
        expect_new_points_used(cube.vm, with);
        EXPECT_EQ(with.points.size(), cube.vm.points.size() + r1.insertions);
        EXPECT_GE(r1.min_dihedral_after, r1.min_dihedral_before) << "seed " << seed;
        EXPECT_GT(r1.insertions, 0u) << "seed " << seed;
        EXPECT_GT(r1.min_dihedral_after, r0.min_dihedral_after) << "seed " << seed;
    }
}

TEST(TetOptimiseTest, cavity_insertions_only_raise_the_worst_tet_and_keep_invariants) {
    // Every point fixed; the cavity stage comes last, so with it the worst tet is never worse
    // than without it, and each of its insertions is a new point that some tet uses.
    std::size_t cavities = 0;
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
        Cube cube = jittered_cube(5, 0.9, seed);
        cube.vm.surface_points = cube.vm.points.size();
        VolumeMesh without = cube.vm;
        TetOptimiseParams p;
        p.cavities = false;
        const TetOptimiseReport r0 = optimise_tets(without, cube.fixed_faces, p);
        EXPECT_EQ(r0.cavity_insertions, 0u);
        VolumeMesh with = cube.vm;
        p.cavities = true;
        const TetOptimiseReport r1 = optimise_tets(with, cube.fixed_faces, p);
        expect_valid_result(cube.vm, with, cube.fixed_faces);
        expect_new_points_used(cube.vm, with);
        EXPECT_EQ(with.points.size(), cube.vm.points.size() + r1.insertions);
        EXPECT_LE(r1.cavity_insertions, r1.insertions);
        EXPECT_GE(r1.min_dihedral_after, r0.min_dihedral_after) << "seed " << seed;
        EXPECT_NEAR(r1.min_dihedral_after, mesh_min_dihedral(with), 1e-9);
        if (r1.cavity_insertions == 0) {
            EXPECT_EQ(with.tets, without.tets) << "seed " << seed;
        }
        cavities += r1.cavity_insertions;
    }
    EXPECT_GT(cavities, 0u);
}

TEST(TetOptimiseTest, insertion_is_deterministic) {
    Cube cube = jittered_cube(5, 0.9, 4);
    cube.vm.surface_points = cube.vm.points.size();
    VolumeMesh a = cube.vm;
    VolumeMesh b = cube.vm;
    const TetOptimiseReport ra = optimise_tets(a, cube.fixed_faces);
    const TetOptimiseReport rb = optimise_tets(b, cube.fixed_faces);
    EXPECT_GT(ra.insertions, 0u);
    EXPECT_EQ(ra.insertions, rb.insertions);
    EXPECT_EQ(a.points, b.points);
    EXPECT_EQ(a.tets, b.tets);
    EXPECT_EQ(a.tet_region, b.tet_region);
    EXPECT_EQ(ra.min_dihedral_after, rb.min_dihedral_after);
}

namespace {

// The share of the mesh's edges within [1/sqrt(2), sqrt(2)] of the mean target of their ends,
// measured here from the mesh alone.
double share_in_band(const VolumeMesh& vm, const std::vector<double>& target) {
    std::map<std::pair<int, int>, bool> edges;
    for (const auto& c : vm.tets) {
        for (int i = 0; i < 4; ++i) {
            for (int j = i + 1; j < 4; ++j) {
                const int a =
                    std::min(c[static_cast<std::size_t>(i)], c[static_cast<std::size_t>(j)]);
                const int b =
                    std::max(c[static_cast<std::size_t>(i)], c[static_cast<std::size_t>(j)]);
                const double h = 0.5 * (target[static_cast<std::size_t>(a)] +
                                        target[static_cast<std::size_t>(b)]);
                const double r = (vm.points[static_cast<std::size_t>(a)] -
                                  vm.points[static_cast<std::size_t>(b)])
                                     .norm() /
                                 h;
                edges[{a, b}] = r >= std::sqrt(0.5) && r <= std::sqrt(2.0);
            }
        }
    }
    std::size_t inside = 0;
    for (const auto& [e, in] : edges) {
        inside += in ? 1 : 0;
    }
    return static_cast<double>(inside) / static_cast<double>(edges.size());
}

void expect_every_point_used(const VolumeMesh& vm) {
    std::vector<bool> used(vm.points.size(), false);
    for (const auto& c : vm.tets) {
        for (int v : c) {
            used[static_cast<std::size_t>(v)] = true;
        }
    }
    for (std::size_t v = 0; v < vm.points.size(); ++v) {
        EXPECT_TRUE(used[v]) << "point " << v;
    }
}

}  // namespace

TEST(TetOptimiseTest, size_adaptation_splits_edges_longer_than_the_target) {
    // Cells of 1/4 and a target of 1/8: the interior edges (1, sqrt 2 and sqrt 3 cells) are all
    // too long; the surface edges must stay as they are.
    Cube cube = jittered_cube(4, 0.2, 5);
    const VolumeMesh before = cube.vm;
    std::vector<double> target(before.points.size(), 0.125);
    const TetOptimiseReport r = optimise_tets(cube.vm, cube.fixed_faces, {}, {}, &target);
    expect_valid_result(before, cube.vm, cube.fixed_faces);
    expect_every_point_used(cube.vm);
    ASSERT_EQ(target.size(), cube.vm.points.size());
    EXPECT_GT(r.splits, 100u);
    EXPECT_GT(cube.vm.points.size(), before.points.size() + 100);
    EXPECT_NEAR(r.in_band_before,
                share_in_band(before, std::vector<double>(before.points.size(), 0.125)), 1e-12);
    EXPECT_NEAR(r.in_band_after, share_in_band(cube.vm, target), 1e-12);
    EXPECT_GT(r.in_band_after, r.in_band_before + 0.3);
    // A split or collapse never takes the worst tet below min(its worst before, the floor).
    EXPECT_GE(r.min_dihedral_after,
              std::min(r.min_dihedral_before, TetOptimiseParams{}.size_floor_deg));
    for (std::size_t v = before.points.size(); v < target.size(); ++v) {
        EXPECT_EQ(target[v], 0.125);
    }
}

TEST(TetOptimiseTest, size_adaptation_collapses_free_points_along_short_edges) {
    // Cells of 1/7 and a target of 1/2: the free points are too close together and go, the
    // surface points stay at their indices. (Odd n: no fixed interface, whose points would be
    // interleaved with the free ones, which keeps those from going.)
    Cube cube = jittered_cube(7, 0.2, 8);
    const VolumeMesh before = cube.vm;
    std::vector<double> target(before.points.size(), 0.5);
    for (std::size_t v = 0; v < target.size(); ++v) {
        target[v] += 1e-3 * static_cast<double>(v % 7);  // not uniform: targets must follow
    }
    const std::vector<double> target_before = target;
    const TetOptimiseReport r = optimise_tets(cube.vm, cube.fixed_faces, {}, {}, &target);
    expect_valid_result(before, cube.vm, cube.fixed_faces);
    expect_every_point_used(cube.vm);
    EXPECT_GT(r.collapses, 20u);
    ASSERT_EQ(target.size(), cube.vm.points.size());
    EXPECT_EQ(cube.vm.points.size() + r.collapses, before.points.size() + r.splits + r.insertions);
    for (std::size_t v = 0; v < before.surface_points; ++v) {
        EXPECT_EQ(target[v], target_before[v]);
    }
    EXPECT_GT(r.in_band_after, r.in_band_before);
    EXPECT_NEAR(r.in_band_after, share_in_band(cube.vm, target), 1e-12);
    EXPECT_GE(r.min_dihedral_after,
              std::min(r.min_dihedral_before, TetOptimiseParams{}.size_floor_deg));
}

TEST(TetOptimiseTest, a_cap_in_a_corner_of_three_fixed_faces_gets_a_point_through_its_free_face) {
    // The cap (a, b, c, d), d just above the middle of abc, has its three faces around d fixed:
    // all six of its edges lie on fixed faces and all its corners are fixed, so no edge split,
    // edge removal or move can change it. Its free face abc is shared with (a, c, b, e), e far
    // below. Without flips only a split of that face helps: the new point goes below abc and
    // the six tets around it are good.
    VolumeMesh vm;
    vm.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1.0 / 3, 1.0 / 3, 0.02),
                 Vec3(1.0 / 3, 1.0 / 3, -1)};
    vm.surface_points = 5;
    vm.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
    vm.tet_region = {1, 1};
    const std::vector<Tri> fixed = {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    const VolumeMesh before = vm;
    TetOptimiseParams p;
    p.flips = false;
    const TetOptimiseReport r = optimise_tets(vm, fixed, p);
    expect_valid_result(before, vm, fixed);
    EXPECT_LT(r.min_dihedral_before, 5.0);
    EXPECT_EQ(r.insertions, 1u);
    ASSERT_EQ(vm.points.size(), 6u);
    EXPECT_LT(vm.points[5][2], 0.0);  // below the cap: into the tet across its free face
    EXPECT_EQ(vm.tets.size(), 6u);
    EXPECT_GT(r.min_dihedral_after, 20.0);
    // Without insertion nothing can be done.
    VolumeMesh kept = before;
    p.insertion = false;
    EXPECT_EQ(optimise_tets(kept, fixed, p).min_dihedral_after, r.min_dihedral_before);
}

TEST(TetOptimiseTest, regions_on_any_number_of_threads_give_the_same_mesh) {
    // Two regions (z below and above the interface at 1/2), sizes adapted in both: splits and
    // collapses add and remove points in each. The regions are optimised apart, so one thread,
    // two, or more than there are regions give the same points, tets, targets and report.
    const Cube cube = jittered_cube(6, 0.3, 21);
    std::vector<VolumeMesh> meshes;
    std::vector<std::vector<double>> targets;
    std::vector<TetOptimiseReport> reports;
    for (const int threads : {1, 2, 5}) {
        VolumeMesh vm = cube.vm;
        std::vector<double> target(vm.points.size(), 0.3);
        for (std::size_t v = 0; v < target.size(); ++v) {
            target[v] -= 0.02 * static_cast<double>(v % 5);
        }
        TetOptimiseParams p;
        p.threads = threads;
        reports.push_back(optimise_tets(vm, cube.fixed_faces, p, {}, &target));
        expect_valid_result(cube.vm, vm, cube.fixed_faces);
        expect_every_point_used(vm);
        EXPECT_TRUE(std::is_sorted(vm.tet_region.begin(), vm.tet_region.end()));
        meshes.push_back(vm);
        targets.push_back(target);
    }
    EXPECT_GT(reports[0].splits, 0u);
    EXPECT_GT(reports[0].collapses, 0u);
    for (std::size_t k = 1; k < meshes.size(); ++k) {
        EXPECT_EQ(meshes[k].points, meshes[0].points);
        EXPECT_EQ(meshes[k].tets, meshes[0].tets);
        EXPECT_EQ(meshes[k].tet_region, meshes[0].tet_region);
        EXPECT_EQ(targets[k], targets[0]);
        EXPECT_EQ(reports[k].moves, reports[0].moves);
        EXPECT_EQ(reports[k].in_band_after, reports[0].in_band_after);
        EXPECT_EQ(reports[k].min_dihedral_after, reports[0].min_dihedral_after);
    }
    EXPECT_NEAR(reports[0].in_band_after, share_in_band(meshes[0], targets[0]), 1e-12);
    TetOptimiseParams bad;
    bad.threads = -1;
    VolumeMesh vm = cube.vm;
    EXPECT_THROW(optimise_tets(vm, cube.fixed_faces, bad), InvalidInput);
}

TEST(TetOptimiseTest, a_face_of_three_tets_in_two_regions_is_refused) {
    // Each region alone is conforming; the whole is not, and is checked as a whole.
    const Cube cube = jittered_cube(2, 0.0, 1);
    VolumeMesh vm = cube.vm;
    // A second tet of region 2 on a face of the interface z = 1/2 (a face of a tet of each
    // region): that face then has three tets.
    bool added = false;
    for (std::size_t t = 0; t < vm.tets.size() && !added; ++t) {
        const auto c = vm.tets[t];
        for (int i = 0; i < 4 && !added; ++i) {
            std::array<int, 3> f{};
            int k = 0;
            for (int j = 0; j < 4; ++j) {
                if (j != i) f[static_cast<std::size_t>(k++)] = c[static_cast<std::size_t>(j)];
            }
            if (vm.tet_region[t] != 1 || !std::all_of(f.begin(), f.end(), [&](int v) {
                    return vm.points[static_cast<std::size_t>(v)][2] == 0.5;
                })) {
                continue;
            }
            Vec3 apex = vm.points[static_cast<std::size_t>(c[static_cast<std::size_t>(i)])];
            apex[2] = 0.5 + (0.5 - apex[2]);  // mirrored into region 2
            vm.points.push_back(apex);
            std::array<int, 4> n = {f[0], f[1], f[2], static_cast<int>(vm.points.size()) - 1};
            if (orientation(vm.points[static_cast<std::size_t>(n[0])],
                            vm.points[static_cast<std::size_t>(n[1])],
                            vm.points[static_cast<std::size_t>(n[2])], apex) < 0) {
                std::swap(n[0], n[1]);
            }
            vm.tets.push_back(n);
            vm.tet_region.push_back(2);
            added = true;
        }
    }
    ASSERT_TRUE(added);
    EXPECT_THROW(optimise_tets(vm, cube.fixed_faces), InvalidInput);
}

TEST(TetOptimiseTest, size_adaptation_is_deterministic_and_can_be_switched_off) {
    const Cube cube = jittered_cube(5, 0.45, 13);
    std::vector<double> ta(cube.vm.points.size(), 0.12), tb = ta, tc = ta;
    VolumeMesh a = cube.vm, b = cube.vm, c = cube.vm, d = cube.vm;
    optimise_tets(a, cube.fixed_faces, {}, {}, &ta);
    optimise_tets(b, cube.fixed_faces, {}, {}, &tb);
    EXPECT_EQ(a.points, b.points);
    EXPECT_EQ(a.tets, b.tets);
    EXPECT_EQ(ta, tb);
    TetOptimiseParams off;
    off.sizing = false;
    const TetOptimiseReport r = optimise_tets(c, cube.fixed_faces, off, {}, &tc);
    EXPECT_EQ(r.splits + r.collapses, 0u);
    EXPECT_GE(r.in_band_after, 0.0);  // measured all the same
    optimise_tets(d, cube.fixed_faces, off);
    EXPECT_EQ(c.tets, d.tets);  // without sizing the target changes nothing
    EXPECT_EQ(c.points, d.points);
}

TEST(TetOptimiseTest, size_adaptation_rejects_a_bad_target) {
    const Cube cube = jittered_cube(3, 0.2, 2);
    VolumeMesh vm = cube.vm;
    std::vector<double> short_target(vm.points.size() - 1, 0.3);
    EXPECT_THROW(optimise_tets(vm, cube.fixed_faces, {}, {}, &short_target), InvalidInput);
    for (const double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
        std::vector<double> target(vm.points.size(), 0.3);
        target[3] = bad;
        EXPECT_THROW(optimise_tets(vm, cube.fixed_faces, {}, {}, &target), InvalidInput);
    }
    EXPECT_EQ(vm.points, cube.vm.points);
    EXPECT_EQ(vm.tets, cube.vm.tets);
}

TEST(TetOptimiseTest, size_adaptation_keeps_the_indices_of_fixed_face_points) {
    // Even n: the fixed interface's points lie among the free ones; the free points below the
    // last of them must stay (they would renumber it), only later ones may go.
    Cube cube = jittered_cube(6, 0.2, 8);
    const VolumeMesh before = cube.vm;
    int last_fixed = 0;
    for (const Tri& f : cube.fixed_faces) {
        last_fixed = std::max({last_fixed, f[0], f[1], f[2]});
    }
    ASSERT_GT(static_cast<std::size_t>(last_fixed), before.surface_points);
    std::vector<double> target(before.points.size(), 0.5);
    const TetOptimiseReport r = optimise_tets(cube.vm, cube.fixed_faces, {}, {}, &target);
    expect_valid_result(before, cube.vm, cube.fixed_faces);
    expect_every_point_used(cube.vm);
    for (int v = 0; v <= last_fixed; ++v) {
        if (before.points[static_cast<std::size_t>(v)][2] == 0.5) {
            EXPECT_EQ(cube.vm.points[static_cast<std::size_t>(v)],
                      before.points[static_cast<std::size_t>(v)]);
        }
    }
    EXPECT_GE(cube.vm.points.size(), static_cast<std::size_t>(last_fixed) + 1);
    EXPECT_GT(r.in_band_after, r.in_band_before);
}
