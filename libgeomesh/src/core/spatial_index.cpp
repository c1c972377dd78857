#include "geomesh/core/spatial_index.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/model.h"

namespace geomesh {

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

bool Box3::contains(const Box3& b) const {
    for (int i = 0; i < 3; ++i) {
        if (b.lo[i] < lo[i] || b.hi[i] > hi[i]) {
            return false;
        }
    }
    return true;
}

bool BoxIndex::contains_box(std::uint64_t id, const Box3& box) const {
    const Item* it = items_.find(id);
    return it != nullptr && it->box.contains(box);
}

double Box3::diagonal() const { return empty() ? 0.0 : (hi - lo).norm(); }

BoxIndex::BoxIndex(double cell) : cell_(cell) {
    if (!(cell > 0.0) || !std::isfinite(cell)) {
        throw InvalidInput("spatial index cell size must be positive and finite");
    }
}

int BoxIndex::level_of(const Box3& box) const {
    const double extent =
        std::max({box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]});
    int level = 0;
    double c = cell_;
    while (c < extent && level < kLevels - 1) {
        c *= 2.0;
        ++level;
    }
    return level;
}

BoxIndex::CellKey BoxIndex::key(int level, std::int64_t i, std::int64_t j, std::int64_t k) const {
    const auto u = static_cast<std::uint64_t>(i & 0xfffff);
    const auto v = static_cast<std::uint64_t>(j & 0xfffff);
    const auto w = static_cast<std::uint64_t>(k & 0xfffff);
    return (static_cast<std::uint64_t>(level) << 60) | (u << 40) | (v << 20) | w;
}

std::array<std::int64_t, 6> BoxIndex::range(const Box3& box, int level) const {
    const double c = std::ldexp(cell_, level);
    std::array<std::int64_t, 6> r{};
    for (int d = 0; d < 3; ++d) {
        r[static_cast<std::size_t>(d)] = static_cast<std::int64_t>(std::floor(box.lo[d] / c));
        r[static_cast<std::size_t>(d + 3)] = static_cast<std::int64_t>(std::floor(box.hi[d] / c));
    }
    return r;
}

template <class F>
void BoxIndex::for_cells(const Box3& box, int level, F f) const {
    const auto r = range(box, level);
    for (std::int64_t i = r[0]; i <= r[3]; ++i) {
        for (std::int64_t j = r[1]; j <= r[4]; ++j) {
            for (std::int64_t k = r[2]; k <= r[5]; ++k) {
                f(key(level, i, j, k));
            }
        }
    }
}

void BoxIndex::insert(std::uint64_t id, const Box3& box) {
    if (items_.contains(id)) {
        remove(id);
    }
    const int level = level_of(box);
    items_[id] = Item{box, level};
    ++level_count_[static_cast<std::size_t>(level)];
    level_items_[static_cast<std::size_t>(level)].push_back(id);
    // The cell is at least the box: it touches at most 2 cells per axis.
    for_cells(box, level, [&](CellKey k) { cells_[k].push_back(Entry{id, box}); });
}

void BoxIndex::remove(std::uint64_t id) {
    const Item* it = items_.find(id);
    if (it == nullptr) {
        return;
    }
    const Item item = *it;
    for_cells(item.box, item.level, [&](CellKey k) {
        if (std::vector<Entry>* c = cells_.find(k)) {
            auto& v = *c;
            for (std::size_t i = 0; i < v.size(); ++i) {
                if (v[i].id == id) {
                    v[i] = v.back();
                    v.pop_back();
                    break;
                }
            }
            if (v.empty()) {
                cells_.erase(k);
            }
        }
    });
    const auto lv = static_cast<std::size_t>(item.level);
    --level_count_[lv];
    items_.erase(id);
    // Prune the level's list when removed ids dominate it.
    if (level_items_[lv].size() > 2 * level_count_[lv] + 64) {
        auto& list = level_items_[lv];
        std::sort(list.begin(), list.end());
        list.erase(std::unique(list.begin(), list.end()), list.end());
        list.erase(std::remove_if(list.begin(), list.end(),
                                  [&](std::uint64_t x) {
                                      const Item* f = items_.find(x);
                                      return f == nullptr || f->level != static_cast<int>(lv);
                                  }),
                   list.end());
    }
}

void BoxIndex::update(std::uint64_t id, const Box3& box) { insert(id, box); }

