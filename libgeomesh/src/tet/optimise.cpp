// Tetrahedral mesh optimisation: flips (2-3, edge removal n-to-2n-4), smoothing of the free
// interior points and edge splits at new points, all accepted only when the worst tet they change
// gets better.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <numbers>
#include <queue>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

#include "geomesh/core/error.h"
#include "geomesh/core/predicates.h"
#include "geomesh/tet_optimise.h"

namespace geomesh {

namespace {

constexpr int kNone = -1;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr int kMaxRing = 10;               // upper bound of TetOptimiseParams::max_edge_ring
constexpr int kMaxNewTets = 2 * kMaxRing;  // edge removal makes 2n - 4 tets, a split 2n
constexpr int kMaxOpTets = 96;             // a collapse removes the ball of a point
constexpr int kSmoothIterations = 4;       // accepted moves per point and pass at most
constexpr double kActiveBandDeg = 0.5;     // tets this close to the worst one steer the ascent
constexpr int kInsertionRounds = 3;        // insertion passes, each followed by sweeps
constexpr int kSplitSmoothCalls = 4;       // smoothing rounds that place a new point
constexpr double kCavityBelowDeg = 15.0;   // bad tets this poor also try a cavity insertion
constexpr double kPoorDeg = 10.0;          // and may not leave more tets below this than before
constexpr int kMaxCavity = 32;             // tets a cavity insertion removes at most
constexpr double kCavityRelaxDeg = 3.0;    // how much the relaxed round may lower a worst tet
constexpr std::size_t kCavityMost = 1024;  // tets a cavity pass tries at most, worst first,
constexpr std::size_t kCavityShare = 256;  // or this share of the tets when more
// A collapse may make edges up to this long (relative to the target): a little beyond the band,
// which the next round's splits bring back, as the short edge it removes outweighs them.
constexpr double kCollapseMaxLength = 1.6;

// Whether an edge of length r (relative to its target) is outside [1/sqrt(2), sqrt(2)].
bool out_of_band(double r) { return r < 0.5 * std::numbers::sqrt2 || r > std::numbers::sqrt2; }

// (v[o[0]], v[o[1]], v[o[2]], v[i]) is an even permutation of a tet's corners, so the face
// opposite corner i, taken in this order, sees corner i on its normal's side.
constexpr int kFaceOrder[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
// Edge (e[0], e[1]) with the two other corners (e[2], e[3]), again an even permutation.
constexpr int kEdges[6][4] = {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2},
                              {1, 2, 0, 3}, {1, 3, 2, 0}, {2, 3, 0, 1}};

using Tet = std::array<int, 4>;
using Tri = std::array<int, 3>;

Tri sorted_tri(int a, int b, int c) {
    Tri t{a, b, c};
    std::sort(t.begin(), t.end());
    return t;
}

std::string tri_text(const Tri& t) {
    return "(" + std::to_string(t[0]) + ", " + std::to_string(t[1]) + ", " + std::to_string(t[2]) +
           ")";
}

// The largest cosine of the six dihedral angles of a tet (1 when it is degenerate): the
// dihedral angle at the edge of faces i and j is pi minus the angle of their inward normals, and
// the smallest angle has the largest cosine. Comparing cosines spares the inverse cosine in the
// inner loops. Orientation-blind: an inverted tet gets the angles of its mirror image, so
// callers check orientation separately.
double max_dihedral_cos(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    Vec3 n[4] = {OpenMesh::cross(d - b, c - b), OpenMesh::cross(c - a, d - a),
                 OpenMesh::cross(d - a, b - a), OpenMesh::cross(b - a, c - a)};
    for (Vec3& v : n) {
        const double len = v.norm();
        if (!(len > 0.0)) {
            return 1.0;
        }
        v /= len;
    }
    double max_cos = -1.0;
    for (int i = 0; i < 4; ++i) {
        for (int j = i + 1; j < 4; ++j) {
            max_cos = std::max(max_cos, -OpenMesh::dot(n[i], n[j]));
        }
    }
    return std::isfinite(max_cos) ? std::min(max_cos, 1.0) : 1.0;
}

double cos_to_deg(double c) { return std::acos(std::clamp(c, -1.0, 1.0)) * kRadToDeg; }
double deg_to_cos(double deg) { return std::cos(deg / kRadToDeg); }

// The same quantity as tet_min_dihedral_deg() (quality.h).
double min_dihedral_deg(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    return cos_to_deg(max_dihedral_cos(a, b, c, d));
}

// A change of the mesh: the tets it removes and the tets that fill the same cavity.
struct Operation {
    enum class Kind {
        none,
        flip23,
        edge_removal,
        split,
        size_split,
        collapse,
        size_removal,
        undo
    } kind = Kind::none;
    double new_min = -kInf;  // smallest minimum dihedral angle of the new tets [deg]
    int old_count = 0;
    std::array<int, kMaxOpTets> old_tets{};
    int new_count = 0;
    std::array<Tet, kMaxOpTets> new_tets{};
};

using Slots = std::array<int, kMaxOpTets>;

// A face of a new tet, or of the cavity's boundary, in apply()'s matching.
struct FaceRef {
    Tri key;
    int outer;  // 0: face `index` of the new tets, 1: boundary face `index` of the cavity
    int index;
    bool operator<(const FaceRef& o) const {
        return key != o.key ? key < o.key : (outer != o.outer ? outer < o.outer : index < o.index);
    }
};

// Threads as asked (0: one per core).
std::size_t thread_count(const TetOptimiseParams& p) {
    return p.threads > 0 ? static_cast<std::size_t>(p.threads)
                         : std::max<std::size_t>(1, std::thread::hardware_concurrency());
}

// Calls f(k) for each k in [0, count), on up to `threads` threads (this one among them) that
// take the next k as they finish one; fewer when no more threads are to be had. An exception
// thrown by f is rethrown once all are done: that of the smallest k.
template <class F>
void for_each_on_threads(std::size_t count, std::size_t threads, F f) {
    std::atomic<std::size_t> next{0};
    std::vector<std::exception_ptr> errors(count);
    auto worker = [&] {
        for (std::size_t k; (k = next.fetch_add(1)) < count;) {
            try {
                f(k);
            } catch (...) {
                errors[k] = std::current_exception();
            }
        }
    };
    std::vector<std::thread> pool;
    for (std::size_t i = 1; i < std::min(threads, count); ++i) {
        try {
            pool.emplace_back(worker);
        } catch (const std::system_error&) {
            break;  // no more threads to be had (a resource limit): fewer do the same work
        }
    }
    worker();
    for (std::thread& t : pool) {
        t.join();
    }
    for (const std::exception_ptr& e : errors) {
        if (e) {
            std::rethrow_exception(e);
        }
    }
}

class Optimiser {
public:
    Optimiser(VolumeMesh& vm, const TetOptimiseParams& params, std::vector<double>* target)
        : pts_(vm.points),
          tets_(vm.tets),
          region_(vm.tet_region),
          params_(params),
          target_(target) {}

    /// Checks the input and builds the adjacency (only that when `check_only`). The points up
    /// to `keep_up_to` keep their indices as well as those up to the last fixed one.
    void setup(const VolumeMesh& vm,
               const std::vector<Tri>& fixed_faces,
               const std::vector<int>& fixed_points,
               int keep_up_to = -1,
               bool check_only = false);
    TetOptimiseReport run();
    /// Writes the live tets back to `vm`, in slot order.
    void compact(VolumeMesh& vm);
    /// The points up to this one keep their indices (fixed ones, and those before them).
    int pinned() const { return pinned_; }
    /// The points collapses removed (run() sets them; compact() takes them out of `vm`).
    const std::vector<int>& removed() const { return removed_; }
    /// Bit i of tet t: face i of t is a fixed face.
    const std::vector<std::uint8_t>& fixed_mask() const { return fixed_mask_; }

private:
    // Setup.
    void check_input(const VolumeMesh& vm) const;
    // On up to `threads` threads (the pairing of faces).
    void build_adjacency(const std::vector<Tri>& fixed_faces, std::size_t threads = 1);
    void mark_movable(std::size_t surface_points, const std::vector<int>& fixed_points);

    // Queries.
    double quality(const Tet& t) const {
        return min_dihedral_deg(
            pts_[static_cast<std::size_t>(t[0])], pts_[static_cast<std::size_t>(t[1])],
            pts_[static_cast<std::size_t>(t[2])], pts_[static_cast<std::size_t>(t[3])]);
    }
    bool positive(const Tet& t) const {
        return orientation(
                   pts_[static_cast<std::size_t>(t[0])], pts_[static_cast<std::size_t>(t[1])],
                   pts_[static_cast<std::size_t>(t[2])], pts_[static_cast<std::size_t>(t[3])]) > 0;
    }
    // Worst dihedral cosine (or angle) of `t` when its corner `i` sits at `x` instead.
    double cos_moved(const Tet& t, int i, const Vec3& x) const {
        std::array<Vec3, 4> p;
        for (int k = 0; k < 4; ++k) {
            p[static_cast<std::size_t>(k)] = k == i ? x : pts_[static_cast<std::size_t>(t[k])];
        }
        return max_dihedral_cos(p[0], p[1], p[2], p[3]);
    }
    double quality_moved(const Tet& t, int i, const Vec3& x) const {
        return cos_to_deg(cos_moved(t, i, x));
    }
    bool positive_moved(const Tet& t, int i, const Vec3& x) const {
        std::array<Vec3, 4> p;
        for (int k = 0; k < 4; ++k) {
            p[static_cast<std::size_t>(k)] = k == i ? x : pts_[static_cast<std::size_t>(t[k])];
        }
        return orientation(p[0], p[1], p[2], p[3]) > 0;
    }
    // The worst dihedral cosine of a new tet when it is below `ceiling` (better than the angle
    // of that cosine) and positively oriented, else +inf.
    double new_tet_cos(const Tet& t, double ceiling) const {
        const std::array<Vec3, 4> p = {
            pts_[static_cast<std::size_t>(t[0])], pts_[static_cast<std::size_t>(t[1])],
            pts_[static_cast<std::size_t>(t[2])], pts_[static_cast<std::size_t>(t[3])]};
        const double c = max_dihedral_cos(p[0], p[1], p[2], p[3]);
        return c < ceiling && orientation(p[0], p[1], p[2], p[3]) > 0 ? c : kInf;
    }
    bool is_fixed_edge(int a, int b) const;
    int index_in(int t, int v) const {
        const Tet& c = tets_[static_cast<std::size_t>(t)];
        for (int i = 0; i < 4; ++i) {
            if (c[static_cast<std::size_t>(i)] == v) {
                return i;
            }
        }
        return kNone;
    }
    bool alive(int t) const { return !dead_[static_cast<std::size_t>(t)]; }

    // Flips.
    std::size_t flip_pass();
    void consider_flip23(int t, int i, Operation& best) const;
    // Without `floor`, the new tets must beat the ring's worst by min_gain_deg; with it (size
    // adaptation), they must not fall below min(the ring's worst, floor).
    void consider_edge_removal(int t, int e, Operation& best, double floor = -kInf) const;
    Slots apply(const Operation& op);
    int new_slot();

    // Insertion.
    bool edge_ring(
        int t, int e, std::array<int, kMaxRing>& ring_tets, int& n, double& old_min) const;
    double split_edge(int a,
                      int b,
                      const std::array<int, kMaxRing>& ring_tets,
                      int n,
                      Vec3& pos,
                      bool keep,
                      Operation::Kind kind = Operation::Kind::split);
    double split_face(int t, int i, Vec3& pos, bool keep);
    double insert_in_cavity(
        int t, const Vec3& seed, Vec3& pos, bool keep, double& old_min, int& gained);
    bool insert_best_cavity(int t);
    std::size_t cavity_pass();
    void cavity_rounds();
    std::vector<double> poor_profile() const;
    struct Snapshot;
    void transfer(Snapshot& s, bool into_snapshot);
    void save(Snapshot& s) { transfer(s, true); }
    void restore(Snapshot& s);
    void cavity_candidates(int t, std::vector<Vec3>& out) const;
    int push_point(const Vec3& pos, double target);
    void pop_point();
    double split_at(const Operation& op, int m, Vec3& pos, bool keep, int* poor = nullptr);
    std::size_t insertion_pass();
    std::size_t sweeps();

    // Size adaptation.
    double spacing(int a, int b) const {
        return 0.5 *
               ((*target_)[static_cast<std::size_t>(a)] + (*target_)[static_cast<std::size_t>(b)]);
    }
    double relative_length(int a, int b) const {
        return (pts_[static_cast<std::size_t>(a)] - pts_[static_cast<std::size_t>(b)]).norm() /
               spacing(a, b);
    }
    int tet_edge(int t, int a, int b) const;
    bool try_size_split(int t, int e);
    double collapse_quality(int v, int w);
    bool try_collapse(int a, int b);
    bool try_size_removal(int t, int e);
    std::size_t size_pass(const std::vector<int>& tets);
    bool size_smooth_point(int v);
    std::size_t size_smooth_pass(const std::vector<int>& tets);
    void live_once(std::vector<int>& tets);
    void adapt_sizes(double floor);
    void remove_slivers();

    // Smoothing.
    std::size_t smooth_pass();
    bool smooth_point(int v);
    void collect_ball(int v);
    double ball_min_moved(const Vec3& x, double floor) const;
    void order_ball();
    bool ascent_direction(const Vec3& x, double current_min, double h, Vec3& dir) const;

    // Results.
    void check_result() const;
    void measure(double& min_deg, std::size_t& below) const;

    std::vector<Vec3>& pts_;
    std::vector<Tet>& tets_;
    std::vector<int>& region_;
    const TetOptimiseParams& params_;
    std::vector<double>* target_;  // target spacing per point, or null

