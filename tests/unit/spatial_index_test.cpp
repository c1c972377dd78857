#include "geomesh/core/spatial_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "geomesh/core/geometry.h"
#include "geomesh/core/id_map.h"

using namespace geomesh;

namespace {

// The nearest squared distance and the first triangle at it.
std::pair<double, std::uint32_t> brute_force(const std::vector<std::array<Vec3, 3>>& tris,
                                             const Vec3& p) {
    double best = std::numeric_limits<double>::infinity();
    std::uint32_t at = 0;
    for (std::size_t i = 0; i < tris.size(); ++i) {
        const auto& t = tris[i];
        const double d2 = (closest_on_triangle(p, t[0], t[1], t[2]).point - p).sqrnorm();
        if (d2 < best) best = d2, at = static_cast<std::uint32_t>(i);
    }
    return {best, at};
}

// A wavy sheet of small triangles, a few huge ones across it (the grid's list of large
// triangles) and scattered slivers: TriangleGrid's nearest distance must be the brute-force
// one for points on the sheet, near it, far off and outside the grid's box.
TEST(TriangleGridTest, closest_matches_brute_force) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<std::array<Vec3, 3>> tris;
    const Vec3 o(550000.0, 7816000.0, -9000.0);
    const int n = 30;
    auto z = [](double x, double y) { return 40.0 * std::sin(x / 300.0) * std::cos(y / 200.0); };
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            const double x0 = 100.0 * i, y0 = 100.0 * j, x1 = x0 + 100.0, y1 = y0 + 100.0;
            const Vec3 a = o + Vec3(x0, y0, z(x0, y0)), b = o + Vec3(x1, y0, z(x1, y0)),
                       c = o + Vec3(x1, y1, z(x1, y1)), d = o + Vec3(x0, y1, z(x0, y1));
            tris.push_back({a, b, c});
            tris.push_back({a, c, d});
        }
    }
    for (int k = 0; k < 3; ++k) {  // huge, tilted
        tris.push_back({o + Vec3(-500.0, -500.0, -800.0 + 300.0 * k),
                        o + Vec3(3500.0, -400.0, -700.0 + 300.0 * k),
                        o + Vec3(1000.0, 3500.0, 200.0 * k)});
    }
    for (int k = 0; k < 50; ++k) {  // slivers
        const Vec3 a = o + Vec3(3000.0 * u(rng), 3000.0 * u(rng), 200.0 * u(rng) - 100.0);
        const Vec3 e(300.0 * u(rng), 300.0 * u(rng), 10.0 * u(rng));
        tris.push_back({a, a + e, a + 0.5 * e + Vec3(0.0, 0.0, 0.01)});
    }
    const TriangleGrid grid(tris);
    ASSERT_EQ(grid.size(), tris.size());
    for (int k = 0; k < 3000; ++k) {
        Vec3 p;
        const double x = 3000.0 * u(rng), y = 3000.0 * u(rng);
        switch (k % 4) {
            case 0:
                p = o + Vec3(x, y, z(x, y));
                break;  // on the sheet
            case 1:
                p = o + Vec3(x, y, z(x, y) + 20.0 * u(rng) - 10.0);
                break;  // near it
            case 2:
                p = o + Vec3(x, y, 2000.0 * u(rng) - 1000.0);
                break;  // far off
            default:
                p = o + Vec3(20000.0 * u(rng) - 10000.0, -5000.0, 3000.0);
                break;  // outside
        }
        const TriangleGrid::Hit hit = grid.closest(p);
        const auto [best, at] = brute_force(tris, p);
        ASSERT_EQ(hit.distance2, best) << "query " << k;
        ASSERT_EQ(hit.triangle, at) << "query " << k;  // ties: the first
        ASSERT_EQ((hit.point - p).sqrnorm(), hit.distance2);
    }
    EXPECT_TRUE(std::isinf(TriangleGrid({}).closest(o).distance2));
}

// What TriangleGrid and the remesher's reference skip triangles by: a closest point computed by
// closest_on_triangle lies in the triangle's closest_point_box, so the box's distance never
// exceeds the computed one; for triangles from metres to kilometres at UTM-like coordinates,
// slivers and needles among them, and points on, near and far from them.
TEST(TriangleGridTest, closest_points_lie_in_their_boxes) {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Vec3 o(3.7e6, 4.1e5, -8000.0);
    for (int k = 0; k < 20000; ++k) {
        const double size = std::pow(10.0, -1.0 + 4.0 * u(rng));
        const Vec3 a = o + 1e4 * Vec3(u(rng), u(rng), u(rng));
        Vec3 e1 = size * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        Vec3 e2 = size * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        if (k % 3 == 0) e2 = e1 * (1.0 + 1e-7 * u(rng)) + 1e-9 * size * Vec3(0, 0, 1);  // sliver
        const std::array<Vec3, 3> t{a, a + e1, a + e2};
        const Box3 box = closest_point_box(t);
        const double reach = std::pow(10.0, -3.0 + 6.0 * u(rng));
        const Vec3 p =
            a + 0.5 * (e1 + e2) * u(rng) + reach * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        const Vec3 c = closest_on_triangle(p, t[0], t[1], t[2]).point;
        ASSERT_TRUE(box.contains(c)) << "triangle " << k;
        ASSERT_LE(box_distance2(box, p), (c - p).sqrnorm()) << "triangle " << k;
    }
    Box3 unit;
    unit.extend(Vec3(0, 0, 0));
    unit.extend(Vec3(1, 1, 1));
    EXPECT_EQ(box_distance2(unit, Vec3(0.5, 0.5, 0.5)), 0.0);
    EXPECT_EQ(box_distance2(unit, Vec3(3, 0.5, -2)), 4.0 + 4.0);
}