template <class F>
void BoxIndex::for_overlaps(const Box3& box, F f) const {
    for (int level = 0; level < kLevels; ++level) {
        if (level_count_[static_cast<std::size_t>(level)] == 0) {
            continue;
        }
        const auto r = range(box, level);
        const std::int64_t n = (r[3] - r[0] + 1) * (r[4] - r[1] + 1) * (r[5] - r[2] + 1);
        if (n > static_cast<std::int64_t>(level_count_[static_cast<std::size_t>(level)]) * 8 ||
            n <= 0) {
            // The query spans more cells than the level has items: scan its items instead.
            for (std::uint64_t id : level_items_[static_cast<std::size_t>(level)]) {
                const Item* it = items_.find(id);
                if (it != nullptr && it->level == level && it->box.overlaps(box)) {
                    f(id, it->box);
                }
            }
            continue;
        }
        // An item lies in every cell its box touches: it is reported from one of them only,
        // the cell holding the low corner of its overlap with the query.
        const double c = std::ldexp(cell_, level);
        for_cells(box, level, [&](CellKey k) {
            const std::vector<Entry>* cell = cells_.find(k);
            if (cell == nullptr) {
                return;
            }
            for (const Entry& e : *cell) {
                if (!e.box.overlaps(box)) continue;
                const auto corner = [&](int d) {
                    return static_cast<std::int64_t>(
                        std::floor(std::max(e.box.lo[d], box.lo[d]) / c));
                };
                if (key(level, corner(0), corner(1), corner(2)) == k) f(e.id, e.box);
            }
        });
    }
}

std::vector<std::uint64_t> BoxIndex::query(const Box3& box) const {
    std::vector<std::uint64_t> out;
    for_overlaps(box, [&](std::uint64_t id, const Box3&) { out.push_back(id); });
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

void BoxIndex::query(const Box3& box, std::vector<std::pair<std::uint64_t, Box3>>& out) const {
    out.clear();
    for_overlaps(box, [&](std::uint64_t id, const Box3& b) { out.emplace_back(id, b); });
    std::sort(out.begin(), out.end(),
              [](const auto& x, const auto& y) { return x.first < y.first; });
    out.erase(std::unique(out.begin(), out.end(),
                          [](const auto& x, const auto& y) { return x.first == y.first; }),
              out.end());
}

BoxTree::BoxTree(const std::vector<Box3>& boxes) {
    if (boxes.empty()) return;
    if (boxes.size() >= std::numeric_limits<std::uint32_t>::max() / 2) {
        throw InvalidInput("too many items for a search tree");
    }
    items_.resize(boxes.size());
    for (std::size_t i = 0; i < boxes.size(); ++i) items_[i] = static_cast<std::uint32_t>(i);
    nodes_.reserve(boxes.size() / 2 + 1);  // at most that: leaves hold more than 4 items
    nodes_.emplace_back();
    build(0, 0, static_cast<std::uint32_t>(items_.size()), boxes, 0);
}

void BoxTree::build(std::uint32_t node,
                    std::uint32_t begin,
                    std::uint32_t end,
                    const std::vector<Box3>& boxes,
                    int depth) {
    Box3 all, centres;
    for (std::uint32_t i = begin; i < end; ++i) {
        const Box3& b = boxes[items_[i]];
        all.extend(b);
        centres.extend((b.lo + b.hi) * 0.5);
    }
    nodes_[node].box = all;
    nodes_[node].begin = begin;
    nodes_[node].end = end;
    // Median splits halve the items: the depth stays below 32 and the visit stack within 64.
    if (end - begin <= 8 || depth >= 30) return;
    int axis = 0;
    for (int d = 1; d < 3; ++d) {
        if (centres.hi[d] - centres.lo[d] > centres.hi[axis] - centres.lo[axis]) axis = d;
    }
    const std::uint32_t mid = begin + (end - begin) / 2;
    // NaN (which the readers refuse) as +inf: the order stays strict and weak whatever comes.
    auto centre = [&](std::uint32_t i) {
        const double c = boxes[i].lo[axis] + boxes[i].hi[axis];
        return c == c ? c : std::numeric_limits<double>::infinity();
    };
    std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                     [&](std::uint32_t a, std::uint32_t b) {
                         const double ca = centre(a), cb = centre(b);
                         return ca < cb || (ca == cb && a < b);
                     });
    const auto left = static_cast<std::uint32_t>(nodes_.size());
    nodes_[node].left = left;
    nodes_.emplace_back();
    nodes_.emplace_back();
    build(left, begin, mid, boxes, depth + 1);
    build(left + 1, mid, end, boxes, depth + 1);
}

Box3 closest_point_box(const std::array<Vec3, 3>& t) {
    Box3 b;
    for (const Vec3& q : t) b.extend(q);
    // A computed closest point lies within a few units in the last place of its coordinates
    // of the exact one, which lies in the box.
    double size = 1.0;
    for (int d = 0; d < 3; ++d) size = std::max({size, std::abs(b.lo[d]), std::abs(b.hi[d])});
    b.inflate(1e-9 * size);
    return b;
}

