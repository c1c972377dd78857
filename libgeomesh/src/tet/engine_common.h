#pragma once
// What the volume engines share (internal): the result's wire format from the engine process
// to gm-tet, and the graded target spacing over a tet mesh.

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "geomesh/tet.h"

namespace geomesh::detail {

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
