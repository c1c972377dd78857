#pragma once
/// \file spatial_index.h
/// Dynamic spatial search over boxes (the paper's ADTs T_p, T_e, T_t): items are inserted, moved
/// and removed while a mesh changes, and queried by box overlap. A uniform hash grid whose cell
/// is chosen from the typical item size; results come back sorted, so algorithms stay
/// deterministic.

#include <array>
#include <limits>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh {

/// Axis-aligned box.
struct Box3 {
    Vec3 lo{std::numeric_limits<double>::max()}, hi{std::numeric_limits<double>::lowest()};
    void extend(const Vec3& p);
    void extend(const Box3& b);
    void inflate(double d);
    bool overlaps(const Box3& b) const;
    bool empty() const { return lo[0] > hi[0]; }
    double diagonal() const;
};

class BoxIndex {
public:
    /// \param cell grid cell edge [model units], > 0.
    explicit BoxIndex(double cell);

    void insert(std::uint64_t id, const Box3& box);
    void remove(std::uint64_t id);
    void update(std::uint64_t id, const Box3& box);
    bool contains(std::uint64_t id) const { return items_.count(id) != 0; }
    std::size_t size() const { return items_.size(); }

    /// Ids whose box overlaps `box`, sorted ascending, each once.
    std::vector<std::uint64_t> query(const Box3& box) const;

private:
    using CellKey = std::uint64_t;
    CellKey key(std::int64_t i, std::int64_t j, std::int64_t k) const;
    std::array<std::int64_t, 6> range(const Box3& box) const;

    double cell_;
    std::unordered_map<std::uint64_t, Box3> items_;
    std::unordered_map<CellKey, std::vector<std::uint64_t>> cells_;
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