TriangleGrid::TriangleGrid(std::vector<std::array<Vec3, 3>> triangles)
    : tris_(std::move(triangles)) {
    if (tris_.empty()) return;
    Box3 all;
    double total = 0.0;
    for (const auto& t : tris_) {
        for (const Vec3& q : t) all.extend(q);
        total += (t[1] - t[0]).norm() + (t[2] - t[1]).norm() + (t[0] - t[2]).norm();
    }
    origin_ = all.lo;
    const double extent =
        std::max({all.hi[0] - all.lo[0], all.hi[1] - all.lo[1], all.hi[2] - all.lo[2]});
    // The mean edge, and at most 2^20 cells along an axis (keys of 21 bits).
    cell_ = std::max(
        {total / (3.0 * static_cast<double>(tris_.size())), extent * std::ldexp(1.0, -20), 1e-12});
    for (int d = 0; d < 3; ++d) {
        dims_[static_cast<std::size_t>(d)] =
            static_cast<std::int64_t>(std::floor((all.hi[d] - all.lo[d]) / cell_)) + 1;
    }
    std::vector<std::pair<std::uint64_t, std::uint32_t>> entries;
    boxes_.resize(tris_.size());
    for (std::size_t t = 0; t < tris_.size(); ++t) {
        Box3 b;
        for (const Vec3& q : tris_[t]) b.extend(q);
        boxes_[t] = closest_point_box(tris_[t]);
        const auto lo = cell_of(b.lo), hi = cell_of(b.hi);
        const double n = static_cast<double>(hi[0] - lo[0] + 1) *
                         static_cast<double>(hi[1] - lo[1] + 1) *
                         static_cast<double>(hi[2] - lo[2] + 1);
        if (n > 512.0) {
            large_.push_back(static_cast<std::uint32_t>(t));
            continue;
        }
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
            for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
                for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
                    entries.emplace_back(key(i, j, k), static_cast<std::uint32_t>(t));
    }
    std::sort(entries.begin(), entries.end());
    ids_.reserve(entries.size());
    for (std::size_t a = 0; a < entries.size();) {
        std::size_t b = a;
        while (b < entries.size() && entries[b].first == entries[a].first) {
            ids_.push_back(entries[b].second);
            ++b;
        }
        cells_[entries[a].first] =
            std::make_pair(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
        a = b;
    }
}

std::array<std::int64_t, 3> TriangleGrid::cell_of(const Vec3& p) const {
    std::array<std::int64_t, 3> c{};
    for (int d = 0; d < 3; ++d) {
        const double x = std::floor((p[d] - origin_[d]) / cell_);
        const double top = static_cast<double>(dims_[static_cast<std::size_t>(d)] - 1);
        c[static_cast<std::size_t>(d)] = static_cast<std::int64_t>(std::clamp(x, 0.0, top));
    }
    return c;
}

void TriangleGrid::visit(const Vec3& p, double r, Hit& best) const {
    auto test = [&](std::uint32_t t) {
        if (box_distance2(boxes_[t], p) > best.distance2) return;  // farther than the nearest
        const auto& q = tris_[t];
        const Vec3 c = closest_on_triangle(p, q[0], q[1], q[2]).point;
        const double d2 = (c - p).sqrnorm();
        if (d2 < best.distance2 || (d2 == best.distance2 && t < best.triangle)) {
            best.distance2 = d2;
            best.point = c;
            best.triangle = t;
        }
    };
    for (std::uint32_t t : large_) test(t);
    Box3 box;
    box.extend(p);
    box.inflate(r);
    const auto lo = cell_of(box.lo), hi = cell_of(box.hi);
    const double n = static_cast<double>(hi[0] - lo[0] + 1) *
                     static_cast<double>(hi[1] - lo[1] + 1) *
                     static_cast<double>(hi[2] - lo[2] + 1);
    if (n > static_cast<double>(tris_.size())) {  // cheaper to look at every triangle
        for (std::size_t t = 0; t < tris_.size(); ++t) test(static_cast<std::uint32_t>(t));
        return;
    }
    for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
        for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
            for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
                const auto* it = cells_.find(key(i, j, k));
                if (it == nullptr) continue;
                for (std::uint32_t a = it->first; a < it->second; ++a) test(ids_[a]);
            }
        }
    }
}

TriangleGrid::Hit TriangleGrid::closest(const Vec3& p) const {
    Hit best;
    if (tris_.empty()) return best;
    // Most queries lie close to the triangles (a distance sampler's points are on a surface
    // that follows them): a small first box, which touches at most 2 cells per axis.
    double r = 0.05 * cell_;
    for (;;) {
        visit(p, r, best);
        if (best.distance2 <= r * r) return best;
        // The nearest triangle found lies farther than the box searched: a closer one, if any,
        // lies within that distance, so one more search within it is exact.
        if (std::isfinite(best.distance2)) {
            visit(p, std::sqrt(best.distance2), best);
            return best;
        }
        r *= 4.0;
    }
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
