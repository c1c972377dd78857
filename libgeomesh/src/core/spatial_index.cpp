#include "geomesh/core/spatial_index.h"

#include <algorithm>
#include <cmath>

#include "geomesh/core/error.h"
#include "geomesh/core/model.h"

namespace geomesh {

void Box3::extend(const Vec3& p) {
    for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], p[i]);
        hi[i] = std::max(hi[i], p[i]);
    }
}

void Box3::extend(const Box3& b) {
    if (!b.empty()) {
        extend(b.lo);
        extend(b.hi);
    }
}

void Box3::inflate(double d) {
    for (int i = 0; i < 3; ++i) {
        lo[i] -= d;
        hi[i] += d;
    }
}

bool Box3::overlaps(const Box3& b) const {
    for (int i = 0; i < 3; ++i) {
        if (lo[i] > b.hi[i] || b.lo[i] > hi[i]) {
            return false;
        }
    }
    return true;
}

double Box3::diagonal() const { return empty() ? 0.0 : (hi - lo).norm(); }

namespace {
// Items spanning more cells than this are kept in one list that every query scans.
constexpr std::int64_t kMaxCellsPerItem = 512;
constexpr std::uint64_t kOversized = ~std::uint64_t(0);
}  // namespace

BoxIndex::BoxIndex(double cell) : cell_(cell) {
    if (!(cell > 0.0) || !std::isfinite(cell)) {
        throw InvalidInput("spatial index cell size must be positive and finite");
    }
}

BoxIndex::CellKey BoxIndex::key(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const auto u = static_cast<std::uint64_t>(i & 0x1fffff);
    const auto v = static_cast<std::uint64_t>(j & 0x1fffff);
    const auto w = static_cast<std::uint64_t>(k & 0x1fffff);
    return (u << 42) | (v << 21) | w;
}

std::array<std::int64_t, 6> BoxIndex::range(const Box3& box) const {
    std::array<std::int64_t, 6> r{};
    for (int d = 0; d < 3; ++d) {
        r[static_cast<std::size_t>(d)] = static_cast<std::int64_t>(std::floor(box.lo[d] / cell_));
        r[static_cast<std::size_t>(d + 3)] =
            static_cast<std::int64_t>(std::floor(box.hi[d] / cell_));
    }
    return r;
}

void BoxIndex::insert(std::uint64_t id, const Box3& box) {
    if (items_.count(id)) {
        remove(id);
    }
    items_.emplace(id, box);
    const auto r = range(box);
    const std::int64_t n = (r[3] - r[0] + 1) * (r[4] - r[1] + 1) * (r[5] - r[2] + 1);
    if (n > kMaxCellsPerItem || n <= 0) {
        cells_[kOversized].push_back(id);
        return;
    }
    for (std::int64_t i = r[0]; i <= r[3]; ++i) {
        for (std::int64_t j = r[1]; j <= r[4]; ++j) {
            for (std::int64_t k = r[2]; k <= r[5]; ++k) {
                cells_[key(i, j, k)].push_back(id);
            }
        }
    }
}

void BoxIndex::remove(std::uint64_t id) {
    auto it = items_.find(id);
    if (it == items_.end()) {
        return;
    }
    auto drop = [&](CellKey k) {
        auto c = cells_.find(k);
        if (c != cells_.end()) {
            auto& v = c->second;
            v.erase(std::remove(v.begin(), v.end(), id), v.end());
            if (v.empty()) {
                cells_.erase(c);
            }
        }
    };
    const auto r = range(it->second);
    const std::int64_t n = (r[3] - r[0] + 1) * (r[4] - r[1] + 1) * (r[5] - r[2] + 1);
    if (n > kMaxCellsPerItem || n <= 0) {
        drop(kOversized);
    } else {
        for (std::int64_t i = r[0]; i <= r[3]; ++i) {
            for (std::int64_t j = r[1]; j <= r[4]; ++j) {
                for (std::int64_t k = r[2]; k <= r[5]; ++k) {
                    drop(key(i, j, k));
                }
            }
        }
    }
    items_.erase(it);
}

void BoxIndex::update(std::uint64_t id, const Box3& box) { insert(id, box); }

std::vector<std::uint64_t> BoxIndex::query(const Box3& box) const {
    std::vector<std::uint64_t> out;
    auto scan = [&](CellKey k) {
        auto c = cells_.find(k);
        if (c == cells_.end()) {
            return;
        }
        for (std::uint64_t id : c->second) {
            if (items_.at(id).overlaps(box)) {
                out.push_back(id);
            }
        }
    };
    scan(kOversized);
    const auto r = range(box);
    const std::int64_t n = (r[3] - r[0] + 1) * (r[4] - r[1] + 1) * (r[5] - r[2] + 1);
    if (n > static_cast<std::int64_t>(cells_.size()) * 4 || n <= 0) {
        // A query box larger than the occupied grid: scan the items instead.
        out.clear();
        for (const auto& [id, b] : items_) {
            if (b.overlaps(box)) {
                out.push_back(id);
            }
        }
    } else {
        for (std::int64_t i = r[0]; i <= r[3]; ++i) {
            for (std::int64_t j = r[1]; j <= r[4]; ++j) {
                for (std::int64_t k = r[2]; k <= r[5]; ++k) {
                    scan(key(i, j, k));
                }
            }
        }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

Box3 face_box(const TriMesh& mesh, FaceHandle f) {
    Box3 b;
    for (auto v : mesh.fv_range(f)) {
        b.extend(mesh.point(v));
    }
    return b;
}

Box3 edge_box(const TriMesh& mesh, EdgeHandle e) {
    Box3 b;
    auto h = mesh.halfedge_handle(e, 0);
    b.extend(mesh.point(mesh.from_vertex_handle(h)));
    b.extend(mesh.point(mesh.to_vertex_handle(h)));
    return b;
}

BoxIndex face_index(const Model& model) {
    double total = 0.0;
    std::size_t n = 0;
    for (const Surface& s : model.surfaces) {
        for (auto f : s.mesh.faces()) {
            total += face_box(s.mesh, f).diagonal();
            ++n;
        }
    }
    const double cell = n && total > 0.0 ? 2.0 * total / static_cast<double>(n) : 1.0;
    BoxIndex index(cell);
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto f : s.mesh.faces()) {
            index.insert(face_key(static_cast<int>(si), f), face_box(s.mesh, f));
        }
    }
    return index;
}

}  // namespace geomesh
