#pragma once
// Internal to extraction: the classified cube (one class per cell, 0 = outside the model) and
// the phases that work on it (cleanup, stair case, smoothing). Classes are one byte per cell
// when there are at most 255, else two.

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "geomesh/extract.h"

namespace geomesh::extract_detail {

using Index3 = std::array<std::int64_t, 3>;

template <class C>
struct Classes {
    Index3 n{0, 0, 0};
    std::vector<C> c;  ///< c[i + nu * (j + nv * k)]

    std::size_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return static_cast<std::size_t>(i + n[0] * (j + n[1] * k));
    }
    Index3 cell(std::size_t idx) const {
        const auto u = static_cast<std::size_t>(n[0]), v = static_cast<std::size_t>(n[1]);
        return {static_cast<std::int64_t>(idx % u), static_cast<std::int64_t>(idx / u % v),
                static_cast<std::int64_t>(idx / (u * v))};
    }
    bool inside(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return i >= 0 && j >= 0 && k >= 0 && i < n[0] && j < n[1] && k < n[2];
    }
    /// The class of cell (i, j, k); 0 beyond the cube.
    C at(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return inside(i, j, k) ? c[index(i, j, k)] : C(0);
    }
    /// Calls f(neighbour index) for the face-neighbours of cell `idx` inside the cube.
    template <class F>
    void for_face_neighbours(std::size_t idx, F&& f) const {
        const Index3 q = cell(idx);
        const auto du = std::size_t(1), dv = static_cast<std::size_t>(n[0]),
                   dw = static_cast<std::size_t>(n[0] * n[1]);
        if (q[0] > 0) f(idx - du);
        if (q[0] + 1 < n[0]) f(idx + du);
        if (q[1] > 0) f(idx - dv);
        if (q[1] + 1 < n[1]) f(idx + dv);
        if (q[2] > 0) f(idx - dw);
        if (q[2] + 1 < n[2]) f(idx + dw);
    }
};

/// Names a class for messages ("outside" for 0).
using ClassNameFn = std::function<std::string(int)>;
/// Describes a cell for messages: "cell (i, j, k) at (x, y, z)".
using CellNameFn = std::function<std::string(const Index3&)>;

/// The 8 cells around corner (i, j, k) (octant o = di + 2 dj + 4 dk holds cell
/// (i - 1 + di, j - 1 + dj, k - 1 + dk)) fall into face-connected groups of one class; group[o]
/// is the lowest octant of o's group.
struct CornerGroups {
    std::array<int, 8> group{};
    std::array<int, 8> cls{};
    int classes = 0;         ///< distinct classes around the corner
    int split_class = -1;    ///< the lowest non-zero class with two groups or more, else -1
    bool split_any = false;  ///< some class (the outside included) has two groups or more
};
template <class C>
CornerGroups corner_groups(const Classes<C>& g, std::int64_t i, std::int64_t j, std::int64_t k);

/// The cleanup rules of ExtractParams, in the paper's order (small pieces and thin pieces,
/// warts, edge and corner contacts). Appends what each did to rep.cleanup.
template <class C>
void cleanup(Classes<C>& g,
             const ExtractParams& params,
             ExtractReport& rep,
             const ClassNameFn& class_name,
             const CellNameFn& cell_name);

/// The face-connected pieces of each class (index: class, 0 = outside).
template <class C>
std::vector<std::uint64_t> count_pieces(const Classes<C>& g, std::size_t classes);

/// Geometry of the stair case: the cube's cell centres.
struct Frame {
    Vec3 origin;               ///< centre of cell (0, 0, 0)
    std::array<Vec3, 3> step;  ///< between cell centres along u, v, w
    double det = 0.0;          ///< step[0] . (step[1] x step[2])
};

/// The stair case of classes `g` into `model` (replaced): one surface per pair of classes that
/// touch, region `r` = class r, universe 0. `names[c]` names class c >= 1.
template <class C>
void build_staircase(const Classes<C>& g,
                     const Frame& frame,
                     const std::vector<std::string>& names,
                     const ExtractParams& params,
                     Model& model,
                     ExtractReport& rep);

/// Dip/azimuth smoothing (params.smooth_iterations > 0) of the stair case in `model`.
template <class C>
void smooth_staircase(const Classes<C>& g,
                      const Frame& frame,
                      const CubeHeader& cube,
                      const ExtractParams& params,
                      Model& model,
                      ExtractReport& rep);

}  // namespace geomesh::extract_detail