    std::vector<Tet> adj_;  // adj_[t][i] = 4 * u + j: face i of t is face j of u; kNone: boundary
    std::vector<std::uint8_t> fixed_mask_;  // bit i: face i of the tet is a fixed face
    std::vector<double> q_;                 // minimum dihedral angle per tet [deg]
    std::vector<std::uint32_t> stamp_;      // bumped whenever a slot gets a new tet
    std::vector<std::uint8_t> dead_;
    std::vector<int> free_slots_;
    std::vector<std::uint32_t> mark_;  // per tet, for ball searches
    std::uint32_t mark_round_ = 0;
    std::vector<int> vert_tet_;  // one live tet per point; kNone: unused point
    std::vector<std::uint8_t> movable_;
    std::vector<int> fixed_edge_start_, fixed_edge_to_;  // CSR: fixed-face edges per point
    std::size_t fixed_face_bits_ = 0;

    std::vector<std::pair<int, int>> ball_;  // (tet, corner index of the point)
    // Positions in ball_, its worst tets first (order_ball), or empty: the order in which
    // ball_min_moved() looks, so that a move making the worst tet worse is refused at once.
    std::vector<std::uint32_t> ball_order_;
    std::vector<int> link_;  // the ball's other points
    std::vector<std::uint32_t> point_mark_;

    struct Outer {
        Tri key;
        int nb;  // 4 * tet + face outside the cavity, or kNone
        bool fixed;
    };
    std::vector<Outer> outer_;  // apply()'s scratch
    std::vector<Tri> keys_;
    std::vector<FaceRef> faces_;
    std::vector<int> removed_;      // points removed by collapses
    std::vector<Vec3> candidates_;  // cavity_candidates()' scratch
    double relax_ = 0.0;  // a cavity insertion may lower the worst tet it changes this much [deg]
    int pinned_ = -1;     // the largest index of a fixed point or of a fixed face's
                          // point: the points up to it keep their indices
    double floor_ = 0.0;  // size operations keep the worst tet they change above
                          // min(its worst before, floor_) [deg]
    bool track_ = false;  // apply() records the slots it fills in touched_
    std::vector<int> touched_;
    std::vector<std::uint32_t> seen_;  // live_once()'s marks
    std::uint32_t seen_round_ = 0;