// BoxIndex under inserts, moves and removals of boxes from centimetres to kilometres: both
// queries give exactly the ids a brute-force scan finds, sorted, with the stored boxes.
TEST(BoxIndexTest, queries_match_brute_force) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    BoxIndex index(50.0);
    std::map<std::uint64_t, Box3> boxes;
    auto random_box = [&]() {
        Box3 b;
        const Vec3 lo(10000.0 * u(rng), 10000.0 * u(rng), 1000.0 * u(rng));
        const double size = std::pow(10.0, -2.0 + 5.0 * u(rng));  // 1 cm to 1 km
        b.extend(lo);
        b.extend(lo + size * Vec3(u(rng), u(rng), u(rng)));
        return b;
    };
    for (std::uint64_t id = 0; id < 3000; ++id) {
        boxes[id] = random_box();
        index.insert(id, boxes[id]);
    }
    for (std::uint64_t id = 0; id < 3000; id += 3) {  // moves and removals
        if (id % 2) {
            boxes[id] = random_box();
            index.update(id, boxes[id]);
        } else {
            boxes.erase(id);
            index.remove(id);
        }
    }
    ASSERT_EQ(index.size(), boxes.size());
    std::vector<std::pair<std::uint64_t, Box3>> with_boxes;
    for (int k = 0; k < 300; ++k) {
        Box3 q = random_box();
        if (k % 10 == 0) q.inflate(5000.0);  // a huge query
        std::vector<std::uint64_t> want;
        for (const auto& [id, b] : boxes)
            if (b.overlaps(q)) want.push_back(id);
        ASSERT_EQ(index.query(q), want) << "query " << k;
        index.query(q, with_boxes);
        ASSERT_EQ(with_boxes.size(), want.size());
        for (std::size_t i = 0; i < want.size(); ++i) {
            ASSERT_EQ(with_boxes[i].first, want[i]);
            ASSERT_TRUE(with_boxes[i].second.contains(boxes[want[i]]));
            ASSERT_TRUE(boxes[want[i]].contains(with_boxes[i].second));
        }
    }
}

// IdMap against std::map under inserts and erases of 12,800 keys in a map of a few thousand
// (the erases shift probe runs back): every key present is found with its value, every key
// erased is gone, the size matches; a moved-from map is empty and usable.
TEST(IdMapTest, matches_std_map_under_inserts_and_erases) {
    std::mt19937_64 rng(11);
    IdMap<std::vector<int>> map;
    std::map<std::uint64_t, std::vector<int>> want;
    auto random_key = [&]() {
        const std::uint64_t i = rng() % 40, j = rng() % 40, k = rng() % 8;
        return (i << 42) | (j << 21) | k;
    };
    for (int step = 0; step < 200000; ++step) {
        const std::uint64_t key = random_key();
        if (rng() % 3 == 0) {
            ASSERT_EQ(map.erase(key), want.erase(key) == 1) << "step " << step;
        } else {
            const int v = static_cast<int>(rng() % 1000);
            map[key].push_back(v);
            want[key].push_back(v);
        }
        if (step % 997 == 0) {
            ASSERT_EQ(map.size(), want.size());
            for (std::uint64_t i = 0; i < 40; ++i) {
                for (std::uint64_t j = 0; j < 40; ++j) {
                    for (std::uint64_t k = 0; k < 8; ++k) {
                        const std::uint64_t key2 = (i << 42) | (j << 21) | k;
                        const auto it = want.find(key2);
                        const std::vector<int>* got = map.find(key2);
                        ASSERT_EQ(got != nullptr, it != want.end()) << "step " << step;
                        if (got) {
                            ASSERT_EQ(*got, it->second);
                        }
                    }
                }
            }
        }
    }
    for (const auto& [key, v] : want) {
        ASSERT_NE(map.find(key), nullptr);
        EXPECT_EQ(*map.find(key), v);
    }
    EXPECT_EQ(map.size(), want.size());
    EXPECT_FALSE(map.erase(~std::uint64_t(0)));
    IdMap<std::vector<int>> moved = std::move(map);
    EXPECT_EQ(moved.size(), want.size());
    EXPECT_EQ(map.size(), 0u);  // NOLINT(bugprone-use-after-move): defined, and tested
    EXPECT_EQ(map.find(want.begin()->first), nullptr);
    map[7].push_back(1);
    EXPECT_EQ(map.size(), 1u);
}

