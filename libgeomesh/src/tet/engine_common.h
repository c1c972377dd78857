#pragma once
// What the volume engines share (internal): the result's wire format from the engine process
// to gm-tet, the graded target spacing over a tet mesh, and the key of an unordered triangle.

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "geomesh/tet.h"

namespace geomesh::detail {

/// Key of an unordered triangle (sorted node indices).
struct TriKey {
    std::array<int, 3> v;
    explicit TriKey(int a, int b, int c) : v{a, b, c} { std::sort(v.begin(), v.end()); }
    bool operator==(const TriKey&) const = default;
    bool operator<(const TriKey& o) const { return v < o.v; }
};
struct TriKeyHash {
    std::size_t operator()(const TriKey& k) const {
        std::uint64_t h = static_cast<std::uint32_t>(k.v[0]);
        h = h * 0x9E3779B97F4A7C15ULL ^ static_cast<std::uint32_t>(k.v[1]);
        h = h * 0x9E3779B97F4A7C15ULL ^ static_cast<std::uint32_t>(k.v[2]);
        return static_cast<std::size_t>(h ^ (h >> 29));
    }
};
/// The face of tet `c` opposite its corner k.
inline TriKey face_opposite(const std::array<int, 4>& c, int k) {
    return TriKey(c[static_cast<std::size_t>((k + 1) % 4)],
                  c[static_cast<std::size_t>((k + 2) % 4)],
                  c[static_cast<std::size_t>((k + 3) % 4)]);
}

/// For tests only: faults to make in TetGen's region runs (run_by_region), by the run's place in
/// the order the runs start (the largest region first); -1: none. The run's process aborts, or
/// sleeps past any time limit.
struct EngineFaults {
    int abort_region_run = -1;
    int hang_region_run = -1;
};
EngineFaults& engine_faults_for_tests();

/// Writes an engine result (flat arrays; `neighbours` and `spacing` may be null) to the
/// engine process's data file. \throws std::runtime_error when the file cannot be written.
void write_engine_result(std::FILE* out,
                         const double* xyz,
                         std::uint64_t points,
                         const int* tets,
                         std::uint64_t n_tets,
                         const int* neighbours,
                         const double* spacing);

/// Reads what write_engine_result wrote. \throws AlgorithmFailure when it is truncated.
EngineResult read_engine_result(const std::string& data);

/// Target spacing at each of `points` points (`xyz`, 3 per point) of a tet mesh (`tets`, 4 per
/// tet): the PLC's point spacing for its points, capped by its volume spacing everywhere, then
/// h(v) = min over neighbours u of h(u) + gradation * |uv| (multi-source Dijkstra over the tet
/// edges). 0 where nothing reaches.
std::vector<double> graded_spacing(const double* xyz,
                                   std::size_t points,
                                   const int* tets,
                                   std::size_t n_tets,
                                   const PlcInput& plc,
                                   double gradation);

}  // namespace geomesh::detail