    TetOptimiseReport report_;
};

// ---------------------------------------------------------------------------------------------
// Setup

void Optimiser::check_input(const VolumeMesh& vm) const {
    if (vm.tet_region.size() != vm.tets.size()) {
        throw InvalidInput("optimise_tets: " + std::to_string(vm.tets.size()) + " tets but " +
                           std::to_string(vm.tet_region.size()) + " region labels");
    }
    if (vm.surface_points > vm.points.size()) {
        throw InvalidInput("optimise_tets: surface_points " + std::to_string(vm.surface_points) +
                           " exceeds the " + std::to_string(vm.points.size()) + " points");
    }
    if (vm.points.size() >= static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
        vm.tets.size() >= static_cast<std::size_t>(std::numeric_limits<int>::max() / 8)) {
        throw InvalidInput("optimise_tets: mesh too large for 32-bit indices");
    }
    const int np = static_cast<int>(vm.points.size());
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        const Tet& c = vm.tets[t];
        for (int i = 0; i < 4; ++i) {
            const int v = c[static_cast<std::size_t>(i)];
            if (v < 0 || v >= np) {
                throw InvalidInput("tet " + std::to_string(t) + ": point index " +
                                   std::to_string(v) + " out of range");
            }
        }
        if (!positive(c)) {
            throw InvalidInput("tet " + std::to_string(t) + ": not positively oriented");
        }
    }
}

void Optimiser::build_adjacency(const std::vector<Tri>& fixed_faces, std::size_t threads) {
    const std::size_t np = pts_.size();
    const std::size_t nt = tets_.size();
    // Faces bucketed by their smallest point and sorted inside the bucket: linear memory, no
    // hashing, and a deterministic pairing.
    struct Entry {
        int b, c, tf;
        bool operator<(const Entry& o) const {
            return b != o.b ? b < o.b : (c != o.c ? c < o.c : tf < o.tf);
        }
    };
    auto face_key = [&](std::size_t t, int i) {
        const Tet& v = tets_[t];
        const int* o = kFaceOrder[i];
        return sorted_tri(v[static_cast<std::size_t>(o[0])], v[static_cast<std::size_t>(o[1])],
                          v[static_cast<std::size_t>(o[2])]);
    };
    std::vector<std::size_t> start(np + 1, 0);
    for (std::size_t t = 0; t < nt; ++t) {
        for (int i = 0; i < 4; ++i) {
            ++start[static_cast<std::size_t>(face_key(t, i)[0]) + 1];
        }
    }
    for (std::size_t v = 0; v < np; ++v) {
        start[v + 1] += start[v];
    }
    std::vector<Entry> entries(4 * nt);
    {
        std::vector<std::size_t> cursor(start.begin(), start.end() - 1);
        for (std::size_t t = 0; t < nt; ++t) {
            for (int i = 0; i < 4; ++i) {
                const Tri k = face_key(t, i);
                entries[cursor[static_cast<std::size_t>(k[0])]++] = {k[1], k[2],
                                                                     static_cast<int>(4 * t) + i};
            }
        }
    }
    adj_.assign(nt, Tet{kNone, kNone, kNone, kNone});
    // The buckets of points [v0, v1): each face's entries sorted, the pairs made neighbours. A
    // bucket touches only its own faces' slots of adj_, so ranges of buckets may go on threads
    // of their own; the first range's first error is the one a single pass would have thrown.
    auto pair_buckets = [&](std::size_t v0, std::size_t v1) {
        for (std::size_t v = v0; v < v1; ++v) {
            const auto first = entries.begin() + static_cast<std::ptrdiff_t>(start[v]);
            const auto last = entries.begin() + static_cast<std::ptrdiff_t>(start[v + 1]);
            std::sort(first, last);
            for (auto it = first; it != last;) {
                auto end = it + 1;
                while (end != last && end->b == it->b && end->c == it->c) {
                    ++end;
                }
                if (end - it > 2) {
                    throw InvalidInput("face " + tri_text({static_cast<int>(v), it->b, it->c}) +
                                       " is shared by " + std::to_string(end - it) + " tets");
                }
                if (end - it == 2) {
                    const int f0 = it->tf;
                    const int f1 = (it + 1)->tf;
                    adj_[static_cast<std::size_t>(f0 >> 2)][static_cast<std::size_t>(f0 & 3)] = f1;
                    adj_[static_cast<std::size_t>(f1 >> 2)][static_cast<std::size_t>(f1 & 3)] = f0;
                }
                it = end;
            }
        }
    };
    const std::size_t ranges = std::max<std::size_t>(1, std::min(threads, np / 4096 + 1));
    std::vector<std::size_t> cut(ranges + 1, np);
    cut[0] = 0;
    for (std::size_t k = 1; k < ranges; ++k) {  // about as many entries in each range
        cut[k] = static_cast<std::size_t>(
            std::lower_bound(start.begin(), start.end(), start[np] * k / ranges) - start.begin());
        cut[k] = std::clamp(cut[k], cut[k - 1], np);
    }
    for_each_on_threads(ranges, ranges, [&](std::size_t k) { pair_buckets(cut[k], cut[k + 1]); });
    fixed_mask_.assign(nt, 0);
    std::vector<std::pair<int, int>> edges;
    edges.reserve(6 * fixed_faces.size());
    for (std::size_t f = 0; f < fixed_faces.size(); ++f) {
        const Tri& raw = fixed_faces[f];
        for (int v : raw) {
            if (v < 0 || static_cast<std::size_t>(v) >= np) {
                throw InvalidInput("fixed face " + std::to_string(f) + " " + tri_text(raw) +
                                   ": point index out of range");
            }
        }
        const Tri k = sorted_tri(raw[0], raw[1], raw[2]);
        if (k[0] == k[1] || k[1] == k[2]) {
            throw InvalidInput("fixed face " + std::to_string(f) + " " + tri_text(raw) +
                               ": repeated point");
        }
        const auto first = entries.begin() + static_cast<std::ptrdiff_t>(start[k[0]]);
        const auto last = entries.begin() + static_cast<std::ptrdiff_t>(start[k[0] + 1]);
        auto it = std::lower_bound(first, last, Entry{k[1], k[2], -1});
        if (it == last || it->b != k[1] || it->c != k[2]) {
            throw InvalidInput("fixed face " + std::to_string(f) + " " + tri_text(raw) +
                               " is not a face of the tets");
        }
        for (; it != last && it->b == k[1] && it->c == k[2]; ++it) {
            std::uint8_t& m = fixed_mask_[static_cast<std::size_t>(it->tf >> 2)];
            const auto bit = static_cast<std::uint8_t>(1u << (it->tf & 3));
            if (!(m & bit)) {
                m = static_cast<std::uint8_t>(m | bit);
                ++fixed_face_bits_;
            }
        }
        for (int i = 0; i < 3; ++i) {
            const int a = k[static_cast<std::size_t>(i)];
            const int b = k[static_cast<std::size_t>((i + 1) % 3)];
            edges.emplace_back(a, b);
            edges.emplace_back(b, a);
        }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    fixed_edge_start_.assign(np + 1, 0);
    fixed_edge_to_.resize(edges.size());
    for (std::size_t e = 0; e < edges.size(); ++e) {
        ++fixed_edge_start_[static_cast<std::size_t>(edges[e].first) + 1];
        fixed_edge_to_[e] = edges[e].second;
    }
    for (std::size_t v = 0; v < np; ++v) {
        fixed_edge_start_[v + 1] += fixed_edge_start_[v];
    }
}

void Optimiser::mark_movable(std::size_t surface_points, const std::vector<int>& fixed_points) {
    const std::size_t np = pts_.size();
    movable_.assign(np, 0);
    for (std::size_t v = surface_points; v < np; ++v) {
        movable_[v] = 1;
    }
    for (std::size_t k = 0; k < fixed_points.size(); ++k) {
        const int v = fixed_points[k];
        if (v < 0 || static_cast<std::size_t>(v) >= np) {
            throw InvalidInput("fixed point " + std::to_string(k) + ": index " + std::to_string(v) +
                               " out of range");
        }
        movable_[static_cast<std::size_t>(v)] = 0;
    }
    // Points on fixed faces (which would move the surface), on the boundary (which would change
    // the volume) and between regions (which would move volume from one to another) stay.
    std::vector<int> first_region(np, 0);
    vert_tet_.assign(np, kNone);
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        for (int i = 0; i < 4; ++i) {
            const auto v = static_cast<std::size_t>(tets_[t][static_cast<std::size_t>(i)]);
            if (vert_tet_[v] == kNone) {
                vert_tet_[v] = static_cast<int>(t);
                first_region[v] = region_[t];
            } else if (first_region[v] != region_[t]) {
                movable_[v] = 0;
            }
            const bool fixed_face = (fixed_mask_[t] >> i) & 1u;
            if (fixed_face || adj_[t][static_cast<std::size_t>(i)] == kNone) {
                for (int k : kFaceOrder[i]) {
                    movable_[static_cast<std::size_t>(tets_[t][static_cast<std::size_t>(k)])] = 0;
                }
            }
        }
    }
    for (std::size_t v = 0; v < np; ++v) {
        if (vert_tet_[v] == kNone) {
            movable_[v] = 0;
        }
    }
}

void Optimiser::setup(const VolumeMesh& vm,
                      const std::vector<Tri>& fixed_faces,
                      const std::vector<int>& fixed_points,
                      int keep_up_to,
                      bool check_only) {
    check_input(vm);
    if (target_) {
        if (target_->size() != vm.points.size()) {
            throw InvalidInput("optimise_tets: " + std::to_string(target_->size()) +
                               " target spacings for " + std::to_string(vm.points.size()) +
                               " points");
        }
        for (std::size_t i = 0; i < target_->size(); ++i) {
            const double h = (*target_)[i];
            if (!(h > 0.0 && std::isfinite(h))) {
                throw InvalidInput("optimise_tets: point " + std::to_string(i) +
                                   ": target spacing " + std::to_string(h) +
                                   " is not positive and finite");
            }
        }
    }
    // The check of the whole mesh runs before the regions go on their threads: it has them.
    build_adjacency(fixed_faces, check_only ? thread_count(params_) : 1);
    mark_movable(vm.surface_points, fixed_points);
    pinned_ = std::max(static_cast<int>(vm.surface_points) - 1, keep_up_to);
    for (const Tri& f : fixed_faces) {
        pinned_ = std::max({pinned_, f[0], f[1], f[2]});
    }
    for (const int v : fixed_points) {
        pinned_ = std::max(pinned_, v);
    }
    if (check_only) {
        return;
    }
    const std::size_t nt = tets_.size();
    q_.resize(nt);
    for (std::size_t t = 0; t < nt; ++t) {
        q_[t] = quality(tets_[t]);
    }
    stamp_.assign(nt, 0);
    dead_.assign(nt, 0);
    mark_.assign(nt, 0);
    point_mark_.assign(pts_.size(), 0);
}

bool Optimiser::is_fixed_edge(int a, int b) const {
    if (static_cast<std::size_t>(a) + 1 >= fixed_edge_start_.size()) {
        return false;  // an inserted point: on no fixed face
    }
    const auto first = fixed_edge_to_.begin() + fixed_edge_start_[static_cast<std::size_t>(a)];
    const auto last = fixed_edge_to_.begin() + fixed_edge_start_[static_cast<std::size_t>(a) + 1];
    return std::binary_search(first, last, b);
}

// ---------------------------------------------------------------------------------------------
// Flips

// 2-3 flip of tet t = (a, b, c, d) across its face (a, b, c) opposite d, whose other tet is
// (a, b, c, e) seen from the other side: the new tets (a, b, e, d), (b, c, e, d), (c, a, e, d)
// share the new edge (e, d), and they fill the two old ones exactly when all three are
// positively oriented (the segment d-e crosses the triangle inside).
void Optimiser::consider_flip23(int t, int i, Operation& best) const {
    const auto ts = static_cast<std::size_t>(t);
    const int nb = adj_[ts][static_cast<std::size_t>(i)];
    if (nb == kNone || ((fixed_mask_[ts] >> i) & 1u)) {
        return;
    }
    const int u = nb >> 2;
    if (region_[static_cast<std::size_t>(u)] != region_[ts]) {
        return;
    }
    const Tet& c = tets_[ts];
    const int* o = kFaceOrder[i];
    const int a = c[static_cast<std::size_t>(o[0])];
    const int b = c[static_cast<std::size_t>(o[1])];
    const int cc = c[static_cast<std::size_t>(o[2])];
    const int d = c[static_cast<std::size_t>(i)];
    const int e = tets_[static_cast<std::size_t>(u)][static_cast<std::size_t>(nb & 3)];
    const double old_min = std::min(q_[ts], q_[static_cast<std::size_t>(u)]);
    const double ceiling = deg_to_cos(std::max(old_min + params_.min_gain_deg, best.new_min));
    const std::array<Tet, 3> fresh = {Tet{a, b, e, d}, Tet{b, cc, e, d}, Tet{cc, a, e, d}};
    double worst = -1.0;
    for (const Tet& n : fresh) {
        worst = std::max(worst, new_tet_cos(n, ceiling));
        if (worst == kInf) {
            return;
        }
    }
    best.kind = Operation::Kind::flip23;
    best.new_min = cos_to_deg(worst);
    best.old_count = 2;
    best.old_tets[0] = t;
    best.old_tets[1] = u;
    best.new_count = 3;
    std::copy(fresh.begin(), fresh.end(), best.new_tets.begin());
}

// Edge removal: the n tets (a, b, p_k, p_k+1) around the interior edge (a, b) are replaced by
// the tets (p_i, p_j, p_k, b) and (p_i, p_k, p_j, a) over a triangulation of the ring p_0..p_n-1,
// the one whose worst tet is best (dynamic programming over the ring's sub-polygons, Klincsek's
// algorithm as in Shewchuk's edge removal). n = 3 is the 3-2 flip.
void Optimiser::consider_edge_removal(int t, int e, Operation& best, double floor) const {
    const auto ts = static_cast<std::size_t>(t);
    const Tet& c = tets_[ts];
    const int* ed = kEdges[e];
    const int a = c[static_cast<std::size_t>(ed[0])];
    const int b = c[static_cast<std::size_t>(ed[1])];
    if (is_fixed_edge(a, b)) {
        return;
    }
    const int region = region_[ts];
    const int max_ring = params_.max_edge_ring;
    std::array<int, kMaxRing> ring{};
    std::array<int, kMaxRing> ring_tets{};
    int n = 0;
    // Walk around the edge: the current tet is (a, b, x, y), positively oriented; the next one
    // is across its face (a, b, y), opposite x, and is (a, b, y, z).
    int cur = t;
    int x = c[static_cast<std::size_t>(ed[2])];
    int y = c[static_cast<std::size_t>(ed[3])];
    double old_min = kInf;
    for (;;) {
        if (n == max_ring) {
            return;
        }
        const auto cs = static_cast<std::size_t>(cur);
        if (region_[cs] != region) {
            return;
        }
        ring[static_cast<std::size_t>(n)] = x;
        ring_tets[static_cast<std::size_t>(n)] = cur;
        ++n;
        old_min = std::min(old_min, q_[cs]);
        const int ix = index_in(cur, x);
        if ((fixed_mask_[cs] >> ix) & 1u) {
            return;
        }
        const int nb = adj_[cs][static_cast<std::size_t>(ix)];
        if (nb == kNone) {
            return;
        }
        cur = nb >> 2;
        const int z = tets_[static_cast<std::size_t>(cur)][static_cast<std::size_t>(nb & 3)];
        x = y;
        y = z;
        if (cur == t) {
            break;
        }
    }
    if (n < 3) {
        throw InvariantViolation("edge (" + std::to_string(a) + ", " + std::to_string(b) +
                                 ") has a ring of " + std::to_string(n) + " tets");
    }
    const double required =
        floor == -kInf ? old_min + params_.min_gain_deg : std::min(old_min, floor);
    const double ceiling = deg_to_cos(std::max(required, best.new_min));
    // dp[i][j]: the smallest worst dihedral cosine over the triangulations of the sub-polygon
    // p_i..p_j (i < j) closed by the chord (i, j); arg[i][j]: the apex k of that chord.
    double dp[kMaxRing][kMaxRing];
    int arg[kMaxRing][kMaxRing];
    for (int i = 0; i + 1 < n; ++i) {
        dp[i][i + 1] = -1.0;
    }
    for (int len = 2; len < n; ++len) {
        for (int i = 0; i + len < n; ++i) {
            const int j = i + len;
            double best_c = kInf;
            int best_k = kNone;
            for (int k = i + 1; k < j; ++k) {
                const double bound = std::max(dp[i][k], dp[k][j]);
                const double cap = std::min(ceiling, best_c);
                if (bound >= cap) {
                    continue;
                }
                const auto pi = ring[static_cast<std::size_t>(i)];
                const auto pk = ring[static_cast<std::size_t>(k)];
                const auto pj = ring[static_cast<std::size_t>(j)];
                const double c1 = new_tet_cos(Tet{pi, pk, pj, b}, cap);
                if (c1 == kInf) {
                    continue;
                }
                const double c2 = new_tet_cos(Tet{pi, pj, pk, a}, cap);
                const double worst = std::max({bound, c1, c2});
                if (worst < best_c) {
                    best_c = worst;
                    best_k = k;
                }
            }
            dp[i][j] = best_c;
            arg[i][j] = best_k;
        }
    }
    if (!(dp[0][n - 1] < ceiling)) {
        return;
    }
    best.kind = Operation::Kind::edge_removal;
    best.new_min = cos_to_deg(dp[0][n - 1]);
    best.old_count = n;
    std::copy(ring_tets.begin(), ring_tets.begin() + n, best.old_tets.begin());
    best.new_count = 0;
    std::array<std::pair<int, int>, kMaxRing> stack{};
    int top = 0;
    stack[static_cast<std::size_t>(top++)] = {0, n - 1};
    while (top > 0) {
        const auto [i, j] = stack[static_cast<std::size_t>(--top)];
        if (j - i < 2) {
            continue;
        }
        const int k = arg[i][j];
        const int pi = ring[static_cast<std::size_t>(i)];
        const int pk = ring[static_cast<std::size_t>(k)];
        const int pj = ring[static_cast<std::size_t>(j)];
        best.new_tets[static_cast<std::size_t>(best.new_count++)] = Tet{pi, pk, pj, b};
        best.new_tets[static_cast<std::size_t>(best.new_count++)] = Tet{pi, pj, pk, a};
        stack[static_cast<std::size_t>(top++)] = {i, k};
        stack[static_cast<std::size_t>(top++)] = {k, j};
    }
    if (best.new_count != 2 * n - 4) {
        throw InvariantViolation("edge removal made " + std::to_string(best.new_count) +
                                 " tets from a ring of " + std::to_string(n));
    }
}

int Optimiser::new_slot() {
    if (!free_slots_.empty()) {
        const int s = free_slots_.back();
        free_slots_.pop_back();
        return s;
    }
    tets_.push_back(Tet{});
    region_.push_back(0);
    adj_.push_back(Tet{kNone, kNone, kNone, kNone});
    fixed_mask_.push_back(0);
    q_.push_back(0.0);
    stamp_.push_back(0);
    dead_.push_back(1);
    mark_.push_back(0);
    return static_cast<int>(tets_.size()) - 1;
}

// Replaces the cavity's tets by the new ones and stitches them to the tets around it: each
// boundary face of the cavity must be a face of exactly one new tet, every other face of a new
// tet must be shared by exactly two new tets.
Slots Optimiser::apply(const Operation& op) {
    outer_.clear();
    const int* old = op.old_tets.data();
    // The cavity's tets die first: a live tet's neighbour is dead exactly when it is one of them.
    for (int k = 0; k < op.old_count; ++k) {
        dead_[static_cast<std::size_t>(old[k])] = 1;
    }
    for (int k = 0; k < op.old_count; ++k) {
        const auto o = static_cast<std::size_t>(old[k]);
        for (int i = 0; i < 4; ++i) {
            const int nb = adj_[o][static_cast<std::size_t>(i)];
            const bool fixed = (fixed_mask_[o] >> i) & 1u;
            if (nb != kNone && dead_[static_cast<std::size_t>(nb >> 2)]) {
                if (fixed) {
                    throw InvariantViolation("flip would remove fixed face of tet " +
                                             std::to_string(o));
                }
                continue;
            }
            const int* f = kFaceOrder[i];
            outer_.push_back({sorted_tri(tets_[o][static_cast<std::size_t>(f[0])],
                                         tets_[o][static_cast<std::size_t>(f[1])],
                                         tets_[o][static_cast<std::size_t>(f[2])]),
                              nb, fixed});
        }
    }
    const int region = region_[static_cast<std::size_t>(old[0])];
    Slots slot{};
    for (int k = 0; k < op.new_count; ++k) {
        slot[static_cast<std::size_t>(k)] = k < op.old_count ? old[k] : new_slot();
    }
    for (int k = op.new_count; k < op.old_count; ++k) {
        free_slots_.push_back(old[k]);
    }
    keys_.resize(static_cast<std::size_t>(4 * op.new_count));
    for (int k = 0; k < op.new_count; ++k) {
        const auto s = static_cast<std::size_t>(slot[static_cast<std::size_t>(k)]);
        const Tet& c = op.new_tets[static_cast<std::size_t>(k)];
        tets_[s] = c;
        region_[s] = region;
        adj_[s] = Tet{kNone, kNone, kNone, kNone};
        fixed_mask_[s] = 0;
        q_[s] = quality(c);
        ++stamp_[s];
        dead_[s] = 0;
        if (track_) {
            touched_.push_back(static_cast<int>(s));
        }
        for (int i = 0; i < 4; ++i) {
            const int* f = kFaceOrder[i];
            keys_[static_cast<std::size_t>(4 * k + i)] =
                sorted_tri(c[static_cast<std::size_t>(f[0])], c[static_cast<std::size_t>(f[1])],
                           c[static_cast<std::size_t>(f[2])]);
            vert_tet_[static_cast<std::size_t>(c[static_cast<std::size_t>(i)])] =
                static_cast<int>(s);
        }
    }
    // Each face of a new tet is shared with exactly one other new tet or one boundary face of
    // the cavity, and each boundary face with exactly one new tet: sorted, every key occurs
    // twice, the first time as a new tet's face.
    faces_.clear();
    for (std::size_t f = 0; f < keys_.size(); ++f) {
        faces_.push_back({keys_[f], 0, static_cast<int>(f)});
    }
    for (std::size_t h = 0; h < outer_.size(); ++h) {
        faces_.push_back({outer_[h].key, 1, static_cast<int>(h)});
    }
    std::sort(faces_.begin(), faces_.end());
    auto face_slot = [&](int f) {
        return static_cast<int>(4 * slot[static_cast<std::size_t>(f / 4)]) + f % 4;
    };
    for (std::size_t i = 0; i < faces_.size(); i += 2) {
        const FaceRef& first = faces_[i];
        const bool paired = i + 1 < faces_.size() && faces_[i + 1].key == first.key &&
                            (i + 2 >= faces_.size() || faces_[i + 2].key != first.key);
        if (!paired || first.outer) {
            throw InvariantViolation(first.outer
                                         ? "flip: cavity face " + tri_text(first.key) + " lost"
                                         : "flip: new face " + tri_text(first.key) +
                                               " matches no face of the cavity");
        }
        const FaceRef& second = faces_[i + 1];
        const int here = face_slot(first.index);
        const auto s = static_cast<std::size_t>(here >> 2);
        if (!second.outer) {
            const int there = face_slot(second.index);
            adj_[s][static_cast<std::size_t>(here & 3)] = there;
            adj_[static_cast<std::size_t>(there >> 2)][static_cast<std::size_t>(there & 3)] = here;
            continue;
        }
        const Outer& out = outer_[static_cast<std::size_t>(second.index)];
        adj_[s][static_cast<std::size_t>(here & 3)] = out.nb;
        if (out.nb != kNone) {
            adj_[static_cast<std::size_t>(out.nb >> 2)][static_cast<std::size_t>(out.nb & 3)] =
                here;
        }
        if (out.fixed) {
            fixed_mask_[s] = static_cast<std::uint8_t>(fixed_mask_[s] | (1u << (here & 3)));
        }
    }
    switch (op.kind) {
        case Operation::Kind::flip23:
            ++report_.flips_23;
            break;
        case Operation::Kind::edge_removal:
            if (op.old_count == 3) {
                ++report_.flips_32;
            } else {
                ++report_.flips_other;
            }
            break;
        case Operation::Kind::split:
            ++report_.insertions;
            break;
        case Operation::Kind::size_split:
            ++report_.splits;
            break;
        case Operation::Kind::collapse:
            ++report_.collapses;
            break;
        case Operation::Kind::size_removal:
            ++report_.removals;
            break;
        case Operation::Kind::none:
        case Operation::Kind::undo:
            break;
    }
    return slot;
}

std::size_t Optimiser::flip_pass() {
    struct Item {
        double q;
        int t;
        std::uint32_t stamp;
        // std::priority_queue pops the largest: the worst tet, then the smallest index.
        bool operator<(const Item& o) const { return q != o.q ? q > o.q : t > o.t; }
    };
    std::priority_queue<Item> queue;
    const double target = params_.target_dihedral_deg;
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (!dead_[t] && q_[t] < target) {
            queue.push({q_[t], static_cast<int>(t), stamp_[t]});
        }
    }
    std::size_t done = 0;
    while (!queue.empty()) {
        const Item item = queue.top();
        queue.pop();
        const auto ts = static_cast<std::size_t>(item.t);
        if (dead_[ts] || stamp_[ts] != item.stamp) {
            continue;
        }
        Operation best;
        for (int i = 0; i < 4; ++i) {
            consider_flip23(item.t, i, best);
        }
        for (int e = 0; e < 6; ++e) {
            consider_edge_removal(item.t, e, best);
        }
        if (best.kind == Operation::Kind::none) {
            continue;
        }
        const Slots slots = apply(best);
        ++done;
        for (int k = 0; k < best.new_count; ++k) {
            const auto s = static_cast<std::size_t>(slots[static_cast<std::size_t>(k)]);
            if (q_[s] < target) {
                queue.push({q_[s], static_cast<int>(s), stamp_[s]});
            }
        }
    }
    return done;
}

