#pragma once
/// \file spatial_index.h
/// Dynamic spatial search over boxes (the paper's ADTs T_p, T_e, T_t): items are inserted, moved
/// and removed while a mesh changes, and queried by box overlap. A hierarchy of uniform hash
/// grids whose cells double from level to level: each item lives at the level whose cell is at
/// least its size, in the at most 8 cells its box touches, so meshes whose triangles range from
/// centimetres to kilometres (real data) stay fast. Results come back sorted, so algorithms stay
/// deterministic.

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "geomesh/core/id_map.h"
#include "geomesh/core/mesh.h"

namespace geomesh {

/// Axis-aligned box.
struct Box3 {
    Vec3 lo{std::numeric_limits<double>::max()}, hi{std::numeric_limits<double>::lowest()};
    void extend(const Vec3& p) {
        for (int i = 0; i < 3; ++i) {
            lo[i] = p[i] < lo[i] ? p[i] : lo[i];
            hi[i] = p[i] > hi[i] ? p[i] : hi[i];
        }
    }
    void extend(const Box3& b);
    void inflate(double d);
    bool overlaps(const Box3& b) const {
        return !(lo[0] > b.hi[0] || b.lo[0] > hi[0] || lo[1] > b.hi[1] || b.lo[1] > hi[1] ||
                 lo[2] > b.hi[2] || b.lo[2] > hi[2]);
    }
    bool contains(const Box3& b) const;
    bool contains(const Vec3& p) const {
        return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] &&
               p[2] <= hi[2];
    }
    bool empty() const { return lo[0] > hi[0]; }
    double diagonal() const;
};

/// Squared distance from p to box b (0 inside it).
inline double box_distance2(const Box3& b, const Vec3& p) {
    double d2 = 0.0;
    for (int d = 0; d < 3; ++d) {
        const double g = p[d] < b.lo[d] ? b.lo[d] - p[d] : (p[d] > b.hi[d] ? p[d] - b.hi[d] : 0.0);
        d2 += g * g;
    }
    return d2;
}

/// Triangle t's box grown by 1e-9 of the magnitude of its coordinates: a millionfold margin over
/// how far a closest point computed by closest_on_triangle() (geometry.h) may stray from the
/// triangle by rounding. So when box_distance2() of this box to p exceeds some d2, the squared
/// distance that computation gives exceeds it too, and the triangle need not be looked at. (On a
/// triangle so nearly degenerate that the computation's barycentric coordinates come out of
/// [0, 1], its point may lie outside the box: its distance is then none to the triangle, whose
/// own distance exceeds the box's, and skipping it is right.)
Box3 closest_point_box(const std::array<Vec3, 3>& t);

class BoxIndex {
public:
    /// \param cell edge of the finest grid cell [model units], > 0; a typical small item size.
    explicit BoxIndex(double cell);

    void insert(std::uint64_t id, const Box3& box);
    void remove(std::uint64_t id);
    void update(std::uint64_t id, const Box3& box);
    bool contains(std::uint64_t id) const { return items_.contains(id); }
    /// True when `id` is stored with a box that contains `box`.
    bool contains_box(std::uint64_t id, const Box3& box) const;
    std::size_t size() const { return items_.size(); }

    /// Ids whose box overlaps `box`, sorted ascending, each once.
    std::vector<std::uint64_t> query(const Box3& box) const;
    /// The same with the stored boxes: `out` is cleared and filled, sorted by id.
    void query(const Box3& box, std::vector<std::pair<std::uint64_t, Box3>>& out) const;

private:
    using CellKey = std::uint64_t;
    struct Entry {
        std::uint64_t id;
        Box3 box;
    };
    struct Item {
        Box3 box;
        int level;
    };
    static constexpr int kLevels = 40;
    int level_of(const Box3& box) const;
    CellKey key(int level, std::int64_t i, std::int64_t j, std::int64_t k) const;
    std::array<std::int64_t, 6> range(const Box3& box, int level) const;
    template <class F>
    void for_cells(const Box3& box, int level, F f) const;
    // Calls f(id, stored box) for every item overlapping `box` (an item may come more than once).
    template <class F>
    void for_overlaps(const Box3& box, F f) const;

    double cell_;
    IdMap<Item> items_;
    IdMap<std::vector<Entry>> cells_;
    std::array<std::size_t, kLevels> level_count_{};
    std::array<std::vector<std::uint64_t>, kLevels> level_items_;  // lazily pruned of removed ids
};

