#include "geomesh/core/spatial_index.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "geomesh/core/geometry.h"

using namespace geomesh;

namespace {

double brute_force(const std::vector<std::array<Vec3, 3>>& tris, const Vec3& p) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : tris) {
        best = std::min(best, (closest_on_triangle(p, t[0], t[1], t[2]).point - p).sqrnorm());
    }
    return best;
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
        ASSERT_EQ(hit.distance2, brute_force(tris, p)) << "query " << k;
        ASSERT_LT(hit.triangle, tris.size());
        ASSERT_EQ((hit.point - p).sqrnorm(), hit.distance2);
    }
    EXPECT_TRUE(std::isinf(TriangleGrid({}).closest(o).distance2));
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

}  // namespace