// BoxTree over points and boxes from centimetres to kilometres, clustered on a sheet as a
// surface's samples are: every item overlapping a query is visited (leaves may add others),
// each once; a visit stops when asked to; the same boxes give the same visiting order.
TEST(BoxTreeTest, visits_every_overlapping_item_once) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Box3> boxes;
    for (int k = 0; k < 5000; ++k) {
        Box3 b;
        const double x = 10000.0 * u(rng), y = 10000.0 * u(rng);
        const Vec3 lo(x, y, 0.1 * x + 50.0 * u(rng));
        b.extend(lo);
        if (k % 2)
            b.extend(lo + std::pow(10.0, -2.0 + 5.0 * u(rng)) * Vec3(u(rng), u(rng), u(rng)));
        boxes.push_back(b);
    }
    for (int k = 0; k < 20; ++k) boxes.push_back(boxes[static_cast<std::size_t>(k)]);  // equal
    const BoxTree tree(boxes), again(boxes);
    ASSERT_EQ(tree.size(), boxes.size());
    std::vector<std::uint32_t> sorted = tree.order();  // a permutation of the items
    std::sort(sorted.begin(), sorted.end());
    for (std::uint32_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
    for (int k = 0; k < 300; ++k) {
        Box3 q;
        const Vec3 lo(10000.0 * u(rng), 10000.0 * u(rng), 1000.0 * u(rng) - 100.0);
        q.extend(lo);
        q.extend(lo + 800.0 * Vec3(u(rng), u(rng), u(rng)));
        if (k % 10 == 0) q.inflate(5000.0);
        std::vector<std::uint32_t> seen, seen_again;
        tree.visit(q, [&](std::uint32_t i) {
            seen.push_back(i);
            return false;
        });
        again.visit(q, [&](std::uint32_t i) {
            seen_again.push_back(i);
            return false;
        });
        EXPECT_EQ(seen, seen_again);
        std::vector<std::uint32_t> slots;  // the same items by their slots
        tree.visit_slots(q, [&](std::uint32_t slot) {
            slots.push_back(tree.order()[slot]);
            return false;
        });
        EXPECT_EQ(slots, seen);
        const std::set<std::uint32_t> unique(seen.begin(), seen.end());
        ASSERT_EQ(unique.size(), seen.size()) << "an item visited twice, query " << k;
        for (std::uint32_t i = 0; i < boxes.size(); ++i) {
            if (boxes[i].overlaps(q)) {
                ASSERT_TRUE(unique.count(i)) << "query " << k << " item " << i;
            }
        }
        if (seen.size() > 2) {  // stopping after the second
            int calls = 0;
            EXPECT_TRUE(tree.visit(q, [&](std::uint32_t) { return ++calls == 2; }));
            EXPECT_EQ(calls, 2);
        }
    }
    EXPECT_FALSE(BoxTree().visit(Box3(), [](std::uint32_t) { return true; }));
}

// BoxTree prunes: a small query on a grid of points visits the leaves around it only (at most
// 8 items per leaf it touches), not the whole tree; 1 to 9 items and 10,000 equal points work.
TEST(BoxTreeTest, small_queries_visit_few_items) {
    std::vector<Box3> points;
    for (int i = 0; i < 100; ++i) {
        for (int j = 0; j < 100; ++j) {
            Box3 b;
            b.extend(Vec3(10.0 * i, 10.0 * j, 0.01 * i * j));
            points.push_back(b);
        }
    }
    const BoxTree tree(points);
    for (int k = 0; k < 50; ++k) {
        Box3 q;
        q.extend(Vec3(std::fmod(173.0 * k, 990.0), std::fmod(311.0 * k, 990.0), -1.0));
        q.extend(q.lo + Vec3(15.0, 15.0, 200.0));  // 1 to 4 points
        std::size_t visited = 0, inside = 0, want = 0;
        for (const Box3& b : points) want += q.contains(b.lo);
        tree.visit(q, [&](std::uint32_t i) {
            ++visited;
            inside += q.contains(points[i].lo);
            return false;
        });
        EXPECT_EQ(inside, want) << "query " << k;
        EXPECT_GE(want, 1u);
        EXPECT_LE(visited, 64u) << "query " << k;  // a few leaves, not 10,000 points
    }
    for (std::size_t n = 1; n <= 9; ++n) {
        const std::vector<Box3> few(points.begin(), points.begin() + static_cast<long>(n));
        std::size_t visited = 0;
        BoxTree(few).visit(few[0], [&](std::uint32_t) { return ++visited, false; });
        EXPECT_GE(visited, 1u);
        EXPECT_LE(visited, n);
    }
    const std::vector<Box3> same(10000, points[5]);
    const BoxTree equal(same);
    std::size_t visited = 0;
    equal.visit(points[5], [&](std::uint32_t) { return ++visited, false; });
    EXPECT_EQ(visited, same.size());
    Box3 away = points[5];
    away.inflate(-1.0);  // an empty box overlaps nothing
    visited = 0;
    equal.visit(away, [&](std::uint32_t) { return ++visited, false; });
    EXPECT_EQ(visited, 0u);
}

}  // namespace