// ---------------------------------------------------------------------------------------------
// Smoothing

void Optimiser::collect_ball(int v) {
    if (++mark_round_ == 0) {
        std::fill(mark_.begin(), mark_.end(), 0);
        std::fill(point_mark_.begin(), point_mark_.end(), 0);
        mark_round_ = 1;
    }
    ball_.clear();
    link_.clear();
    ball_order_.clear();
    const int t0 = vert_tet_[static_cast<std::size_t>(v)];
    if (t0 == kNone || !alive(t0) || index_in(t0, v) == kNone) {
        throw InvariantViolation("point " + std::to_string(v) + ": stale incident tet");
    }
    mark_[static_cast<std::size_t>(t0)] = mark_round_;
    point_mark_[static_cast<std::size_t>(v)] = mark_round_;
    ball_.emplace_back(t0, index_in(t0, v));
    // The tets around an interior point are connected through the faces that contain it.
    for (std::size_t h = 0; h < ball_.size(); ++h) {
        const auto [t, iv] = ball_[h];
        const auto ts = static_cast<std::size_t>(t);
        for (int j = 0; j < 4; ++j) {
            if (j == iv) {
                continue;
            }
            const int w = tets_[ts][static_cast<std::size_t>(j)];
            if (point_mark_[static_cast<std::size_t>(w)] != mark_round_) {
                point_mark_[static_cast<std::size_t>(w)] = mark_round_;
                link_.push_back(w);
            }
            const int nb = adj_[ts][static_cast<std::size_t>(j)];
            if (nb == kNone) {
                throw InvariantViolation("point " + std::to_string(v) +
                                         " is movable but on the boundary");
            }
            const int u = nb >> 2;
            if (mark_[static_cast<std::size_t>(u)] != mark_round_) {
                mark_[static_cast<std::size_t>(u)] = mark_round_;
                ball_.emplace_back(u, index_in(u, v));
            }
        }
    }
}

// Fills ball_order_: the positions in ball_ by the quality of their tets, worst first (ties by
// position).
void Optimiser::order_ball() {
    ball_order_.resize(ball_.size());
    for (std::size_t i = 0; i < ball_.size(); ++i) {
        ball_order_[i] = static_cast<std::uint32_t>(i);
    }
    std::sort(ball_order_.begin(), ball_order_.end(), [&](std::uint32_t i, std::uint32_t j) {
        const double qi = q_[static_cast<std::size_t>(ball_[i].first)];
        const double qj = q_[static_cast<std::size_t>(ball_[j].first)];
        return qi != qj ? qi < qj : i < j;
    });
}

// Smallest quality of the ball with its centre at x, or -inf when a tet is not above `floor`
// or not positively oriented. Looks at the tets in ball_order_ when it holds the ball (the
// same answer in any order; a refusal comes sooner worst first).
double Optimiser::ball_min_moved(const Vec3& x, double floor) const {
    const double ceiling = deg_to_cos(floor);
    double worst = -1.0;
    const bool ordered = ball_order_.size() == ball_.size();
    for (std::size_t k = 0; k < ball_.size(); ++k) {
        const auto& [t, iv] = ball_[ordered ? ball_order_[k] : k];
        const double c = cos_moved(tets_[static_cast<std::size_t>(t)], iv, x);
        if (!(c < ceiling)) {
            return -kInf;
        }
        worst = std::max(worst, c);
    }
    for (const auto& [t, iv] : ball_) {
        if (!positive_moved(tets_[static_cast<std::size_t>(t)], iv, x)) {
            return -kInf;
        }
    }
    return cos_to_deg(worst);
}

// Steepest ascent of the smallest quality of the ball (a non-smooth maximin problem): the point
// of the convex hull of the gradients of the nearly worst tets that is closest to the origin
// [Freitag & Ollivier-Gooch], found with Gilbert's algorithm. False at a stationary point.
bool Optimiser::ascent_direction(const Vec3& x, double current_min, double h, Vec3& dir) const {
    constexpr std::size_t kMaxActive = 16;
    std::array<Vec3, kMaxActive> grads;
    std::size_t n = 0;
    for (const auto& [t, iv] : ball_) {
        const auto ts = static_cast<std::size_t>(t);
        if (q_[ts] > current_min + kActiveBandDeg || n == kMaxActive) {
            continue;
        }
        Vec3 g(0.0, 0.0, 0.0);
        for (int k = 0; k < 3; ++k) {
            Vec3 plus = x;
            Vec3 minus = x;
            plus[k] += h;
            minus[k] -= h;
            g[k] = (quality_moved(tets_[ts], iv, plus) - quality_moved(tets_[ts], iv, minus)) /
                   (2.0 * h);
        }
        grads[n++] = g;
    }
    if (n == 0) {
        return false;
    }
    Vec3 d = grads[0];
    for (std::size_t i = 1; i < n; ++i) {
        if (grads[i].sqrnorm() < d.sqrnorm()) {
            d = grads[i];
        }
    }
    for (int it = 0; it < 64; ++it) {
        std::size_t best = 0;
        for (std::size_t i = 1; i < n; ++i) {
            if (OpenMesh::dot(d, grads[i]) < OpenMesh::dot(d, grads[best])) {
                best = i;
            }
        }
        const Vec3 step = grads[best] - d;
        const double gap = -OpenMesh::dot(d, step);
        if (gap <= 1e-12 * d.sqrnorm() || step.sqrnorm() == 0.0) {
            break;
        }
        d += std::min(1.0, gap / step.sqrnorm()) * step;
    }
    if (!(d.norm() > 1e-9)) {
        return false;
    }
    dir = d / d.norm();
    return true;
}

bool Optimiser::smooth_point(int v) {
    collect_ball(v);
    order_ball();
    const auto vs = static_cast<std::size_t>(v);
    Vec3 x = pts_[vs];
    double cur = kInf;
    for (const auto& tv : ball_) {
        cur = std::min(cur, q_[static_cast<std::size_t>(tv.first)]);
    }
    Vec3 centroid(0.0, 0.0, 0.0);
    for (int w : link_) {
        centroid += pts_[static_cast<std::size_t>(w)];
    }
    centroid /= static_cast<double>(link_.size());
    double scale = 0.0;
    for (int w : link_) {
        scale += (pts_[static_cast<std::size_t>(w)] - x).norm();
    }
    scale /= static_cast<double>(link_.size());
    if (!(scale > 0.0)) {
        return false;
    }
    bool moved = false;
    for (int it = 0; it < kSmoothIterations; ++it) {
        double best_q = cur + params_.min_gain_deg;
        Vec3 best_x = x;
        bool found = false;
        auto consider = [&](const Vec3& y) {
            const double q = ball_min_moved(y, best_q);
            if (q > best_q) {
                best_q = q;
                best_x = y;
                found = true;
                return true;
            }
            return false;
        };
        // Damped Laplacian moves: cheap and often enough for a point that strayed.
        for (double s : {1.0, 0.5, 0.25}) {
            consider(x + s * (centroid - x));
        }
        Vec3 dir;
        if (ascent_direction(x, cur, 1e-6 * scale, dir)) {
            // Backtracking from a quarter of the star's size, on while shorter steps do better.
            double alpha = 0.25 * scale;
            bool hit = false;
            for (int k = 0; k < 10; ++k, alpha *= 0.5) {
                const bool better = consider(x + alpha * dir);
                if (hit && !better) {
                    break;
                }
                hit = hit || better;
            }
        }
        if (!found) {
            break;
        }
        x = best_x;
        pts_[vs] = x;
        cur = kInf;
        for (const auto& [t, iv] : ball_) {
            const auto ts = static_cast<std::size_t>(t);
            q_[ts] = quality(tets_[ts]);
            cur = std::min(cur, q_[ts]);
        }
        order_ball();
        ++report_.moves;
        moved = true;
    }
    return moved;
}

std::size_t Optimiser::smooth_pass() {
    // The free points of bad tets, worst tet first (ties by index: deterministic).
    std::vector<std::pair<double, int>> order;
    std::vector<double> key(pts_.size(), kInf);
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (dead_[t] || !(q_[t] < params_.target_dihedral_deg)) {
            continue;
        }
        for (int v : tets_[t]) {
            const auto vs = static_cast<std::size_t>(v);
            if (movable_[vs]) {
                key[vs] = std::min(key[vs], q_[t]);
            }
        }
    }
    for (std::size_t v = 0; v < pts_.size(); ++v) {
        if (key[v] < kInf) {
            order.emplace_back(key[v], static_cast<int>(v));
        }
    }
    std::sort(order.begin(), order.end());
    std::size_t moved = 0;
    for (const auto& [k, v] : order) {
        moved += smooth_point(v) ? 1 : 0;
    }
    return moved;
}

// ---------------------------------------------------------------------------------------------
// Insertion

// The tets around edge e of tet t when the edge can be split: not an edge of a fixed face,
// inside the mesh (the ring closes), all in one region, at most kMaxRing of them. old_min gets
// their smallest quality.
bool Optimiser::edge_ring(
    int t, int e, std::array<int, kMaxRing>& ring_tets, int& n, double& old_min) const {
    const auto ts = static_cast<std::size_t>(t);
    const Tet& c = tets_[ts];
    const int* ed = kEdges[e];
    const int a = c[static_cast<std::size_t>(ed[0])];
    const int b = c[static_cast<std::size_t>(ed[1])];
    if (is_fixed_edge(a, b)) {
        return false;
    }
    const int region = region_[ts];
    int cur = t;
    int x = c[static_cast<std::size_t>(ed[2])];
    n = 0;
    old_min = kInf;
    for (;;) {
        if (n == kMaxRing) {
            return false;
        }
        const auto cs = static_cast<std::size_t>(cur);
        if (region_[cs] != region) {
            return false;
        }
        ring_tets[static_cast<std::size_t>(n++)] = cur;
        old_min = std::min(old_min, q_[cs]);
        const int ix = index_in(cur, x);
        if ((fixed_mask_[cs] >> ix) & 1u) {
            return false;
        }
        const int nb = adj_[cs][static_cast<std::size_t>(ix)];
        if (nb == kNone) {
            return false;
        }
        // The next tet is (a, b, y, z) across the face (a, b, y) opposite x.
        const int y =
            tets_[cs][static_cast<std::size_t>(6 - ix - index_in(cur, a) - index_in(cur, b))];
        cur = nb >> 2;
        x = y;
        if (cur == t) {
            break;
        }
    }
    return n >= 3;
}

// Splits the edge (a, b) with the ring `ring_tets` at a new point, appended to the points, at
// `pos`: every tet (.., a, .., b, ..) becomes the two with b, resp. a, replaced by the new point.
// Unless `keep`, the new point is then placed by smoothing, `pos` gets its final position and the
// split is undone. Returns the smallest quality of the new tets, or -inf when one would not be
// positively oriented (nothing changed then).
double Optimiser::split_edge(int a,
                             int b,
                             const std::array<int, kMaxRing>& ring_tets,
                             int n,
                             Vec3& pos,
                             bool keep,
                             Operation::Kind kind) {
    const int m = push_point(pos, target_ ? spacing(a, b) : 0.0);
    Operation op;
    op.kind = keep ? kind : Operation::Kind::undo;
    op.old_count = n;
    op.new_count = 2 * n;
    for (int k = 0; k < n; ++k) {
        const int t = ring_tets[static_cast<std::size_t>(k)];
        const Tet& c = tets_[static_cast<std::size_t>(t)];
        Tet c1 = c;
        Tet c2 = c;
        c1[static_cast<std::size_t>(index_in(t, b))] = m;
        c2[static_cast<std::size_t>(index_in(t, a))] = m;
        if (!positive(c1) || !positive(c2)) {
            pop_point();
            return -kInf;
        }
        op.old_tets[static_cast<std::size_t>(k)] = t;
        op.new_tets[static_cast<std::size_t>(2 * k)] = c1;
        op.new_tets[static_cast<std::size_t>(2 * k + 1)] = c2;
    }
    return split_at(op, m, pos, keep);
}

// Appends a free point (no tet yet) with its target spacing.
int Optimiser::push_point(const Vec3& pos, double target) {
    const int m = static_cast<int>(pts_.size());
    pts_.push_back(pos);
    movable_.push_back(1);
    vert_tet_.push_back(kNone);
    point_mark_.push_back(0);
    if (target_) {
        target_->push_back(target);
    }
    return m;
}

void Optimiser::pop_point() {
    pts_.pop_back();
    movable_.pop_back();
    vert_tet_.pop_back();
    point_mark_.pop_back();
    if (target_) {
        target_->pop_back();
    }
}

// Applies the split `op` that makes the new point m. Unless `keep`, m is then placed by
// smoothing, `pos` gets its place, the split is undone (the old tets back in their slots) and
// m dropped. Returns the smallest quality of the new tets; `poor`, when given, gets the number of
// them below kPoorDeg added.
double Optimiser::split_at(const Operation& op, int m, Vec3& pos, bool keep, int* poor) {
    Operation undo;
    undo.kind = Operation::Kind::undo;
    undo.old_count = op.new_count;
    undo.new_count = op.old_count;
    for (int k = 0; k < op.old_count; ++k) {
        undo.new_tets[static_cast<std::size_t>(k)] =
            tets_[static_cast<std::size_t>(op.old_tets[static_cast<std::size_t>(k)])];
    }
    const Slots slots = apply(op);
    if (!keep) {
        const std::size_t moves = report_.moves;
        for (int r = 0; r < kSplitSmoothCalls && params_.smoothing; ++r) {
            if (!smooth_point(m)) {
                break;
            }
        }
        report_.moves = moves;
        pos = pts_[static_cast<std::size_t>(m)];
    }
    double worst = kInf;
    for (int k = 0; k < op.new_count; ++k) {
        const double q = q_[static_cast<std::size_t>(slots[static_cast<std::size_t>(k)])];
        worst = std::min(worst, q);
        if (poor && q < kPoorDeg) {
            ++*poor;
        }
    }
    if (!keep) {
        std::copy(slots.begin(), slots.begin() + op.new_count, undo.old_tets.begin());
        apply(undo);
        pop_point();
    }
    return worst;
}

