// The cleanup rules of extraction (paper sec. 2 and 6.1): small pieces, thin pieces, one-face
// warts, and regions that touch only along an edge or at a corner. Every rule takes its votes on
// the classes before it changes any, so the result does not depend on the order cells are met.
//
// Pieces (face-connected cells of one class) are found on runs: the cells of one row (along u)
// of one class are a run, and runs of one class that overlap in a neighbouring row (v or w) are
// one piece (union-find). A cube of layers has a few runs per row, so this costs little memory
// and time even for hundreds of millions of cells.

#include <algorithm>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <thread>
#include <unordered_map>

#include "classes.h"
#include "geomesh/core/error.h"

namespace geomesh::extract_detail {

namespace {

constexpr std::size_t kMaxExamples = 5;

// Runs of the rows of the cube and the pieces they make.
template <class C>
struct Pieces {
    const Classes<C>& g;
    std::vector<std::uint64_t>
        row_begin;                      // runs of row r = j + nv k: [row_begin[r], row_begin[r+1])
    std::vector<std::uint32_t> start;   // first i of each run
    std::vector<std::uint32_t> parent;  // union-find over runs; the root is the lowest run

    explicit Pieces(const Classes<C>& grid) : g(grid) {
        const std::int64_t nu = g.n[0];
        const std::size_t rows = static_cast<std::size_t>(g.n[1] * g.n[2]);
        row_begin.resize(rows + 1);
        for (std::size_t r = 0; r < rows; ++r) {
            row_begin[r] = start.size();
            const C* row = g.c.data() + r * static_cast<std::size_t>(nu);
            start.push_back(0);
            for (std::int64_t i = 1; i < nu; ++i) {
                if (row[i] != row[i - 1]) start.push_back(static_cast<std::uint32_t>(i));
            }
            if (start.size() >= std::numeric_limits<std::uint32_t>::max()) {
                throw InvalidInput("extract: the cube has too many runs of cells for cleanup");
            }
        }
        row_begin[rows] = start.size();
        parent.resize(start.size());
        for (std::size_t r = 0; r < parent.size(); ++r) parent[r] = static_cast<std::uint32_t>(r);
        for (std::int64_t k = 0; k < g.n[2]; ++k) {
            for (std::int64_t j = 0; j < g.n[1]; ++j) {
                const std::size_t r = static_cast<std::size_t>(j + g.n[1] * k);
                if (j > 0) join_rows(r, r - 1);
                if (k > 0) join_rows(r, r - static_cast<std::size_t>(g.n[1]));
            }
        }
        for (std::size_t r = 0; r < parent.size(); ++r)
            parent[r] = find(static_cast<std::uint32_t>(r));
    }
    std::uint32_t find(std::uint32_t r) {
        while (parent[r] != r) {
            parent[r] = parent[parent[r]];
            r = parent[r];
        }
        return r;
    }
    void unite(std::uint32_t a, std::uint32_t b) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (a < b) {
            parent[b] = a;
        } else {
            parent[a] = b;
        }
    }
    std::int64_t run_end(std::size_t run, std::size_t row) const {
        return run + 1 < row_begin[row + 1] ? start[run + 1] : g.n[0];
    }
    C run_class(std::size_t run, std::size_t row) const {
        return g.c[row * static_cast<std::size_t>(g.n[0]) + start[run]];
    }
    void join_rows(std::size_t r, std::size_t q) {
        std::size_t a = row_begin[r], b = row_begin[q];
        while (a < row_begin[r + 1] && b < row_begin[q + 1]) {
            const std::int64_t ea = run_end(a, r), eb = run_end(b, q);
            if (run_class(a, r) == run_class(b, q)) {
                unite(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
            }
            if (ea <= eb) ++a;
            if (eb <= ea) ++b;
        }
    }
    std::size_t row_of(std::size_t run) const {
        return static_cast<std::size_t>(std::upper_bound(row_begin.begin(), row_begin.end(), run) -
                                        row_begin.begin() - 1);
    }
};

template <class C>
C best_vote(const std::map<C, std::uint64_t>& votes, C fallback) {
    C best = fallback;
    std::uint64_t most = 0;
    for (const auto& [c, count] : votes) {
        if (count > most) {
            best = c;
            most = count;
        }
    }
    return best;
}

CleanupRule& rule(ExtractReport& rep, const std::string& name) {
    for (CleanupRule& r : rep.cleanup) {
        if (r.rule == name) return r;
    }
    rep.cleanup.push_back({name, 0, 0, {}});
    return rep.cleanup.back();
}

// One round of the piece rules; returns the cells changed.
template <class C>
std::uint64_t piece_round(Classes<C>& g,
                          const ExtractParams& p,
                          ExtractReport& rep,
                          const ClassNameFn& class_name,
                          const CellNameFn& cell_name) {
    Pieces<C> pc(g);
    const std::size_t runs = pc.start.size();
    const std::int64_t nu = g.n[0], nv = g.n[1], nw = g.n[2];
    std::vector<std::uint64_t> size(runs, 0);
    std::array<std::vector<std::uint32_t>, 3> longest;
    const std::array<bool, 3> thin_test = {p.min_thickness[0] > 1 && p.min_thickness[0] <= nu,
                                           p.min_thickness[1] > 1 && p.min_thickness[1] <= nv,
                                           p.min_thickness[2] > 1 && p.min_thickness[2] <= nw};
    for (int d = 0; d < 3; ++d) {
        if (thin_test[static_cast<std::size_t>(d)])
            longest[static_cast<std::size_t>(d)].assign(runs, 0);
    }
    for (std::size_t row = 0; row + 1 < pc.row_begin.size(); ++row) {
        for (std::size_t r = pc.row_begin[row]; r < pc.row_begin[row + 1]; ++r) {
            const auto len = static_cast<std::uint32_t>(pc.run_end(r, row) - pc.start[r]);
            size[pc.parent[r]] += len;
            if (thin_test[0]) longest[0][pc.parent[r]] = std::max(longest[0][pc.parent[r]], len);
        }
    }
    // Runs along v and w: the piece of each cell against the piece of the cell before it.
    auto runs_along = [&](int d) {
        // cur[i (+ nu j for w)]: the piece of the previous cell in direction d and the run so far
        const std::size_t width = static_cast<std::size_t>(d == 1 ? nu : nu * nv);
        std::vector<std::uint32_t> cur_piece(width, std::numeric_limits<std::uint32_t>::max());
        std::vector<std::uint32_t> cur_len(width, 0);
        auto close = [&](std::size_t x) {
            const std::uint32_t q = cur_piece[x];
            if (q != std::numeric_limits<std::uint32_t>::max()) {
                longest[static_cast<std::size_t>(d)][q] =
                    std::max(longest[static_cast<std::size_t>(d)][q], cur_len[x]);
            }
        };
        for (std::int64_t k = 0; k < nw; ++k) {
            for (std::int64_t j = 0; j < nv; ++j) {
                const std::size_t row = static_cast<std::size_t>(j + nv * k);
                if (d == 1 && j == 0) {
                    for (std::size_t x = 0; x < width; ++x) {
                        close(x);
                        cur_piece[x] = std::numeric_limits<std::uint32_t>::max();
                    }
                }
                for (std::size_t r = pc.row_begin[row]; r < pc.row_begin[row + 1]; ++r) {
                    const std::uint32_t q = pc.parent[r];
                    for (std::int64_t i = pc.start[r]; i < pc.run_end(r, row); ++i) {
                        const std::size_t x = static_cast<std::size_t>(d == 1 ? i : i + nu * j);
                        if (cur_piece[x] == q) {
                            ++cur_len[x];
                        } else {
                            close(x);
                            cur_piece[x] = q;
                            cur_len[x] = 1;
                        }
                    }
                }
            }
        }
        for (std::size_t x = 0; x < width; ++x) close(x);
    };
    if (thin_test[1]) runs_along(1);
    if (thin_test[2]) runs_along(2);

    // Pieces to give away: too small, or thin in a direction (unless they span the cube there).
    std::vector<std::uint8_t> why(runs, 0);  // 1 small, 2 + d thin along d
    bool any = false;
    for (std::size_t r = 0; r < runs; ++r) {
        if (pc.parent[r] != r) continue;
        if (p.min_cells > 1 && size[r] < static_cast<std::uint64_t>(p.min_cells)) {
            why[r] = 1;
        } else {
            for (int d = 0; d < 3; ++d) {
                const auto du = static_cast<std::size_t>(d);
                if (thin_test[du] &&
                    longest[du][r] < static_cast<std::uint64_t>(p.min_thickness[du]) &&
                    longest[du][r] < static_cast<std::uint64_t>(g.n[du])) {
                    why[r] = static_cast<std::uint8_t>(2 + d);
                    break;
                }
            }
        }
        any = any || why[r] != 0;
    }
    if (!any) return 0;
    // Votes: the classes each piece to give away shares faces with (faces of other classes
    // only: a face-neighbour of the same class is in the same piece).
    std::unordered_map<std::uint32_t, std::map<C, std::uint64_t>> votes;
    for (std::size_t row = 0; row + 1 < pc.row_begin.size(); ++row) {
        for (std::size_t r = pc.row_begin[row]; r < pc.row_begin[row + 1]; ++r) {
            const std::uint32_t q = pc.parent[r];
            if (why[q] == 0) continue;
            auto& v = votes[q];
            const std::size_t base = row * static_cast<std::size_t>(nu);
            for (std::int64_t i = pc.start[r]; i < pc.run_end(r, row); ++i) {
                const std::size_t idx = base + static_cast<std::size_t>(i);
                const C own = g.c[idx];
                g.for_face_neighbours(idx, [&](std::size_t d) {
                    if (g.c[d] != own) ++v[g.c[d]];
                });
            }
        }
    }
    std::map<std::uint32_t, C> to;  // in the order of the pieces' first cells
    for (const auto& [q, v] : votes) {
        if (!v.empty()) to[q] = best_vote(v, C(0));
    }
    std::uint64_t changed = 0;
    for (const auto& [q, target] : to) {
        const std::size_t row = pc.row_of(q);
        const std::size_t first = row * static_cast<std::size_t>(nu) + pc.start[q];
        CleanupRule& rr = rule(rep, why[q] == 1 ? "min_cells" : "min_thickness");
        ++rr.applied;
        rr.cells += size[q];
        if (rr.examples.size() < kMaxExamples) {
            const char axis[] = {'u', 'v', 'w'};
            rr.examples.push_back(std::to_string(size[q]) + " cells of " + class_name(g.c[first]) +
                                  (why[q] == 1 ? std::string()
                                               : ", " + std::to_string(longest[why[q] - 2u][q]) +
                                                     " thick along " + axis[why[q] - 2u]) +
                                  ", from " + cell_name(g.cell(first)) + " -> " +
                                  class_name(target));
        }
        changed += size[q];
    }
    for (std::size_t row = 0; row + 1 < pc.row_begin.size(); ++row) {
        for (std::size_t r = pc.row_begin[row]; r < pc.row_begin[row + 1]; ++r) {
            auto it = to.find(pc.parent[r]);
            if (it == to.end()) continue;
            const std::size_t base = row * static_cast<std::size_t>(nu);
            std::fill(g.c.begin() + static_cast<std::ptrdiff_t>(base + pc.start[r]),
                      g.c.begin() + static_cast<std::ptrdiff_t>(base) + pc.run_end(r, row),
                      it->second);
        }
    }
    return changed;
}

template <class C>
void remove_warts(Classes<C>& g,
                  ExtractReport& rep,
                  const ClassNameFn& class_name,
                  const CellNameFn& cell_name) {
    const std::int64_t nu = g.n[0];
    auto same_count = [&](std::size_t idx) {
        int n = 0;
        g.for_face_neighbours(idx, [&](std::size_t d) { n += g.c[d] == g.c[idx]; });
        return n;
    };
    const std::int64_t nv = g.n[1], nw = g.n[2];
    const std::size_t dv = static_cast<std::size_t>(nu), dw = static_cast<std::size_t>(nu * nv);
    // Two halves of the layers at once; each lists its warts in cell order.
    auto scan = [&](std::int64_t k0, std::int64_t k1, std::vector<std::pair<std::size_t, C>>& out) {
        for (std::int64_t k = k0; k < k1; ++k) {
            for (std::int64_t j = 0; j < nv; ++j) {
                const std::size_t base = g.index(0, j, k);
                const C* row = g.c.data() + base;
                for (std::int64_t i = 0; i < nu; ++i) {
                    // Inside a run both u-neighbours are of the class: not a wart.
                    if (i > 0 && i + 1 < nu && row[i - 1] == row[i] && row[i + 1] == row[i])
                        continue;
                    const std::size_t idx = base + static_cast<std::size_t>(i);
                    const C own = row[i];
                    int same = 0;
                    std::size_t mate = 0;
                    auto look = [&](bool inside, std::size_t d) {
                        if (inside && g.c[d] == own) {
                            ++same;
                            mate = d;
                        }
                    };
                    look(i > 0, idx - 1);
                    look(i + 1 < nu, idx + 1);
                    look(j > 0, idx - dv);
                    look(j + 1 < nv, idx + dv);
                    look(k > 0, idx - dw);
                    look(k + 1 < nw, idx + dw);
                    if (same != 1 || same_count(mate) < 2) continue;
                    std::map<C, std::uint64_t> v;
                    g.for_face_neighbours(idx, [&](std::size_t d) {
                        if (g.c[d] != own) ++v[g.c[d]];
                    });
                    if (!v.empty()) out.emplace_back(idx, best_vote(v, C(0)));
                }
            }
        }
    };
    std::vector<std::pair<std::size_t, C>> change, second;
    {
        std::thread other(scan, nw / 2, nw, std::ref(second));
        scan(0, nw / 2, change);
        other.join();
    }
    change.insert(change.end(), second.begin(), second.end());
    if (change.empty()) return;
    CleanupRule& rr = rule(rep, "warts");
    for (const auto& [idx, target] : change) {
        ++rr.applied;
        ++rr.cells;
        if (rr.examples.size() < kMaxExamples) {
            rr.examples.push_back("a cell of " + class_name(g.c[idx]) + " at " +
                                  cell_name(g.cell(idx)) + " -> " + class_name(target));
        }
    }
    for (const auto& [idx, target] : change) g.c[idx] = target;
}

}  // namespace

template <class C>
CornerGroups corner_groups(const Classes<C>& g, std::int64_t i, std::int64_t j, std::int64_t k) {
    CornerGroups cg;
    for (int o = 0; o < 8; ++o) {
        cg.cls[static_cast<std::size_t>(o)] =
            g.at(i - 1 + (o & 1), j - 1 + ((o >> 1) & 1), k - 1 + (o >> 2));
    }
    cg.group.fill(-1);
    std::array<int, 8> seen_cls{}, seen_groups{};  // the classes met, and their groups
    int seen = 0;
    for (int o = 0; o < 8; ++o) {
        if (cg.group[static_cast<std::size_t>(o)] >= 0) continue;
        const int c = cg.cls[static_cast<std::size_t>(o)];
        int s = 0;
        while (s < seen && seen_cls[static_cast<std::size_t>(s)] != c) ++s;
        if (s == seen) {
            seen_cls[static_cast<std::size_t>(seen++)] = c;
        }
        ++seen_groups[static_cast<std::size_t>(s)];
        cg.group[static_cast<std::size_t>(o)] = o;
        int stack[8], top = 0;
        stack[top++] = o;
        while (top > 0) {
            const int x = stack[--top];
            for (int bit : {1, 2, 4}) {
                const int y = x ^ bit;
                if (cg.group[static_cast<std::size_t>(y)] < 0 &&
                    cg.cls[static_cast<std::size_t>(y)] == c) {
                    cg.group[static_cast<std::size_t>(y)] = o;
                    stack[top++] = y;
                }
            }
        }
    }
    cg.classes = seen;
    for (int s = 0; s < seen; ++s) {
        if (seen_groups[static_cast<std::size_t>(s)] < 2) continue;
        cg.split_any = true;
        const int c = seen_cls[static_cast<std::size_t>(s)];
        if (c != 0 && (cg.split_class < 0 || c < cg.split_class)) cg.split_class = c;
    }
    return cg;
}

namespace {

// Edge and corner contacts: at a corner where a class has two groups or more, one cell of its
// smallest group joins the class it shares most faces with. Rounds until none is left (or
// max_rounds); only the corners of changed cells are looked at again.
template <class C>
void separate(Classes<C>& g,
              const ExtractParams& p,
              ExtractReport& rep,
              const ClassNameFn& class_name,
              const CellNameFn& cell_name) {
    const std::int64_t nu = g.n[0], nv = g.n[1], nw = g.n[2];
    const bool only_crowded = p.separate == Separation::duplicate;
    // First round: every corner whose 8 cells are not all of one class; two halves of the
    // corner planes at once, eight corners at a time where four rows of cells agree.
    auto scan = [&](std::int64_t k0, std::int64_t k1, std::vector<Index3>& out) {
        constexpr std::int64_t kw = 8 / static_cast<std::int64_t>(sizeof(C));
        for (std::int64_t k = k0; k < k1; ++k) {
            for (std::int64_t j = 0; j <= nv; ++j) {
                const bool edge_row = j == 0 || k == 0 || j == nv || k == nw;
                const C* r00 = edge_row ? nullptr : g.c.data() + g.index(0, j - 1, k - 1);
                const C* r01 = edge_row ? nullptr : g.c.data() + g.index(0, j, k - 1);
                const C* r10 = edge_row ? nullptr : g.c.data() + g.index(0, j - 1, k);
                const C* r11 = edge_row ? nullptr : g.c.data() + g.index(0, j, k);
                for (std::int64_t i = 0; i <= nu; ++i) {
                    if (!edge_row && i > 0 && i < nu) {
                        // Corners i .. i + kw - 1 see cells i - 1 .. i + kw - 1 of the rows.
                        while (i + kw < nu &&
                               std::memcmp(r00 + i - 1, r01 + i - 1, 8 + sizeof(C)) == 0 &&
                               std::memcmp(r00 + i - 1, r10 + i - 1, 8 + sizeof(C)) == 0 &&
                               std::memcmp(r00 + i - 1, r11 + i - 1, 8 + sizeof(C)) == 0 &&
                               std::memcmp(r00 + i - 1, r00 + i, 8) == 0) {
                            i += kw;
                        }
                        const C c0 = r11[i];
                        if (r00[i - 1] == c0 && r00[i] == c0 && r01[i - 1] == c0 && r01[i] == c0 &&
                            r10[i - 1] == c0 && r10[i] == c0 && r11[i - 1] == c0) {
                            continue;
                        }
                    }
                    out.push_back({i, j, k});
                }
            }
        }
    };
    std::vector<Index3> corners, second;
    {
        std::thread other(scan, (nw + 1) / 2, nw + 1, std::ref(second));
        scan(0, (nw + 1) / 2, corners);
        other.join();
    }
    corners.insert(corners.end(), second.begin(), second.end());
    CleanupRule* rr = nullptr;
    for (int round = 0; round < p.max_rounds && !corners.empty(); ++round) {
        std::map<std::size_t, C> change;  // cell -> class, votes on the classes before
        std::vector<std::pair<Index3, std::size_t>> where;
        for (const Index3& q : corners) {
            const CornerGroups cg = corner_groups(g, q[0], q[1], q[2]);
            if (cg.split_class < 0) continue;
            if (only_crowded && cg.classes <= 2) continue;
            // The smallest group of the split class (ties: the lowest octant).
            int best = -1, best_size = 9;
            for (int o = 0; o < 8; ++o) {
                if (cg.group[static_cast<std::size_t>(o)] != o ||
                    cg.cls[static_cast<std::size_t>(o)] != cg.split_class) {
                    continue;
                }
                const int sz = static_cast<int>(std::count(cg.group.begin(), cg.group.end(), o));
                if (sz < best_size) {
                    best = o;
                    best_size = sz;
                }
            }
            const std::size_t idx = g.index(q[0] - 1 + (best & 1), q[1] - 1 + ((best >> 1) & 1),
                                            q[2] - 1 + (best >> 2));
            if (change.count(idx)) continue;
            std::map<C, std::uint64_t> v;
            g.for_face_neighbours(idx, [&](std::size_t d) {
                if (g.c[d] != g.c[idx]) ++v[g.c[d]];
            });
            if (v.empty()) continue;
            change.emplace(idx, best_vote(v, C(0)));
            where.emplace_back(q, idx);
        }
        if (change.empty()) break;
        if (rr == nullptr) rr = &rule(rep, "separation");
        for (const auto& [q, idx] : where) {
            ++rr->applied;
            if (rr->examples.size() < kMaxExamples) {
                rr->examples.push_back("a contact of " + class_name(g.c[idx]) + " at corner (" +
                                       std::to_string(q[0]) + ", " + std::to_string(q[1]) + ", " +
                                       std::to_string(q[2]) + "): " + cell_name(g.cell(idx)) +
                                       " -> " + class_name(change.at(idx)));
            }
        }
        corners.clear();
        for (const auto& [idx, target] : change) {
            g.c[idx] = target;
            ++rr->cells;
            const Index3 c = g.cell(idx);
            for (int o = 0; o < 8; ++o) {
                corners.push_back({c[0] + (o & 1), c[1] + ((o >> 1) & 1), c[2] + (o >> 2)});
            }
        }
        std::sort(corners.begin(), corners.end());
        corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
    }
}

}  // namespace

template <class C>
void cleanup(Classes<C>& g,
             const ExtractParams& p,
             ExtractReport& rep,
             const ClassNameFn& class_name,
             const CellNameFn& cell_name) {
    const bool pieces = p.min_cells > 1 || p.min_thickness[0] > 1 || p.min_thickness[1] > 1 ||
                        p.min_thickness[2] > 1;
    for (int round = 0; pieces && round < p.max_rounds; ++round) {
        if (piece_round(g, p, rep, class_name, cell_name) == 0) break;
    }
    if (p.remove_warts) remove_warts(g, rep, class_name, cell_name);
    if (p.separate != Separation::none) separate(g, p, rep, class_name, cell_name);
}

template <class C>
std::vector<std::uint64_t> count_pieces(const Classes<C>& g, std::size_t classes) {
    Pieces<C> pc(g);
    std::vector<std::uint64_t> out(classes, 0);
    for (std::size_t row = 0; row + 1 < pc.row_begin.size(); ++row) {
        for (std::size_t r = pc.row_begin[row]; r < pc.row_begin[row + 1]; ++r) {
            if (pc.parent[r] == r) ++out[pc.run_class(r, row)];
        }
    }
    return out;
}

template std::vector<std::uint64_t> count_pieces(const Classes<std::uint8_t>&, std::size_t);
template std::vector<std::uint64_t> count_pieces(const Classes<std::uint16_t>&, std::size_t);
template CornerGroups corner_groups(const Classes<std::uint8_t>&,
                                    std::int64_t,
                                    std::int64_t,
                                    std::int64_t);
template CornerGroups corner_groups(const Classes<std::uint16_t>&,
                                    std::int64_t,
                                    std::int64_t,
                                    std::int64_t);
template void cleanup(Classes<std::uint8_t>&,
                      const ExtractParams&,
                      ExtractReport&,
                      const ClassNameFn&,
                      const CellNameFn&);
template void cleanup(Classes<std::uint16_t>&,
                      const ExtractParams&,
                      ExtractReport&,
                      const ClassNameFn&,
                      const CellNameFn&);

}  // namespace geomesh::extract_detail