/// Static bounding-box hierarchy over a fixed set of items (points are boxes of no extent), for
/// searches that only read: built once by median splits along the widest spread of the boxes'
/// centres, with leaves of at most 8 items. A search descends only into nodes whose box overlaps
/// the query, so it costs no hash lookups and no empty cells (a surface's samples fill a thin
/// sheet of any 3D grid). The same boxes give the same tree and the same visiting order.
class BoxTree {
public:
    BoxTree() = default;
    explicit BoxTree(const std::vector<Box3>& boxes);

    /// Calls f(i) for the items of every leaf whose box overlaps `box` (a superset of the items
    /// overlapping it: f tests its own), until f returns true; then returns true.
    template <class F>
    bool visit(const Box3& box, F f) const {
        return visit_slots(box, [&](std::uint32_t slot) { return f(items_[slot]); });
    }
    /// The same with the items' slots in order() (leaves hold consecutive slots: data stored
    /// in that order is read in sequence).
    template <class F>
    bool visit_slots(const Box3& box, F f) const {
        if (nodes_.empty()) return false;
        std::uint32_t stack[64];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& n = nodes_[stack[--top]];
            if (!n.box.overlaps(box)) continue;
            if (n.left == 0) {
                for (std::uint32_t i = n.begin; i < n.end; ++i) {
                    if (f(i)) return true;
                }
                continue;
            }
            stack[top++] = n.left + 1;
            stack[top++] = n.left;
        }
        return false;
    }
    /// The item in each slot.
    const std::vector<std::uint32_t>& order() const { return items_; }
    std::size_t size() const { return items_.size(); }

private:
    struct Node {
        Box3 box;
        std::uint32_t begin = 0, end = 0;
        std::uint32_t left = 0;  // children left and left + 1; 0 = a leaf
    };
    void build(std::uint32_t node,
               std::uint32_t begin,
               std::uint32_t end,
               const std::vector<Box3>& boxes,
               int depth);

    std::vector<Node> nodes_;
    std::vector<std::uint32_t> items_;
};

/// Static nearest-triangle search for many queries against one fixed set of triangles (the
/// distance samplers): a uniform grid of cells of the mean edge length, each triangle in the
/// cells its box touches (very large ones in a list every query visits). A query looks in the
/// cells within a twentieth of a cell of the point, then, when the nearest triangle found there is
/// farther, within that distance, which makes the answer exact (the nearest triangle's closest
/// point lies in that box, so the triangle touches one of its cells).
class TriangleGrid {
public:
    explicit TriangleGrid(std::vector<std::array<Vec3, 3>> triangles);

    struct Hit {
        double distance2 = std::numeric_limits<double>::infinity();  ///< squared distance
        Vec3 point{0.0, 0.0, 0.0};                                   ///< closest point
        std::uint32_t triangle = 0;                                  ///< its index
    };
    /// The closest point of the triangles to p (distance2 infinite when there are none).
    Hit closest(const Vec3& p) const;
    std::size_t size() const { return tris_.size(); }
    const std::array<Vec3, 3>& triangle(std::uint32_t i) const { return tris_[i]; }

private:
    std::array<std::int64_t, 3> cell_of(const Vec3& p) const;
    static std::uint64_t key(std::int64_t i, std::int64_t j, std::int64_t k) {
        return (static_cast<std::uint64_t>(i) << 42) | (static_cast<std::uint64_t>(j) << 21) |
               static_cast<std::uint64_t>(k);
    }
    void visit(const Vec3& p, double r, Hit& best) const;

    std::vector<std::array<Vec3, 3>> tris_;
    // Each triangle's closest_point_box(): a triangle whose box is farther than the nearest
    // found is not looked at.
    std::vector<Box3> boxes_;
    std::vector<std::uint32_t> large_;
    IdMap<std::pair<std::uint32_t, std::uint32_t>> cells_;
    std::vector<std::uint32_t> ids_;  // cells_ ranges index this
    Vec3 origin_{0.0, 0.0, 0.0};
    std::array<std::int64_t, 3> dims_{0, 0, 0};
    double cell_ = 1.0;
};

/// Box of face `f` of `mesh`.
Box3 face_box(const TriMesh& mesh, FaceHandle f);
/// Box of edge `e` of `mesh`.
Box3 edge_box(const TriMesh& mesh, EdgeHandle e);

/// Index of every face of every surface of the model, ids = (surface << 32 | face index).
class Model;
BoxIndex face_index(const Model& model);
inline std::uint64_t face_key(int surface, FaceHandle f) {
    return (static_cast<std::uint64_t>(surface) << 32) | static_cast<std::uint32_t>(f.idx());
}

}  // namespace geomesh