// Splits face i of tet t and the tet u across it at a new point, appended to the points, at
// `pos` (on the face): the two tets become the six that join the point to the other faces of
// the two. As split_edge: unless `keep`, the point is placed by smoothing (off the face, into
// whichever side gives the better tets), `pos` gets its place and the split is undone. For a bad
// tet whose six edges all lie on fixed faces (no edge to split, no point to move, e.g. in a
// corner of three surface faces): the new point fills the corner from the free face. Returns
// the smallest quality of the new tets, or -inf when the face cannot be split (fixed, on the
// boundary, between regions) or a new tet would not be positively oriented.
double Optimiser::split_face(int t, int i, Vec3& pos, bool keep) {
    const auto ts = static_cast<std::size_t>(t);
    const int nb = adj_[ts][static_cast<std::size_t>(i)];
    if (nb == kNone || ((fixed_mask_[ts] >> i) & 1u)) {
        return -kInf;
    }
    const int u = nb >> 2;
    const int j = nb & 3;
    const auto us = static_cast<std::size_t>(u);
    if (region_[us] != region_[ts]) {
        return -kInf;
    }
    const Tet ct = tets_[ts];
    const Tet cu = tets_[us];
    const int* f = kFaceOrder[i];
    const int fa = ct[static_cast<std::size_t>(f[0])];
    const int fb = ct[static_cast<std::size_t>(f[1])];
    const int fc = ct[static_cast<std::size_t>(f[2])];
    const int m = push_point(
        pos, target_ ? (spacing(fa, fb) + spacing(fb, fc) + spacing(fc, fa)) / 3.0 : 0.0);
    Operation op;
    op.kind = keep ? Operation::Kind::split : Operation::Kind::undo;
    op.old_count = 2;
    op.old_tets[0] = t;
    op.old_tets[1] = u;
    for (const auto& [c, skip] : {std::pair{ct, i}, std::pair{cu, j}}) {
        for (int k = 0; k < 4; ++k) {
            if (k == skip) {
                continue;
            }
            Tet n = c;
            n[static_cast<std::size_t>(k)] = m;
            if (!positive(n)) {
                pop_point();
                return -kInf;
            }
            op.new_tets[static_cast<std::size_t>(op.new_count++)] = n;
        }
    }
    return split_at(op, m, pos, keep);
}

// Whether x lies inside the circumsphere of the tet (a, b, c, d) (floating point: it only picks
// the tets a cavity insertion tries to replace; what is then built is checked exactly).
bool in_circumsphere(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const Vec3& x) {
    const Vec3 u = b - a, v = c - a, w = d - a;
    const double det = OpenMesh::dot(u, OpenMesh::cross(v, w));
    if (!(std::abs(det) > 0.0)) {
        return false;
    }
    const Vec3 centre =
        a + (u.sqrnorm() * OpenMesh::cross(v, w) + v.sqrnorm() * OpenMesh::cross(w, u) +
             w.sqrnorm() * OpenMesh::cross(u, v)) /
                (2.0 * det);
    return (x - centre).sqrnorm() < (a - centre).sqrnorm();
}

// Where a cavity insertion tries a new point for the bad tet t: its centroid, and around the
// midpoint of each of its edges, points off the edge by 0.4, 0.8 and 1.6 times the tet's
// shortest edge in eight directions across it. (A tet on a needle of the surface, whose short
// edge is fixed, needs an apex near that edge; no edge split or smoothing of its own points
// gives one.)
void Optimiser::cavity_candidates(int t, std::vector<Vec3>& out) const {
    out.clear();
    const Tet& c = tets_[static_cast<std::size_t>(t)];
    std::array<Vec3, 4> p;
    for (int k = 0; k < 4; ++k) {
        p[static_cast<std::size_t>(k)] =
            pts_[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])];
    }
    auto corner = [&](int e, int k) -> const Vec3& {
        return p[static_cast<std::size_t>(kEdges[e][k])];
    };
    out.push_back((p[0] + p[1] + p[2] + p[3]) / 4.0);
    double shortest = kInf;
    for (int e = 0; e < 6; ++e) {
        shortest = std::min(shortest, (corner(e, 0) - corner(e, 1)).norm());
    }
    if (!(shortest > 0.0)) {
        return;
    }
    for (int e = 0; e < 6; ++e) {
        const Vec3 mid = 0.5 * (corner(e, 0) + corner(e, 1));
        const Vec3 axis = (corner(e, 1) - corner(e, 0)).normalized();
        // Unit vectors across the edge, the first towards the tet's other two points.
        Vec3 u = 0.5 * (corner(e, 2) + corner(e, 3)) - mid;
        u -= OpenMesh::dot(u, axis) * axis;
        if (!(u.norm() > 1e-12 * shortest)) {
            continue;
        }
        u.normalize();
        const Vec3 v = OpenMesh::cross(axis, u);
        for (const double r : {0.4, 0.8, 1.6}) {
            for (int k = 0; k < 8; ++k) {
                const double phi = k * std::numbers::pi / 4.0;
                out.push_back(mid + r * shortest * (std::cos(phi) * u + std::sin(phi) * v));
            }
        }
    }
}

// Replaces the tets around `seed` (the bad tet t and those of its region reached from it across
// free faces whose circumspheres hold `seed`) by the tets joining a new point at `pos` to the
// cavity's boundary faces, as a Delaunay insertion does. As split_edge: unless `keep`, the point
// is placed by smoothing, `pos` gets its place and the insertion is undone (the same seed then
// keeps it there). `old_min` gets the cavity's worst tet, `gained` (from 0) the new tets below
// kPoorDeg less the old ones. Returns the smallest quality of the new tets, or -inf when the
// cavity is not star-shaped from `pos` (exact orientations), would hide a fixed face or a point, or
// is too big.
double Optimiser::insert_in_cavity(
    int t, const Vec3& seed, Vec3& pos, bool keep, double& old_min, int& gained) {
    const int region = region_[static_cast<std::size_t>(t)];
    if (++mark_round_ == 0) {
        std::fill(mark_.begin(), mark_.end(), 0);
        mark_round_ = 1;
    }
    std::array<int, kMaxCavity> cav{};
    int n = 0;
    cav[static_cast<std::size_t>(n++)] = t;
    mark_[static_cast<std::size_t>(t)] = mark_round_;
    for (int k = 0; k < n; ++k) {
        const auto cs = static_cast<std::size_t>(cav[static_cast<std::size_t>(k)]);
        for (int i = 0; i < 4; ++i) {
            const int nb = adj_[cs][static_cast<std::size_t>(i)];
            if (nb == kNone || ((fixed_mask_[cs] >> i) & 1u)) {
                continue;
            }
            const auto us = static_cast<std::size_t>(nb >> 2);
            if (mark_[us] == mark_round_ || region_[us] != region) {
                continue;
            }
            const Tet& c = tets_[us];
            if (!in_circumsphere(pts_[static_cast<std::size_t>(c[0])],
                                 pts_[static_cast<std::size_t>(c[1])],
                                 pts_[static_cast<std::size_t>(c[2])],
                                 pts_[static_cast<std::size_t>(c[3])], seed)) {
                continue;
            }
            if (n == kMaxCavity) {
                return -kInf;
            }
            mark_[us] = mark_round_;
            cav[static_cast<std::size_t>(n++)] = static_cast<int>(us);
        }
    }
    Operation op;
    op.kind = keep ? Operation::Kind::split : Operation::Kind::undo;
    op.old_count = n;
    old_min = kInf;
    double target = 0.0;
    const int m = push_point(pos, 0.0);
    for (int k = 0; k < n; ++k) {
        const int ct = cav[static_cast<std::size_t>(k)];
        const auto cs = static_cast<std::size_t>(ct);
        op.old_tets[static_cast<std::size_t>(k)] = ct;
        old_min = std::min(old_min, q_[cs]);
        gained -= q_[cs] < kPoorDeg ? 1 : 0;
        for (int i = 0; i < 4; ++i) {
            const int nb = adj_[cs][static_cast<std::size_t>(i)];
            const bool inside =
                nb != kNone && mark_[static_cast<std::size_t>(nb >> 2)] == mark_round_;
            if (inside) {
                if ((fixed_mask_[cs] >> i) & 1u) {  // a fixed face between two cavity tets
                    pop_point();
                    return -kInf;
                }
                continue;
            }
            if (op.new_count == kMaxOpTets) {
                pop_point();
                return -kInf;
            }
            Tet c = tets_[cs];
            c[static_cast<std::size_t>(i)] = m;
            if (!positive(c)) {
                pop_point();
                return -kInf;
            }
            op.new_tets[static_cast<std::size_t>(op.new_count++)] = c;
        }
    }
    // Every point of the cavity stays a corner of a new tet (none is inside it).
    for (int k = 0; k < n; ++k) {
        for (const int v : tets_[static_cast<std::size_t>(cav[static_cast<std::size_t>(k)])]) {
            bool kept = false;
            for (int j = 0; j < op.new_count && !kept; ++j) {
                const Tet& c = op.new_tets[static_cast<std::size_t>(j)];
                kept = c[0] == v || c[1] == v || c[2] == v || c[3] == v;
            }
            if (!kept) {
                pop_point();
                return -kInf;
            }
            if (target_) {
                target += (*target_)[static_cast<std::size_t>(v)];
            }
        }
    }
    if (target_) {
        (*target_)[static_cast<std::size_t>(m)] = target / (4.0 * n);
    }
    return split_at(op, m, pos, keep, &gained);
}

// The cavity insertion at the best of cavity_candidates(t): among those whose worst new tet beats
// the cavity's worst by min_gain_deg and that leave no more tets below kPoorDeg than
// there were, the one with the best worst new tet.
bool Optimiser::insert_best_cavity(int t) {
    double best_q = -kInf;
    Vec3 best_seed(0.0, 0.0, 0.0), best_pos(0.0, 0.0, 0.0);
    cavity_candidates(t, candidates_);
    for (const Vec3& seed : candidates_) {
        double old_min = kInf;
        int gained = 0;
        Vec3 pos = seed;
        const double q = insert_in_cavity(t, seed, pos, false, old_min, gained);
        if (q > old_min + params_.min_gain_deg - relax_ && (relax_ > 0.0 || gained <= 0) &&
            q > best_q) {
            best_q = q;
            best_seed = seed;
            best_pos = pos;
        }
    }
    double old_min = kInf;
    int gained = 0;
    if (best_q == -kInf ||
        insert_in_cavity(t, best_seed, best_pos, true, old_min, gained) == -kInf) {
        return false;
    }
    ++report_.cavity_insertions;
    return true;
}

// For each tet below kCavityBelowDeg, worst first (at most kCavityMost of them, or a share of
// the tets): insert_best_cavity().
std::size_t Optimiser::cavity_pass() {
    std::vector<std::pair<double, int>> items;
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (!dead_[t] && q_[t] < kCavityBelowDeg) {
            items.emplace_back(q_[t], static_cast<int>(t));
        }
    }
    std::sort(items.begin(), items.end());
    // The worst kCavityMost at most (or a share of the tets): where tens of thousands of tets
    // are flat because the layer is far thinner than the spacing, trying them all took minutes
    // for nothing (Drogon at 100 m, every region refined: 261 s, and 16 s with this bound, for
    // fewer tets below 30 deg). Elsewhere no pass had more than 137 (a Claudius layer; 0-59 on
    // the issue-18 surfaces and RING at 200-400 m), so nothing else changes.
    const std::size_t most = std::max(kCavityMost, tets_.size() / kCavityShare);
    if (items.size() > most) items.resize(most);
    std::size_t done = 0;
    for (const auto& [q, t] : items) {
        // A tet an earlier insertion of this pass replaced has a new quality in its slot.
        if (!dead_[static_cast<std::size_t>(t)] &&
            q_[static_cast<std::size_t>(t)] < kCavityBelowDeg && insert_best_cavity(t)) {
            ++done;
        }
    }
    return done;
}

// Rounds of cavity_pass(), each followed by the sweeps, until one changes nothing.
void Optimiser::cavity_rounds() {
    for (int round = 0; round < kInsertionRounds; ++round) {
        if (cavity_pass() == 0) {
            break;
        }
        sweeps();
    }
}

// The qualities of the live tets below kCavityBelowDeg, worst first.
std::vector<double> Optimiser::poor_profile() const {
    std::vector<double> q;
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (!dead_[t] && q_[t] < kCavityBelowDeg) {
            q.push_back(q_[t]);
        }
    }
    std::sort(q.begin(), q.end());
    return q;
}

// Whether profile a is better than b: at the first place where they differ, a's tet is the
// better one, or (all equal as far as the shorter goes) a has fewer tets.
bool better_profile(const std::vector<double>& a, const std::vector<double>& b) {
    const std::size_t n = std::min(a.size(), b.size());
    for (std::size_t i = 0; i < n; ++i) {
        if (a[i] != b[i]) {
            return a[i] > b[i];
        }
    }
    return a.size() < b.size();
}

// What the cavity stage changes, to put back.
struct Optimiser::Snapshot {
    std::vector<Vec3> pts;
    std::vector<Tet> tets;
    std::vector<int> region;
    std::vector<Tet> adj;
    std::vector<std::uint8_t> fixed_mask;
    std::vector<double> q;
    std::vector<std::uint32_t> stamp;
    std::vector<std::uint8_t> dead;
    std::vector<int> free_slots;
    std::vector<int> vert_tet;
    std::vector<std::uint8_t> movable;
    std::vector<double> target;
    std::vector<int> removed;
    TetOptimiseReport report;
};

