#pragma once
// Generated fixtures for tests (STYLE.md sec. 8).

#include <cmath>

#include "geomesh/core/assemble.h"
#include "geomesh/core/checks.h"
#include "geomesh/core/model.h"

namespace geomesh::test {

/// A planar grid of n x n quads (2 triangles each) of size `size` in the plane z = z0, as a raw
/// surface appended to `raw`.
inline void add_grid(RawModel& raw,
                     const std::string& name,
                     int n,
                     double size,
                     double z0,
                     SurfaceKind kind = SurfaceKind::unknown) {
    const int base = static_cast<int>(raw.points.size());
    for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
            raw.points.emplace_back(size * i / n, size * j / n, z0);
        }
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
    raw.surfaces.push_back(std::move(s));
}

/// A model of one grid surface.
inline Model grid_model(int n = 4, double size = 1.0) {
    RawModel raw;
    raw.source = "grid";
    add_grid(raw, "grid", n, size, 0.0);
    return assemble(std::move(raw));
}

/// Three half-planes through the line x = 0, z = 0 (a "book" of three pages): surfaces share
/// that line; each is an n x n grid. The line has 3 faces around each edge.
inline Model book_model(int n = 4) {
    RawModel raw;
    raw.source = "book";
    const double angles[3] = {0.0, 2.0, 4.0};
    for (int page = 0; page < 3; ++page) {
        const int base = static_cast<int>(raw.points.size());
        for (int j = 0; j <= n; ++j) {
            for (int i = 0; i <= n; ++i) {
                const double r = static_cast<double>(i) / n;
                raw.points.emplace_back(r * std::cos(angles[page]), static_cast<double>(j) / n,
                                        r * std::sin(angles[page]));
            }
        }
        RawSurface s;
        s.name = "page" + std::to_string(page);
        auto id = [&](int i, int j) { return base + j * (n + 1) + i; };
        for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
                s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
                s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
            }
        }
        raw.surfaces.push_back(std::move(s));
    }
    return assemble(std::move(raw));
}

/// Asserts every model invariant (checks.h).
inline void expect_valid(const Model& model) {
    const auto v = model_violations(model);
    EXPECT_TRUE(v.empty()) << (v.empty() ? std::string() : v.front());
}

}  // namespace geomesh::test
