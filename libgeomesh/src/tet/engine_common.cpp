// What the volume engines share: the result's wire format and the graded target spacing.

#include "engine_common.h"

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>

#include "geomesh/core/error.h"

namespace geomesh::detail {

EngineFaults& engine_faults_for_tests() {
    static EngineFaults faults;
    return faults;
}

namespace {

template <class T>
void put(std::FILE* f, const T* data, std::size_t count) {
    if (count && std::fwrite(data, sizeof(T), count, f) != count) {
        throw std::runtime_error("cannot write the engine result");
    }
}

template <class T>
const char* get(const char* p, const char* end, T* data, std::size_t count) {
    const std::size_t bytes = sizeof(T) * count;
    if (static_cast<std::size_t>(end - p) < bytes) {
        throw AlgorithmFailure("the engine's result is truncated");
    }
    if (bytes) std::memcpy(data, p, bytes);
    return p + bytes;
}

}  // namespace

void write_engine_result(std::FILE* out,
                         const double* xyz,
                         std::uint64_t points,
                         const int* tets,
                         std::uint64_t n_tets,
                         const int* neighbours,
                         const double* spacing) {
    const std::uint64_t nm = spacing ? points : 0, nn = neighbours ? n_tets : 0;
    put(out, &points, 1);
    put(out, &n_tets, 1);
    put(out, &nm, 1);
    put(out, &nn, 1);
    put(out, xyz, points * 3);
    put(out, tets, n_tets * 4);
    if (nn) put(out, neighbours, n_tets * 4);
    if (nm) put(out, spacing, points);
}

EngineResult read_engine_result(const std::string& data) {
    static_assert(sizeof(std::array<int, 4>) == 4 * sizeof(int));
    EngineResult r;
    const char* p = data.data();
    const char* end = p + data.size();
    std::uint64_t np = 0, nt = 0, nm = 0, nn = 0;
    p = get(p, end, &np, 1);
    p = get(p, end, &nt, 1);
    p = get(p, end, &nm, 1);
    p = get(p, end, &nn, 1);
    std::vector<double> coords(np * 3);
    p = get(p, end, coords.data(), coords.size());
    r.points.resize(np);
    for (std::size_t i = 0; i < np; ++i) {
        r.points[i] = Vec3(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
    }
    // Through the arrays' storage (data() of an empty vector may be null: no member call on it).
    r.tets.resize(nt);
    p = get(p, end, reinterpret_cast<int*>(r.tets.data()), nt * 4);
    if (nn) {
        r.neighbours.resize(nt);
        p = get(p, end, reinterpret_cast<int*>(r.neighbours.data()), nt * 4);
    }
    if (nm) {
        r.point_spacing.resize(np);
        get(p, end, r.point_spacing.data(), np);
    }
    return r;
}

std::vector<double> graded_spacing(const double* xyz,
                                   std::size_t points,
                                   const int* tets,
                                   std::size_t n_tets,
                                   const PlcInput& plc,
                                   double gradation) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    auto point = [&](std::size_t i) { return Vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]); };
    std::vector<double> h(points, kInf);
    for (std::size_t i = 0; i < points; ++i) {
        if (i < plc.point_spacing.size()) h[i] = plc.point_spacing[i];
        if (plc.volume_spacing) h[i] = std::min(h[i], plc.volume_spacing(point(i)));
    }
    // Adjacency over tet edges (duplicates are harmless).
    std::vector<std::vector<int>> adj(points);
    for (std::size_t t = 0; t < n_tets; ++t) {
        const int* c = &tets[4 * t];
        for (int a = 0; a < 4; ++a) {
            for (int b = a + 1; b < 4; ++b) {
                adj[static_cast<std::size_t>(c[a])].push_back(c[b]);
                adj[static_cast<std::size_t>(c[b])].push_back(c[a]);
            }
        }
    }
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    for (std::size_t i = 0; i < points; ++i) {
        if (std::isfinite(h[i])) queue.emplace(h[i], static_cast<int>(i));
    }
    while (!queue.empty()) {
        const auto [hv, v] = queue.top();
        queue.pop();
        const auto vi = static_cast<std::size_t>(v);
        if (hv > h[vi]) continue;
        for (int u : adj[vi]) {
            const auto ui = static_cast<std::size_t>(u);
            const double cand = hv + gradation * (point(vi) - point(ui)).norm();
            if (cand < h[ui]) {
                h[ui] = cand;
                queue.emplace(cand, u);
            }
        }
    }
    for (double& x : h) {
        if (!std::isfinite(x)) x = 0.0;
    }
    return h;
}

}  // namespace geomesh::detail