// Copies the state a snapshot holds, into it or back out of it: one list for both ways.
void Optimiser::transfer(Snapshot& s, bool into_snapshot) {
    auto copy = [into_snapshot](auto& kept, auto& live) {
        if (into_snapshot) {
            kept = live;
        } else {
            live = kept;
        }
    };
    copy(s.pts, pts_);
    copy(s.tets, tets_);
    copy(s.region, region_);
    copy(s.adj, adj_);
    copy(s.fixed_mask, fixed_mask_);
    copy(s.q, q_);
    copy(s.stamp, stamp_);
    copy(s.dead, dead_);
    copy(s.free_slots, free_slots_);
    copy(s.vert_tet, vert_tet_);
    copy(s.movable, movable_);
    if (target_) {
        copy(s.target, *target_);
    }
    copy(s.removed, removed_);
    copy(s.report, report_);
}

void Optimiser::restore(Snapshot& s) {
    transfer(s, false);
    // Scratch marks, per tet and per point (one round counter): sized again, none set.
    mark_.assign(tets_.size(), 0);
    point_mark_.assign(pts_.size(), 0);
    mark_round_ = 0;
}

// For each tet below the target, worst first: the split of one of its edges (with the new point
// placed by smoothing) whose worst new tet is best, when that beats the worst tet around the
// edge by min_gain_deg.
std::size_t Optimiser::insertion_pass() {
    struct Item {
        double q;
        int t;
        std::uint32_t stamp;
        bool operator<(const Item& o) const { return q != o.q ? q < o.q : t < o.t; }
    };
    std::vector<Item> items;
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (!dead_[t] && q_[t] < params_.target_dihedral_deg) {
            items.push_back({q_[t], static_cast<int>(t), stamp_[t]});
        }
    }
    std::sort(items.begin(), items.end());
    std::size_t done = 0;
    for (const Item& item : items) {
        const auto ts = static_cast<std::size_t>(item.t);
        if (dead_[ts] || stamp_[ts] != item.stamp) {
            continue;
        }
        double best_q = -kInf;
        int best_a = kNone;
        int best_b = kNone;
        Vec3 best_pos(0.0, 0.0, 0.0);
        std::array<int, kMaxRing> best_ring{};
        int best_n = 0;
        for (int e = 0; e < 6; ++e) {
            std::array<int, kMaxRing> ring{};
            int n = 0;
            double old_min = kInf;
            if (!edge_ring(item.t, e, ring, n, old_min)) {
                continue;
            }
            const Tet c = tets_[ts];
            const int a = c[static_cast<std::size_t>(kEdges[e][0])];
            const int b = c[static_cast<std::size_t>(kEdges[e][1])];
            Vec3 pos =
                0.5 * (pts_[static_cast<std::size_t>(a)] + pts_[static_cast<std::size_t>(b)]);
            const double q = split_edge(a, b, ring, n, pos, false);
            if (q > old_min + params_.min_gain_deg && q > best_q) {
                best_q = q;
                best_a = a;
                best_b = b;
                best_pos = pos;
                best_ring = ring;
                best_n = n;
            }
        }
        if (best_a == kNone) {
            // No edge split helps (all six edges on fixed faces, say): a face split may.
            int best_face = kNone;
            for (int i = 0; i < 4; ++i) {
                const int nb = adj_[ts][static_cast<std::size_t>(i)];
                if (nb == kNone) {
                    continue;
                }
                const double old_min = std::min(q_[ts], q_[static_cast<std::size_t>(nb >> 2)]);
                const Tet c = tets_[ts];
                const int* f = kFaceOrder[i];
                Vec3 pos = (pts_[static_cast<std::size_t>(c[static_cast<std::size_t>(f[0])])] +
                            pts_[static_cast<std::size_t>(c[static_cast<std::size_t>(f[1])])] +
                            pts_[static_cast<std::size_t>(c[static_cast<std::size_t>(f[2])])]) /
                           3.0;
                const double q = split_face(item.t, i, pos, false);
                if (q > old_min + params_.min_gain_deg && q > best_q) {
                    best_q = q;
                    best_face = i;
                    best_pos = pos;
                }
            }
            if (best_face == kNone) {
                continue;
            }
            // An undone trial puts both tets back into their slots.
            split_face(item.t, best_face, best_pos, true);
            ++done;
            continue;
        }
        // An undone trial puts the ring's tets back into their slots: best_ring still holds.
        split_edge(best_a, best_b, best_ring, best_n, best_pos, true);
        ++done;
    }
    return done;
}

// ---------------------------------------------------------------------------------------------
// Size adaptation

// The index (into kEdges) of the edge (a, b) in the live tet t, or kNone when t has no such edge.
int Optimiser::tet_edge(int t, int a, int b) const {
    if (!alive(t)) {
        return kNone;
    }
    const Tet& c = tets_[static_cast<std::size_t>(t)];
    for (int e = 0; e < 6; ++e) {
        const int x = c[static_cast<std::size_t>(kEdges[e][0])];
        const int y = c[static_cast<std::size_t>(kEdges[e][1])];
        if ((x == a && y == b) || (x == b && y == a)) {
            return e;
        }
    }
    return kNone;
}

// Splits edge e of tet t at its midpoint when the edge can be split (edge_ring) and no new tet
// would be inverted or below min(the ring's worst, size_floor_deg).
bool Optimiser::try_size_split(int t, int e) {
    const Tet c = tets_[static_cast<std::size_t>(t)];
    std::array<int, kMaxRing> ring{};
    int n = 0;
    double old_min = kInf;
    if (!edge_ring(t, e, ring, n, old_min)) {
        return false;
    }
    const int ea = c[static_cast<std::size_t>(kEdges[e][0])];
    const int eb = c[static_cast<std::size_t>(kEdges[e][1])];
    Vec3 pos = 0.5 * (pts_[static_cast<std::size_t>(ea)] + pts_[static_cast<std::size_t>(eb)]);
    const double ceiling = deg_to_cos(std::min(old_min, floor_));
    for (int k = 0; k < n; ++k) {
        const int r = ring[static_cast<std::size_t>(k)];
        const Tet& rt = tets_[static_cast<std::size_t>(r)];
        for (const int moved : {index_in(r, ea), index_in(r, eb)}) {
            if (!(cos_moved(rt, moved, pos) <= ceiling) || !positive_moved(rt, moved, pos)) {
                return false;
            }
        }
    }
    split_edge(ea, eb, ring, n, pos, true, Operation::Kind::size_split);
    return true;
}

// The smallest quality of the tets that collapsing the free point v onto w (along their edge)
// leaves: the tets around v without w, with v moved to w; -inf when the collapse is not allowed:
// one of them inverted (which also keeps the mesh conforming: the cone from w over the ball's
// boundary fills the ball exactly when all its tets are positive), below min(the ball's worst,
// size_floor_deg), or with a new edge longer than kCollapseMaxLength of the target. Leaves the
// ball of v in ball_.
double Optimiser::collapse_quality(int v, int w) {
    collect_ball(v);
    if (ball_.size() > static_cast<std::size_t>(kMaxOpTets) ||
        std::find(link_.begin(), link_.end(), w) == link_.end()) {
        return -kInf;
    }
    double old_min = kInf;
    for (const auto& tv : ball_) {
        old_min = std::min(old_min, q_[static_cast<std::size_t>(tv.first)]);
    }
    const Vec3 pw = pts_[static_cast<std::size_t>(w)];
    for (int x : link_) {
        if (x != w &&
            (pw - pts_[static_cast<std::size_t>(x)]).norm() > kCollapseMaxLength * spacing(w, x)) {
            return -kInf;
        }
    }
    const double ceiling = deg_to_cos(std::min(old_min, floor_));
    double worst = -1.0;
    for (const auto& [t, iv] : ball_) {
        if (index_in(t, w) != kNone) {
            continue;
        }
        const double c = cos_moved(tets_[static_cast<std::size_t>(t)], iv, pw);
        if (!(c <= ceiling)) {
            return -kInf;
        }
        worst = std::max(worst, c);
    }
    for (const auto& [t, iv] : ball_) {
        if (index_in(t, w) == kNone &&
            !positive_moved(tets_[static_cast<std::size_t>(t)], iv, pw)) {
            return -kInf;
        }
    }
    return cos_to_deg(worst);
}

// Removes a free end of the short edge (a, b) by collapsing it onto the other end, the one of
// the two ways (when both ends are free) that leaves the better worst tet.
bool Optimiser::try_collapse(int a, int b) {
    double best_q = -kInf;
    int v = kNone;
    int last = kNone;  // whose ball ball_ holds
    for (const auto& [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
        if (!movable_[static_cast<std::size_t>(from)] || from <= pinned_) {
            continue;
        }
        const double q = collapse_quality(from, to);
        last = from;
        if (q > best_q) {
            best_q = q;
            v = from;
        }
    }
    if (v == kNone) {
        return false;
    }
    const int w = v == a ? b : a;
    if (last != v && collapse_quality(v, w) != best_q) {
        throw InvariantViolation("collapse of point " + std::to_string(v) + " is not repeatable");
    }
    Operation op;
    op.kind = Operation::Kind::collapse;
    for (const auto& [t, iv] : ball_) {
        op.old_tets[static_cast<std::size_t>(op.old_count++)] = t;
        if (index_in(t, w) == kNone) {
            Tet c = tets_[static_cast<std::size_t>(t)];
            c[static_cast<std::size_t>(iv)] = w;
            op.new_tets[static_cast<std::size_t>(op.new_count++)] = c;
        }
    }
    apply(op);
    movable_[static_cast<std::size_t>(v)] = 0;
    vert_tet_[static_cast<std::size_t>(v)] = kNone;
    removed_.push_back(v);
    return true;
}

// Removes the short interior edge (a, b) of tet t by the edge removal flip (its ring
// retriangulated) when no new tet falls below min(the ring's worst, floor_) and no new edge is
// longer than sqrt(2) of the target: the way to shorten nothing, but lose an edge between two
// fixed points.
bool Optimiser::try_size_removal(int t, int e) {
    const Tet& c = tets_[static_cast<std::size_t>(t)];
    const int a = c[static_cast<std::size_t>(kEdges[e][0])];
    const int b = c[static_cast<std::size_t>(kEdges[e][1])];
    Operation best;
    consider_edge_removal(t, e, best, floor_);
    if (best.kind == Operation::Kind::none) {
        return false;
    }
    for (int k = 0; k < best.new_count; ++k) {
        const Tet& n = best.new_tets[static_cast<std::size_t>(k)];
        for (const int* ed : kEdges) {
            const int p = n[static_cast<std::size_t>(ed[0])];
            const int q = n[static_cast<std::size_t>(ed[1])];
            if (p != a && p != b && q != a && q != b &&
                relative_length(p, q) > std::numbers::sqrt2) {
                return false;
            }
        }
    }
    best.kind = Operation::Kind::size_removal;
    apply(best);
    return true;
}

// One round over the edges of `tets`: the long ones split, longest first, then the short ones
// collapsed, shortest first (ties by their points' indices: deterministic). Returns the number
// of changes.
std::size_t Optimiser::size_pass(const std::vector<int>& tets) {
    struct Candidate {
        double r;  // length / target
        int a, b, t;
    };
    // The edges out of the band that an operation could change, once each (the first tet
    // holding them).
    std::vector<Candidate> longer, shorter;
    for (const int ti : tets) {
        const auto t = static_cast<std::size_t>(ti);
        if (dead_[t]) {
            continue;
        }
        for (const int* ed : kEdges) {
            int a = tets_[t][static_cast<std::size_t>(ed[0])];
            int b = tets_[t][static_cast<std::size_t>(ed[1])];
            if (a > b) {
                std::swap(a, b);
            }
            const double r = relative_length(a, b);
            if (r > std::numbers::sqrt2) {
                longer.push_back({r, a, b, ti});
            } else if (r < 0.5 * std::numbers::sqrt2) {
                shorter.push_back({r, a, b, ti});
            }
        }
    }
    auto by_points = [](const Candidate& x, const Candidate& y) {
        return x.a != y.a ? x.a < y.a : (x.b != y.b ? x.b < y.b : x.t < y.t);
    };
    auto same_edge = [](const Candidate& x, const Candidate& y) {
        return x.a == y.a && x.b == y.b;
    };
    for (std::vector<Candidate>* list : {&longer, &shorter}) {
        std::sort(list->begin(), list->end(), by_points);
        list->erase(std::unique(list->begin(), list->end(), same_edge), list->end());
    }
    auto by_length = [](const Candidate& x, const Candidate& y) {
        return x.r != y.r ? x.r < y.r : (x.a != y.a ? x.a < y.a : x.b < y.b);
    };
    std::sort(longer.begin(), longer.end(),
              [&](const Candidate& x, const Candidate& y) { return by_length(y, x); });
    std::sort(shorter.begin(), shorter.end(), by_length);
    std::size_t done = 0;
    for (const Candidate& c : longer) {
        const int e = tet_edge(c.t, c.a, c.b);
        if (e != kNone && try_size_split(c.t, e)) {
            ++done;
        }
    }
    for (const Candidate& c : shorter) {
        if (vert_tet_[static_cast<std::size_t>(c.a)] == kNone ||
            vert_tet_[static_cast<std::size_t>(c.b)] == kNone) {
            continue;
        }
        if (try_collapse(c.a, c.b)) {
            ++done;
            continue;
        }
        const int e = tet_edge(c.t, c.a, c.b);
        if (e != kNone && try_size_removal(c.t, e)) {
            ++done;
        }
    }
    return done;
}

// Moves the free point v towards where its edges have the target length (each link point y
// pulls it to the point at the target distance from y, in its present direction: a spring
// relaxation), at the first of a full, a half and a quarter step that lowers the sum of the
// squared relative errors of its edges without taking an edge out of the band and keeps the
// ball positive and not below min(its worst tet, floor).
bool Optimiser::size_smooth_point(int v) {
    collect_ball(v);
    const auto vs = static_cast<std::size_t>(v);
    const Vec3 x = pts_[vs];
    auto energy = [&](const Vec3& y, int& outside) {
        double e = 0.0;
        outside = 0;
        for (int w : link_) {
            const double r = (y - pts_[static_cast<std::size_t>(w)]).norm() / spacing(v, w);
            e += (r - 1.0) * (r - 1.0);
            outside += out_of_band(r) ? 1 : 0;
        }
        return e;
    };
    int out0 = 0;
    const double e0 = energy(x, out0);
    if (out0 == 0) {
        return false;
    }
    Vec3 goal(0.0, 0.0, 0.0);
    for (int w : link_) {
        const Vec3& y = pts_[static_cast<std::size_t>(w)];
        const Vec3 d = x - y;
        const double l = d.norm();
        if (!(l > 0.0)) {
            return false;
        }
        goal += y + (spacing(v, w) / l) * d;
    }
    goal /= static_cast<double>(link_.size());
    double old_min = kInf;
    for (const auto& tv : ball_) {
        old_min = std::min(old_min, q_[static_cast<std::size_t>(tv.first)]);
    }
    const double lowest = std::min(old_min, floor_);
    for (const double step : {1.0, 0.5, 0.25}) {
        const Vec3 y = x + step * (goal - x);
        int out = 0;
        if (!(energy(y, out) < e0) || out > out0) {
            continue;
        }
        if (!(ball_min_moved(y, lowest) >= lowest)) {
            continue;
        }
        pts_[vs] = y;
        for (const auto& tv : ball_) {
            const auto ts = static_cast<std::size_t>(tv.first);
            q_[ts] = quality(tets_[ts]);
            if (track_) {
                touched_.push_back(tv.first);  // its edges changed length
            }
        }
        return true;
    }
    return false;
}

// One round of size smoothing over the free points with an edge out of the band in one of
// `tets` (or of the tets made since they were listed), in index order.
std::size_t Optimiser::size_smooth_pass(const std::vector<int>& tets) {
    std::vector<std::uint8_t> wanted(pts_.size(), 0);
    for (const std::vector<int>* list : {&tets, static_cast<const std::vector<int>*>(&touched_)}) {
        for (const int ti : *list) {
            const auto t = static_cast<std::size_t>(ti);
            if (dead_[t]) {
                continue;
            }
            for (const int* ed : kEdges) {
                const int a = tets_[t][static_cast<std::size_t>(ed[0])];
                const int b = tets_[t][static_cast<std::size_t>(ed[1])];
                const auto as = static_cast<std::size_t>(a);
                const auto bs = static_cast<std::size_t>(b);
                if ((movable_[as] && !wanted[as]) || (movable_[bs] && !wanted[bs])) {
                    const double r = relative_length(a, b);
                    if (out_of_band(r)) {
                        wanted[as] = movable_[as];
                        wanted[bs] = movable_[bs];
                    }
                }
            }
        }
    }
    std::size_t moved = 0;
    for (std::size_t v = 0; v < pts_.size(); ++v) {
        if (wanted[v] && size_smooth_point(static_cast<int>(v))) {
            ++moved;
        }
    }
    return moved;
}

// ---------------------------------------------------------------------------------------------
// Results

void Optimiser::check_result() const {
    std::size_t fixed_bits = 0;
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (dead_[t]) {
            continue;
        }
        const Tet& c = tets_[t];
        if (!positive(c)) {
            throw InvariantViolation("optimise_tets: tet slot " + std::to_string(t) +
                                     " is not positively oriented");
        }
        for (int i = 0; i < 4; ++i) {
            fixed_bits += (fixed_mask_[t] >> i) & 1u;
            const int nb = adj_[t][static_cast<std::size_t>(i)];
            if (nb == kNone) {
                continue;
            }
            const auto u = static_cast<std::size_t>(nb >> 2);
            const int* f = kFaceOrder[i];
            const int* g = kFaceOrder[nb & 3];
            const Tri mine =
                sorted_tri(c[static_cast<std::size_t>(f[0])], c[static_cast<std::size_t>(f[1])],
                           c[static_cast<std::size_t>(f[2])]);
            const Tri theirs = sorted_tri(tets_[u][static_cast<std::size_t>(g[0])],
                                          tets_[u][static_cast<std::size_t>(g[1])],
                                          tets_[u][static_cast<std::size_t>(g[2])]);
            if (dead_[u] ||
                adj_[u][static_cast<std::size_t>(nb & 3)] != static_cast<int>(4 * t) + i ||
                mine != theirs) {
                throw InvariantViolation("optimise_tets: tet slot " + std::to_string(t) +
                                         ", face " + tri_text(mine) + ": broken adjacency");
            }
        }
    }
    if (fixed_bits != fixed_face_bits_) {
        throw InvariantViolation("optimise_tets: " + std::to_string(fixed_face_bits_) +
                                 " fixed tet faces before, " + std::to_string(fixed_bits) +
                                 " after");
    }
}

void Optimiser::measure(double& min_deg, std::size_t& below) const {
    min_deg = tets_.empty() ? 0.0 : kInf;
    below = 0;
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (!dead_[t]) {
            min_deg = std::min(min_deg, q_[t]);
            below += q_[t] < params_.target_dihedral_deg ? 1 : 0;
        }
    }
}

void Optimiser::compact(VolumeMesh& vm) {
    std::vector<Tet> tets;
    std::vector<int> region;
    tets.reserve(tets_.size() - free_slots_.size());
    region.reserve(tets.capacity());
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        if (!dead_[t]) {
            tets.push_back(tets_[t]);
            region.push_back(region_[t]);
        }
    }
    vm.tets = std::move(tets);
    vm.tet_region = std::move(region);
    if (removed_.empty()) {
        return;
    }
    // Points removed by collapses leave; the later ones move down.
    std::vector<int> index(pts_.size(), 0);
    for (int v : removed_) {
        index[static_cast<std::size_t>(v)] = kNone;
    }
    std::size_t kept = 0;
    for (std::size_t v = 0; v < pts_.size(); ++v) {
        if (index[v] == kNone) {
            continue;
        }
        index[v] = static_cast<int>(kept);
        pts_[kept] = pts_[v];
        if (target_) {
            (*target_)[kept] = (*target_)[v];
        }
        ++kept;
    }
    pts_.resize(kept);
    if (target_) {
        target_->resize(kept);
    }
    for (Tet& c : vm.tets) {
        for (int& v : c) {
            v = index[static_cast<std::size_t>(v)];
            if (v == kNone) {
                throw InvariantViolation("optimise_tets: a tet uses a removed point");
            }
        }
    }
}

std::size_t Optimiser::sweeps() {
    std::size_t total = 0;
    for (int pass = 0; pass < params_.passes; ++pass) {
        std::size_t changes = 0;
        if (params_.flips) {
            changes += flip_pass();
        }
        if (params_.smoothing) {
            changes += smooth_pass();
        }
        if (changes == 0) {
            break;
        }
        total += changes;
    }
    return total;
}

// Keeps the live tets of the list, each once, in the order of their first appearance.
void Optimiser::live_once(std::vector<int>& tets) {
    if (++seen_round_ == 0) {
        std::fill(seen_.begin(), seen_.end(), 0);
        seen_round_ = 1;
    }
    seen_.resize(tets_.size(), 0);
    std::size_t kept = 0;
    for (const int t : tets) {
        const auto ts = static_cast<std::size_t>(t);
        if (!dead_[ts] && seen_[ts] != seen_round_) {
            seen_[ts] = seen_round_;
            tets[kept++] = t;
        }
    }
    tets.resize(kept);
}

// Rounds of splits, collapses, edge removals and size smoothing: the first over every tet, each
// further one over the tets the last one made or changed (no other edge has changed since).
void Optimiser::adapt_sizes(double floor) {
    floor_ = floor;
    track_ = true;
    touched_.clear();
    std::vector<int> active(tets_.size());
    for (std::size_t t = 0; t < tets_.size(); ++t) {
        active[t] = static_cast<int>(t);
    }
    live_once(active);
    for (int round = 0; round < params_.size_passes && !active.empty(); ++round) {
        std::size_t changes = size_pass(active);
        if (params_.smoothing) {
            changes += size_smooth_pass(active);
        }
        if (changes == 0) {
            break;
        }
        active.swap(touched_);
        touched_.clear();
        live_once(active);
    }
    track_ = false;
    touched_.clear();
}

void Optimiser::remove_slivers() {
    sweeps();
    if (params_.insertion && params_.passes > 0) {
        for (int round = 0; round < kInsertionRounds; ++round) {
            if (insertion_pass() == 0) {
                break;
            }
            sweeps();
        }
    }
}

TetOptimiseReport Optimiser::run() {
    measure(report_.min_dihedral_before, report_.below_target_before);
    const bool sizing = target_ && params_.sizing;
    // Sizes first, down to the floor; then the slivers; then sizes again, where that makes no
    // tet newly worse than the sliver target.
    if (sizing) {
        adapt_sizes(params_.size_floor_deg);
    }
    remove_slivers();
    if (sizing) {
        adapt_sizes(std::max(params_.size_floor_deg, params_.target_dihedral_deg));
        remove_slivers();
    }
    // Last, the tets still very poor (on needles of the surface, say) try new points with their
    // own cavities, each followed by the sweeps. Earlier, these insertions would steer the
    // splits and flips into worse local optima (RING A4 at 300 m: 10.0 deg instead of 11.9).
    if (params_.insertion && params_.cavities && params_.passes > 0) {
        // Two ways, the better kept: rounds that never lower the worst tet an insertion changes,
        // and rounds after a first one whose insertions may lower it by kCavityRelaxDeg (a tet
        // on a needle of the surface needs several new points near the needle's short edge, the
        // first of which alone makes nothing better). Better: the tets below kCavityBelowDeg,
        // worst first (better_profile); so the worst tet never gets worse.
        Snapshot start;
        const bool poor = !poor_profile().empty();
        if (poor) {
            save(start);
        }
        cavity_rounds();
        if (poor) {
            Snapshot strict;
            save(strict);
            const std::vector<double> strict_profile = poor_profile();
            restore(start);
            relax_ = kCavityRelaxDeg;
            const bool changed = cavity_pass() > 0;
            relax_ = 0.0;
            if (changed) {
                sweeps();
                cavity_rounds();
            }
            if (!changed || !better_profile(poor_profile(), strict_profile)) {
                restore(strict);
            }
        }
    }
    check_result();
    measure(report_.min_dihedral_after, report_.below_target_after);
    return report_;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parameters

const std::vector<ParamField<TetOptimiseParams>>& tet_optimise_fields() {
    static const std::vector<ParamField<TetOptimiseParams>> kFields = {
        {"target_dihedral_deg", &TetOptimiseParams::target_dihedral_deg,
         "tets with a smaller minimum dihedral angle are improved [deg], (0, 90]"},
        {"passes", &TetOptimiseParams::passes, "sweeps of flips and smoothing, >= 0"},
        {"flips", &TetOptimiseParams::flips, "2-3 flips and edge removal (3-2 and n-to-2n-4)"},
        {"smoothing", &TetOptimiseParams::smoothing, "move the free interior points"},
        {"max_edge_ring", &TetOptimiseParams::max_edge_ring,
         "edge removal considers edges with at most this many tets, 3..10"},
        {"min_gain_deg", &TetOptimiseParams::min_gain_deg,
         "smallest accepted gain of the worst changed tet's minimum dihedral angle [deg], "
         ">= 0"},
        {"insertion", &TetOptimiseParams::insertion,
         "split interior edges of the remaining bad tets at new free points"},
        {"cavities", &TetOptimiseParams::cavities,
         "with insertion, last: tets below 15 deg try a new point with its own (Delaunay) "
         "cavity"},
        {"sizing", &TetOptimiseParams::sizing,
         "with a target spacing: split long interior edges, collapse short ones"},
        {"size_passes", &TetOptimiseParams::size_passes,
         "rounds of splits and collapses at most, >= 0"},
        {"size_floor_deg", &TetOptimiseParams::size_floor_deg,
         "a split or collapse keeps its worst new tet above min(the worst it replaces, this) "
         "[deg], [0, 60]"},
        {"threads", &TetOptimiseParams::threads,
         "threads, each optimising one region at a time (0: one per core); the result is the "
         "same for any number, 0..64"},
    };
    return kFields;
}

nlohmann::ordered_json to_json(const TetOptimiseParams& p) {
    return params_to_json(p, tet_optimise_fields());
}

void validate(const TetOptimiseParams& p) {
    if (!(p.target_dihedral_deg > 0.0 && p.target_dihedral_deg <= 90.0)) {
        throw InvalidInput("target_dihedral_deg must be in (0, 90], not " +
                           std::to_string(p.target_dihedral_deg));
    }
    if (p.passes < 0 || p.passes > 1000) {
        throw InvalidInput("passes must be in [0, 1000], not " + std::to_string(p.passes));
    }
    if (p.max_edge_ring < 3 || p.max_edge_ring > kMaxRing) {
        throw InvalidInput("max_edge_ring must be in [3, " + std::to_string(kMaxRing) + "], not " +
                           std::to_string(p.max_edge_ring));
    }
    if (p.size_passes < 0 || p.size_passes > 100) {
        throw InvalidInput("size_passes must be in [0, 100], not " + std::to_string(p.size_passes));
    }
    if (!(p.size_floor_deg >= 0.0 && p.size_floor_deg <= 60.0)) {
        throw InvalidInput("size_floor_deg must be in [0, 60], not " +
                           std::to_string(p.size_floor_deg));
    }
    if (p.threads < 0 || p.threads > 64) {
        throw InvalidInput("threads must be in [0, 64], not " + std::to_string(p.threads));
    }
    if (!(p.min_gain_deg >= 0.0 && p.min_gain_deg <= 10.0)) {
        throw InvalidInput("min_gain_deg must be in [0, 10], not " +
                           std::to_string(p.min_gain_deg));
    }
}

namespace {

// The edges of `vm`'s tets against `target` (in the band: within [1/sqrt(2), sqrt(2)] of the mean
// of their ends' targets): how many, how many in the band, and apart (not counted)
// those between two points that `shared` marks, as (a, b, in band) in the numbering of `global`
// with a < b. A region's mesh sets apart the edges between points its tets share with other
// regions' tets: only those may be edges of two regions. Without `shared`, every edge counts.
struct BandCount {
    std::size_t edges = 0, inside = 0;
    std::vector<std::array<int, 3>> apart;
};

BandCount count_band(const VolumeMesh& vm,
                     const std::vector<double>& target,
                     const std::vector<int>* global = nullptr,
                     const std::vector<std::uint8_t>* shared = nullptr) {
    // Bucketed by the smaller point (counting sort), deduplicated per bucket.
    const std::size_t np = vm.points.size();
    std::vector<std::size_t> start(np + 1, 0);
    for (const Tet& c : vm.tets) {
        for (const int* ed : kEdges) {
            const int a = c[static_cast<std::size_t>(ed[0])];
            const int b = c[static_cast<std::size_t>(ed[1])];
            ++start[static_cast<std::size_t>(std::min(a, b)) + 1];
        }
    }
    for (std::size_t v = 0; v < np; ++v) {
        start[v + 1] += start[v];
    }
    std::vector<int> other(start[np]);
    std::vector<std::size_t> cursor(start.begin(), start.end() - 1);
    for (const Tet& c : vm.tets) {
        for (const int* ed : kEdges) {
            const int a = c[static_cast<std::size_t>(ed[0])];
            const int b = c[static_cast<std::size_t>(ed[1])];
            other[cursor[static_cast<std::size_t>(std::min(a, b))]++] = std::max(a, b);
        }
    }
    // The caller's index of local point v when `shared` marks it, else -1.
    auto shared_index = [&](std::size_t v) {
        if (!shared || v >= global->size()) {
            return -1;
        }
        const int g = (*global)[v];
        return (*shared)[static_cast<std::size_t>(g)] ? g : -1;
    };
    BandCount count;
    for (std::size_t v = 0; v < np; ++v) {
        const auto first = other.begin() + static_cast<std::ptrdiff_t>(start[v]);
        const auto last = other.begin() + static_cast<std::ptrdiff_t>(start[v + 1]);
        std::sort(first, last);
        const auto end = std::unique(first, last);
        const int gv = shared_index(v);
        for (auto it = first; it != end; ++it) {
            const auto w = static_cast<std::size_t>(*it);
            const double r = (vm.points[v] - vm.points[w]).norm() / (0.5 * (target[v] + target[w]));
            const int in = out_of_band(r) ? 0 : 1;
            const int gw = gv < 0 ? -1 : shared_index(w);
            if (gw >= 0) {
                count.apart.push_back({std::min(gv, gw), std::max(gv, gw), in});
                continue;
            }
            ++count.edges;
            count.inside += static_cast<std::size_t>(in);
        }
    }
    return count;
}

// The share of edges in the band over the counts of all regions, each edge set apart counted
// once.
double share_in_band(const std::vector<const BandCount*>& counts) {
    std::size_t edges = 0, inside = 0;
    std::vector<std::array<int, 3>> apart;
    for (const BandCount* c : counts) {
        edges += c->edges;
        inside += c->inside;
        apart.insert(apart.end(), c->apart.begin(), c->apart.end());
    }
    std::sort(apart.begin(), apart.end());
    apart.erase(std::unique(apart.begin(), apart.end(),
                            [](const std::array<int, 3>& x, const std::array<int, 3>& y) {
                                return x[0] == y[0] && x[1] == y[1];
                            }),
                apart.end());
    for (const std::array<int, 3>& e : apart) {
        ++edges;
        inside += static_cast<std::size_t>(e[2]);
    }
    return edges == 0 ? 1.0 : static_cast<double>(inside) / static_cast<double>(edges);
}

// One region's tets as a mesh of their own: its points in the caller's order (so the surface
// points come first and the kept ones stay a prefix), the fixed faces among its tets' faces, and
// as fixed points the caller's and those that other regions' tets hold too.
struct RegionPart {
    int region = 0;
    std::vector<int> global;  // local point -> the caller's index
    VolumeMesh vm;
    std::vector<Tri> fixed_faces;
    std::vector<int> fixed_points;
    std::vector<double> target;
    int keep_up_to = -1;  // local index of the last point that keeps its index
    const std::vector<std::uint8_t>* shared = nullptr;  // the caller's points of two regions
    // Results.
    TetOptimiseReport report;
    std::vector<int> removed;           // local indices, before compaction
    BandCount band_before, band_after;  // with a target
    std::exception_ptr error;
};

std::vector<RegionPart> take_apart(const VolumeMesh& vm,
                                   const std::vector<std::uint8_t>& fixed_mask,
                                   const std::vector<int>& fixed_points,
                                   const std::vector<double>* target,
                                   int pinned,
                                   std::size_t threads,
                                   std::vector<std::uint8_t>& shared) {
    const std::size_t np = vm.points.size();
    std::vector<int> ids(vm.tet_region.begin(), vm.tet_region.end());
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    // The tets of each region, in order; the points held by tets of two regions, and the
    // caller's fixed points.
    std::vector<std::vector<std::size_t>> tets_of(ids.size());
    std::vector<int> first_region(np, 0);
    std::vector<std::uint8_t> seen(np, 0);
    shared.assign(np, 0);
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        const int region = vm.tet_region[t];
        tets_of[static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), region) -
                                         ids.begin())]
            .push_back(t);
        for (int v : vm.tets[t]) {
            const auto vs = static_cast<std::size_t>(v);
            if (!seen[vs]) {
                seen[vs] = 1;
                first_region[vs] = region;
            } else if (first_region[vs] != region) {
                shared[vs] = 1;
            }
        }
    }
    std::vector<std::uint8_t> fixed = shared;
    for (int v : fixed_points) {
        fixed[static_cast<std::size_t>(v)] = 1;
    }
    std::vector<RegionPart> parts(ids.size());
    // Region r's part, on the threads the regions will go on.
    for_each_on_threads(parts.size(), threads, [&](std::size_t r) {
        std::vector<int> local(np, kNone);  // the caller's points -> the part's
        RegionPart& part = parts[r];
        part.region = ids[r];
        part.shared = &shared;
        for (std::size_t t : tets_of[r]) {
            for (int v : vm.tets[t]) {
                local[static_cast<std::size_t>(v)] = 0;
            }
        }
        for (std::size_t v = 0; v < np; ++v) {
            if (local[v] == 0) {
                local[v] = static_cast<int>(part.global.size());
                part.global.push_back(static_cast<int>(v));
                part.vm.points.push_back(vm.points[v]);
                if (target) {
                    part.target.push_back((*target)[v]);
                }
                if (fixed[v]) {
                    part.fixed_points.push_back(local[v]);
                }
                if (static_cast<int>(v) <= pinned) {
                    part.keep_up_to = local[v];
                }
                if (v < vm.surface_points) {
                    ++part.vm.surface_points;
                }
            }
        }
        part.vm.tets.reserve(tets_of[r].size());
        for (std::size_t t : tets_of[r]) {
            Tet c = vm.tets[t];
            for (int& v : c) {
                v = local[static_cast<std::size_t>(v)];
            }
            part.vm.tets.push_back(c);
            for (int i = 0; i < 4; ++i) {
                if ((fixed_mask[t] >> i) & 1u) {
                    const int* f = kFaceOrder[i];
                    part.fixed_faces.push_back(sorted_tri(c[static_cast<std::size_t>(f[0])],
                                                          c[static_cast<std::size_t>(f[1])],
                                                          c[static_cast<std::size_t>(f[2])]));
                }
            }
        }
        part.vm.tet_region.assign(part.vm.tets.size(), part.region);
        // A fixed face inside the region (both its sides in it) comes twice.
        std::sort(part.fixed_faces.begin(), part.fixed_faces.end());
        part.fixed_faces.erase(std::unique(part.fixed_faces.begin(), part.fixed_faces.end()),
                               part.fixed_faces.end());
    });
    return parts;
}

void optimise_part(RegionPart& part, const TetOptimiseParams& params) {
    try {
        std::vector<double>* target = part.target.empty() ? nullptr : &part.target;
        if (target) {
            part.band_before = count_band(part.vm, part.target, &part.global, part.shared);
        }
        Optimiser opt(part.vm, params, target);
        opt.setup(part.vm, part.fixed_faces, part.fixed_points, part.keep_up_to);
        part.report = opt.run();
        part.removed = opt.removed();
        opt.compact(part.vm);
        if (target) {
            // The caller's index of each kept point of the caller's (they come first).
            std::vector<std::uint8_t> gone(part.global.size(), 0);
            for (const int v : part.removed) {
                if (static_cast<std::size_t>(v) < gone.size()) {
                    gone[static_cast<std::size_t>(v)] = 1;
                }
            }
            std::vector<int> kept;
            kept.reserve(part.global.size());
            for (std::size_t v = 0; v < part.global.size(); ++v) {
                if (!gone[v]) {
                    kept.push_back(part.global[v]);
                }
            }
            part.band_after = count_band(part.vm, part.target, &kept, part.shared);
        }
    } catch (...) {
        part.error = std::current_exception();
    }
}

}  // namespace

TetOptimiseReport optimise_tets(VolumeMesh& vm,
                                const std::vector<std::array<int, 3>>& fixed_faces,
                                const TetOptimiseParams& params,
                                const std::vector<int>& fixed_points,
                                std::vector<double>* target_spacing,
                                const std::vector<int>& plain_regions) {
    validate(params);
    // Every precondition checked on the whole mesh, in the caller's numbering.
    int pinned = -1;
    std::vector<std::uint8_t> fixed_mask;
    TetOptimiseReport report;
    {
        Optimiser check(vm, params, target_spacing);
        check.setup(vm, fixed_faces, fixed_points, -1, true);
        pinned = check.pinned();
        fixed_mask = check.fixed_mask();
    }
    // No operation crosses from one region into another (a flip combines tets of one region,
    // a moved or removed point is inside one), so each region is optimised on its own, on as
    // many threads as asked: the result does not depend on their number.
    // Each region also counts its edges in the band before and after (on its thread); the edges
    // of two regions are set apart and counted once.
    std::vector<std::uint8_t> shared;
    std::vector<RegionPart> parts = take_apart(vm, fixed_mask, fixed_points, target_spacing, pinned,
                                               thread_count(params), shared);
    std::vector<std::size_t> order(parts.size());
    for (std::size_t r = 0; r < parts.size(); ++r) {
        order[r] = r;
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
        return parts[x].vm.tets.size() > parts[y].vm.tets.size();  // largest first
    });
    TetOptimiseParams plain = params;
    plain.insertion = plain.cavities = plain.sizing = false;
    for_each_on_threads(order.size(), thread_count(params), [&](std::size_t k) {
        RegionPart& part = parts[order[k]];
        const bool is_plain = std::find(plain_regions.begin(), plain_regions.end(), part.region) !=
                              plain_regions.end();
        optimise_part(part, is_plain ? plain : params);
    });
    for (const RegionPart& part : parts) {
        if (part.error) {
            std::rethrow_exception(part.error);
        }
    }

    // Put together again: the caller's points but those collapses removed, then each region's
    // new points, region by region; the tets region by region.
    const std::size_t np = vm.points.size();
    std::vector<std::uint8_t> gone(np, 0);
    for (const RegionPart& part : parts) {
        for (int v : part.removed) {
            if (static_cast<std::size_t>(v) < part.global.size()) {
                gone[static_cast<std::size_t>(part.global[static_cast<std::size_t>(v)])] = 1;
            }
        }
    }
    std::vector<int> index(np, kNone);
    std::vector<Vec3> points;
    std::vector<double> target;
    points.reserve(np);
    for (std::size_t v = 0; v < np; ++v) {
        if (!gone[v]) {
            index[v] = static_cast<int>(points.size());
            points.push_back(vm.points[v]);
            if (target_spacing) {
                target.push_back((*target_spacing)[v]);
            }
        }
    }
    std::vector<Tet> tets;
    std::vector<int> tet_region;
    bool first = true;
    for (RegionPart& part : parts) {
        // The part's points after compaction: its kept points in order.
        const std::size_t before = part.vm.points.size() + part.removed.size();
        std::vector<std::uint8_t> removed(before, 0);
        for (int v : part.removed) {
            removed[static_cast<std::size_t>(v)] = 1;
        }
        std::vector<int> final_index;
        final_index.reserve(part.vm.points.size());
        for (std::size_t v = 0; v < before; ++v) {
            if (removed[v]) {
                continue;
            }
            const std::size_t j = final_index.size();
            int g;
            if (v < part.global.size()) {
                g = index[static_cast<std::size_t>(part.global[v])];
                points[static_cast<std::size_t>(g)] = part.vm.points[j];  // moved, or not
            } else {
                g = static_cast<int>(points.size());
                points.push_back(part.vm.points[j]);
                if (target_spacing) {
                    target.push_back(part.target[j]);
                }
            }
            final_index.push_back(g);
        }
        for (Tet c : part.vm.tets) {
            for (int& v : c) {
                v = final_index[static_cast<std::size_t>(v)];
            }
            tets.push_back(c);
            tet_region.push_back(part.region);
        }
        const TetOptimiseReport& r = part.report;
        report.flips_23 += r.flips_23;
        report.flips_32 += r.flips_32;
        report.flips_other += r.flips_other;
        report.moves += r.moves;
        report.insertions += r.insertions;
        report.cavity_insertions += r.cavity_insertions;
        report.splits += r.splits;
        report.collapses += r.collapses;
        report.removals += r.removals;
        report.below_target_before += r.below_target_before;
        report.below_target_after += r.below_target_after;
        if (!part.vm.tets.empty()) {
            report.min_dihedral_before =
                first ? r.min_dihedral_before
                      : std::min(report.min_dihedral_before, r.min_dihedral_before);
            report.min_dihedral_after =
                first ? r.min_dihedral_after
                      : std::min(report.min_dihedral_after, r.min_dihedral_after);
            first = false;
        }
    }
    vm.points = std::move(points);
    vm.tets = std::move(tets);
    vm.tet_region = std::move(tet_region);
    if (target_spacing) {
        *target_spacing = std::move(target);
        std::vector<const BandCount*> before, after;
        for (const RegionPart& part : parts) {
            before.push_back(&part.band_before);
            after.push_back(&part.band_after);
        }
        report.in_band_before = share_in_band(before);
        report.in_band_after = share_in_band(after);
    }
    return report;
}

}  // namespace geomesh
