// Extraction of the stair-case model from a classified cube (paper sec. 2). See extract.h.
//
// The cells are classified while the cube is streamed (one class per cell, 0 = outside), then
// every face between two cells of different classes, and every outer face of a selected cell,
// is a quad of the surface of that pair of classes. A surface has to be manifold (OpenMesh):
// at every corner the 8 cells around it fall into face-connected groups of one class, and the
// quads between one group of each region make one fan, which gets its own vertex. So cells of
// one region that touch only along an edge or at a corner get sheets of their own. Vertices of
// one corner share a node id, so the model stays conforming: the link layer knows them as one
// node.

#include "geomesh/extract.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "geomesh/core/error.h"

namespace geomesh {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string fmt_number(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

void collect_leaves(const nlohmann::json& node,
                    const std::string& where,
                    std::vector<Stratum>& out) {
    if (!node.is_object() || !node.contains("range")) {
        throw InvalidInput(where + ": each range must be an object with \"range\": [lo, hi]");
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
        if (it.key() != "range" && it.key() != "name" && it.key() != "split") {
            throw InvalidInput(where + ": unknown key '" + it.key() + "' (range, name, split)");
        }
    }
    const nlohmann::json& r = node["range"];
    if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number()) {
        throw InvalidInput(where + ": \"range\" must be [lo, hi]");
    }
    Stratum s{r[0].get<double>(), r[1].get<double>(), node.value("name", std::string())};
    if (!(s.lo < s.hi)) {
        throw InvalidInput(where + ": the range [" + fmt_number(s.lo) + ", " + fmt_number(s.hi) +
                           ") is empty");
    }
    if (!node.contains("split")) {
        out.push_back(s);
        return;
    }
    const nlohmann::json& split = node["split"];
    if (!split.is_array() || split.empty()) {
        throw InvalidInput(where + ": \"split\" must be a non-empty array of ranges");
    }
    const std::size_t first = out.size();
    for (std::size_t i = 0; i < split.size(); ++i) {
        collect_leaves(split[i], where + ".split[" + std::to_string(i) + "]", out);
    }
    for (std::size_t i = first; i < out.size(); ++i) {
        if (out[i].lo < s.lo || out[i].hi > s.hi) {
            throw InvalidInput(where + ": a sub-range [" + fmt_number(out[i].lo) + ", " +
                               fmt_number(out[i].hi) + ") leaves its range [" + fmt_number(s.lo) +
                               ", " + fmt_number(s.hi) + ")");
        }
    }
}

struct Quad {
    std::array<std::uint64_t, 4> corner;  // oriented: the normal points to the higher region
    std::array<std::int64_t, 3> low;      // the cell below the face along `axis`
    int axis = 0;                         // the other cell is low + e_axis
};

// The min_cells rule: face-connected pieces of one class smaller than `min_cells` take the
// class they share most faces with (cells inside the cube only). Votes are taken on the classes
// before any change, so the result does not depend on the order of the pieces.
void remove_small_pieces(const CubeHeader& cube,
                         std::int64_t min_cells,
                         std::vector<std::uint16_t>& cls,
                         ExtractReport& rep,
                         const std::function<std::string(int)>& name) {
    const std::int64_t nu = cube.dims[0], nv = cube.dims[1], nw = cube.dims[2];
    const std::size_t n = cls.size();
    constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> piece(n, kNone);
    std::vector<std::uint64_t> size;
    std::vector<std::size_t> first_cell;
    std::vector<std::size_t> stack;
    auto neighbours = [&](std::size_t c, auto&& f) {
        const auto i = static_cast<std::int64_t>(c % static_cast<std::size_t>(nu));
        const auto j = static_cast<std::int64_t>(c / static_cast<std::size_t>(nu) %
                                                 static_cast<std::size_t>(nv));
        const auto k = static_cast<std::int64_t>(c / static_cast<std::size_t>(nu * nv));
        const std::size_t du = 1, dv = static_cast<std::size_t>(nu),
                          dw = static_cast<std::size_t>(nu * nv);
        if (i > 0) f(c - du);
        if (i + 1 < nu) f(c + du);
        if (j > 0) f(c - dv);
        if (j + 1 < nv) f(c + dv);
        if (k > 0) f(c - dw);
        if (k + 1 < nw) f(c + dw);
    };
    for (std::size_t seed = 0; seed < n; ++seed) {
        if (piece[seed] != kNone) continue;
        const auto id = static_cast<std::uint32_t>(size.size());
        size.push_back(0);
        first_cell.push_back(seed);
        piece[seed] = id;
        stack.assign(1, seed);
        while (!stack.empty()) {
            const std::size_t c = stack.back();
            stack.pop_back();
            ++size[id];
            neighbours(c, [&](std::size_t d) {
                if (piece[d] == kNone && cls[d] == cls[c]) {
                    piece[d] = id;
                    stack.push_back(d);
                }
            });
        }
    }
    const auto small = [&](std::uint32_t p) {
        return size[p] < static_cast<std::uint64_t>(min_cells);
    };
    std::map<std::uint32_t, std::map<std::uint16_t, std::uint64_t>> votes;
    for (std::size_t c = 0; c < n; ++c) {
        if (!small(piece[c])) continue;
        neighbours(c, [&](std::size_t d) {
            if (piece[d] != piece[c]) ++votes[piece[c]][cls[d]];
        });
    }
    std::map<std::uint32_t, std::uint16_t> to;
    for (const auto& [p, v] : votes) {
        std::uint16_t best = 0;
        std::uint64_t most = 0;
        for (const auto& [c, count] : v) {
            if (count > most) {
                best = c;
                most = count;
            }
        }
        to[p] = best;
        ++rep.small_pieces;
        rep.small_piece_cells += size[p];
        if (rep.small_piece_examples.size() < 10) {
            const std::size_t c = first_cell[p];
            rep.small_piece_examples.push_back(
                std::to_string(size[p]) + " cells of " + name(cls[c]) + " at cell (" +
                std::to_string(c % static_cast<std::size_t>(nu)) + ", " +
                std::to_string(c / static_cast<std::size_t>(nu) % static_cast<std::size_t>(nv)) +
                ", " + std::to_string(c / static_cast<std::size_t>(nu * nv)) + ") -> " +
                name(best));
        }
    }
    for (std::size_t c = 0; c < n; ++c) {
        auto it = to.find(piece[c]);
        if (it != to.end()) cls[c] = it->second;
    }
}

}  // namespace

void validate(const ExtractParams& p) {
    if (p.labels == !p.strata.empty()) {
        throw InvalidInput(p.labels ? "give either labels or ranges, not both"
                                    : "nothing to select: give ranges or labels");
    }
    for (std::size_t i = 0; i < p.strata.size(); ++i) {
        const Stratum& s = p.strata[i];
        if (!(s.lo < s.hi) || !std::isfinite(s.lo) || !std::isfinite(s.hi)) {
            throw InvalidInput("range " + std::to_string(i + 1) + " [" + fmt_number(s.lo) + ", " +
                               fmt_number(s.hi) + ") is empty or not finite");
        }
        if (i > 0 && s.lo < p.strata[i - 1].hi) {
            throw InvalidInput("ranges must increase and not overlap: range " +
                               std::to_string(i + 1) + " starts at " + fmt_number(s.lo) +
                               ", before range " + std::to_string(i) + " ends at " +
                               fmt_number(p.strata[i - 1].hi));
        }
    }
    if (p.strata.size() > 65535) throw InvalidInput("more than 65535 ranges");
    if (p.slab_layers < 1) throw InvalidInput("slab_layers must be >= 1");
    if (p.min_cells < 0) throw InvalidInput("min_cells must be >= 0");
}

std::vector<Stratum> strata_from_bounds(const std::vector<double>& b) {
    if (b.size() < 2) {
        throw InvalidInput("ranges need at least two bounds V0,V1 (one stratum [V0, V1))");
    }
    std::vector<Stratum> out;
    for (std::size_t i = 0; i + 1 < b.size(); ++i) {
        if (!(b[i] < b[i + 1])) {
            throw InvalidInput("range bounds must increase: " + fmt_number(b[i + 1]) + " (bound " +
                               std::to_string(i + 2) + ") is not above " + fmt_number(b[i]));
        }
        out.push_back({b[i], b[i + 1], {}});
    }
    return out;
}

std::vector<Stratum> strata_from_json(const nlohmann::json& ranges) {
    if (!ranges.is_array() || ranges.empty()) {
        throw InvalidInput("ranges: an array of bounds or of {\"range\": [lo, hi]} objects");
    }
    if (ranges[0].is_number()) {
        std::vector<double> b;
        for (const auto& v : ranges) {
            if (!v.is_number()) throw InvalidInput("ranges: every bound must be a number");
            b.push_back(v.get<double>());
        }
        return strata_from_bounds(b);
    }
    std::vector<Stratum> out;
    for (std::size_t i = 0; i < ranges.size(); ++i) {
        collect_leaves(ranges[i], "ranges[" + std::to_string(i) + "]", out);
    }
    std::sort(out.begin(), out.end(),
              [](const Stratum& a, const Stratum& b) { return a.lo < b.lo; });
    return out;
}

std::map<long long, std::string> label_names_from_json(const nlohmann::json& j) {
    std::map<long long, std::string> out;
    auto from_array = [&](const nlohmann::json& a) {
        for (const auto& e : a) {
            if (!e.is_object() || !e.contains("name") || !e["name"].is_string()) return false;
        }
        for (const auto& e : a) {
            bool found = false;
            for (const char* key : {"domain_id", "id", "label", "value"}) {
                if (e.contains(key) && e[key].is_number_integer()) {
                    out[e[key].get<long long>()] = e["name"].get<std::string>();
                    found = true;
                    break;
                }
            }
            if (!found) throw InvalidInput("names: an entry has a name but no integer id");
        }
        return !a.empty();
    };
    std::function<bool(const nlohmann::json&, int)> search = [&](const nlohmann::json& v,
                                                                 int depth) {
        if (v.is_array()) return from_array(v);
        if (!v.is_object() || depth > 2) return false;
        bool flat = !v.empty();
        for (auto it = v.begin(); it != v.end(); ++it) flat = flat && it.value().is_string();
        if (flat) {
            for (auto it = v.begin(); it != v.end(); ++it) {
                try {
                    std::size_t used = 0;
                    const long long id = std::stoll(it.key(), &used);
                    if (used != it.key().size()) throw std::invalid_argument(it.key());
                    out[id] = it.value().get<std::string>();
                } catch (const std::exception&) {
                    throw InvalidInput("names: key '" + it.key() + "' is not an integer label");
                }
            }
            return true;
        }
        for (auto it = v.begin(); it != v.end(); ++it) {
            if (search(it.value(), depth + 1)) return true;
        }
        return false;
    };
    if (!search(j, 0)) {
        throw InvalidInput(
            "names: expected {\"label\": \"name\", ...} or a list of {\"id\": ..., \"name\": ...}");
    }
    return out;
}

ExtractReport extract_staircase(const CubeHeader& cube, const ExtractParams& params, Model& model) {
    validate(params);
    ExtractReport rep;
    rep.dims = cube.dims;
    const std::int64_t nu = cube.dims[0], nv = cube.dims[1], nw = cube.dims[2];
    const Vec3 &s0 = cube.step[0], &s1 = cube.step[1], &s2 = cube.step[2];
    const double det = OpenMesh::dot(s0, OpenMesh::cross(s1, s2));
    if (det == 0.0) throw InvalidInput(cube.source + ": the cube's axes are coplanar");
    rep.cell_volume = std::abs(det);
    const std::uint64_t n_cells = cube.cells();
    if (n_cells > (std::uint64_t(1) << 34)) {
        throw InvalidInput(cube.source + ": " + std::to_string(n_cells) +
                           " cells: more than extraction holds in memory (2^34)");
    }

    // -- classification (streamed) ------------------------------------------------------------
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::uint16_t> cls(static_cast<std::size_t>(n_cells), 0);
    std::map<long long, std::uint16_t> label_class;  // label -> provisional class
    const std::size_t layer = static_cast<std::size_t>(nu * nv);
    rep.read = read_cube_slabs(
        cube, params.property, params.slab_layers,
        [&](std::int64_t k0, std::int64_t, const std::vector<double>& v) {
            std::uint16_t* out = cls.data() + static_cast<std::size_t>(k0) * layer;
            for (std::size_t n = 0; n < v.size(); ++n) {
                const double x = v[n];
                if (std::isnan(x)) continue;
                if (params.labels) {
                    if (x != std::floor(x) || std::abs(x) > 9e15) {
                        const std::size_t c = static_cast<std::size_t>(k0) * layer + n;
                        throw InvalidInput(
                            cube.source + ": value " + fmt_number(x) + " at cell (" +
                            std::to_string(c % static_cast<std::size_t>(nu)) + ", " +
                            std::to_string(c / static_cast<std::size_t>(nu) %
                                           static_cast<std::size_t>(nv)) +
                            ", " + std::to_string(c / layer) +
                            ") is not an integer: a labels cube holds integer labels");
                    }
                    auto [it, fresh] = label_class.emplace(static_cast<long long>(x), 0);
                    if (fresh) {
                        if (label_class.size() > 65535) {
                            throw InvalidInput(cube.source + ": more than 65535 labels");
                        }
                        it->second = static_cast<std::uint16_t>(label_class.size());
                    }
                    out[n] = it->second;
                } else {
                    auto it =
                        std::upper_bound(params.strata.begin(), params.strata.end(), x,
                                         [](double val, const Stratum& s) { return val < s.lo; });
                    if (it == params.strata.begin()) continue;
                    --it;
                    if (x < it->hi) {
                        out[n] = static_cast<std::uint16_t>(it - params.strata.begin() + 1);
                    }
                }
            }
        });
    // Regions in label order (labels were numbered as they came).
    std::vector<std::uint16_t> remap(label_class.size() + 1, 0);
    {
        std::uint16_t next = 0;
        for (auto& [label, c] : label_class) remap[c] = ++next;
        if (params.labels) {
            for (std::uint16_t& c : cls) c = remap[c];
        }
    }
    const std::size_t n_regions = params.labels ? label_class.size() : params.strata.size();
    rep.regions.resize(n_regions);
    {
        std::size_t i = 0;
        for (const auto& [label, c] : label_class) {
            ExtractRegion& r = rep.regions[i++];
            r.is_label = true;
            r.label = label;
            auto nm = params.label_names.find(label);
            r.name = nm != params.label_names.end() ? nm->second : "label_" + std::to_string(label);
        }
        for (std::size_t s = 0; s < params.strata.size(); ++s) {
            ExtractRegion& r = rep.regions[s];
            r.lo = params.strata[s].lo;
            r.hi = params.strata[s].hi;
            r.name = params.strata[s].name.empty() ? "stratum_" + std::to_string(s + 1)
                                                   : params.strata[s].name;
        }
        // Names must be unique (they name element sets): a name given to several labels or
        // strata gets the label or the stratum's number appended on each.
        std::map<std::string, int> uses;
        for (const ExtractRegion& r : rep.regions) ++uses[r.name];
        for (std::size_t k = 0; k < rep.regions.size(); ++k) {
            ExtractRegion& r = rep.regions[k];
            if (uses[r.name] > 1)
                r.name +=
                    "_" + std::to_string(r.is_label ? r.label : static_cast<long long>(k + 1));
        }
    }
    if (params.min_cells > 1) {
        remove_small_pieces(cube, params.min_cells, cls, rep, [&](int c) {
            return c == 0 ? std::string("outside")
                          : rep.regions[static_cast<std::size_t>(c - 1)].name;
        });
    }
    for (std::uint16_t c : cls) {
        if (c == 0) {
            ++rep.outside_cells;
        } else {
            ++rep.regions[c - 1u].cells;
        }
    }
    // A stratum or label left without cells (none in the cube, or all given away by the
    // cleanup) is no region: the others are numbered 1.. in order.
    {
        std::vector<std::uint16_t> renumber(rep.regions.size() + 1, 0);
        std::vector<ExtractRegion> kept;
        for (std::size_t i = 0; i < rep.regions.size(); ++i) {
            if (rep.regions[i].cells == 0) continue;
            kept.push_back(rep.regions[i]);
            renumber[i + 1] = static_cast<std::uint16_t>(kept.size());
        }
        if (kept.size() != rep.regions.size()) {
            for (std::uint16_t& c : cls) c = renumber[c];
            rep.regions = std::move(kept);
        }
    }
    for (std::size_t i = 0; i < rep.regions.size(); ++i) {
        rep.regions[i].id = static_cast<int>(i + 1);
        rep.regions[i].volume = static_cast<double>(rep.regions[i].cells) * rep.cell_volume;
    }
    if (rep.outside_cells == n_cells) {
        throw InvalidInput(cube.source + ": nothing selected: no cell " +
                           (params.labels ? std::string("has data")
                                          : "has a value in the ranges (the values run from " +
                                                fmt_number(rep.read.min) + " to " +
                                                fmt_number(rep.read.max) + ")"));
    }
    if (rep.read.nan > 0) {
        rep.warnings.push_back(std::to_string(rep.read.nan) +
                               " cells hold NaN: taken as no data (outside the model)");
    }
    rep.seconds_read_classify = seconds_since(t0);

    // -- stair case ---------------------------------------------------------------------------
    const auto t1 = std::chrono::steady_clock::now();
    auto cls_at = [&](std::int64_t i, std::int64_t j, std::int64_t k) -> std::uint16_t {
        if (i < 0 || j < 0 || k < 0 || i >= nu || j >= nv || k >= nw) return 0;
        return cls[static_cast<std::size_t>(i + nu * (j + nv * k))];
    };
    auto corner_id = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
        return static_cast<std::uint64_t>(i + (nu + 1) * (j + (nv + 1) * k));
    };
    std::map<std::pair<int, int>, std::size_t> surface_of;  // (lower, higher) class -> index
    std::vector<std::vector<Quad>> quads;
    const std::array<std::int64_t, 3> n = {nu, nv, nw};
    for (int a = 0; a < 3; ++a) {
        const int b = (a + 1) % 3, c = (a + 2) % 3;  // e_b x e_c = e_a
        std::array<std::int64_t, 3> idx{};
        for (std::int64_t r = 0; r < n[static_cast<std::size_t>(c)]; ++r) {
            for (std::int64_t q = 0; q < n[static_cast<std::size_t>(b)]; ++q) {
                for (std::int64_t p = 0; p <= n[static_cast<std::size_t>(a)]; ++p) {
                    idx[static_cast<std::size_t>(a)] = p;
                    idx[static_cast<std::size_t>(b)] = q;
                    idx[static_cast<std::size_t>(c)] = r;
                    std::array<std::int64_t, 3> lo = idx;
                    --lo[static_cast<std::size_t>(a)];
                    const std::uint16_t cl = cls_at(lo[0], lo[1], lo[2]);
                    const std::uint16_t ch = cls_at(idx[0], idx[1], idx[2]);
                    if (cl == ch) continue;
                    const int lower = std::min(cl, ch), higher = std::max(cl, ch);
                    auto [it, fresh] =
                        surface_of.emplace(std::make_pair(lower, higher), quads.size());
                    if (fresh) quads.emplace_back();
                    Quad quad;
                    std::array<std::array<std::int64_t, 3>, 4> cs;
                    for (int k = 0; k < 4; ++k) {
                        cs[static_cast<std::size_t>(k)] = idx;
                        cs[static_cast<std::size_t>(k)][static_cast<std::size_t>(b)] +=
                            (k == 1 || k == 2);
                        cs[static_cast<std::size_t>(k)][static_cast<std::size_t>(c)] += (k >= 2);
                    }
                    // (q,r) (q+1,r) (q+1,r+1) (q,r+1) turns about +e_a in index space; the
                    // normal must point to the higher class.
                    const bool toward_high = ch == higher;
                    const bool keep = toward_high == (det > 0.0);
                    for (int k = 0; k < 4; ++k) {
                        const auto& cc = cs[static_cast<std::size_t>(keep ? k : 3 - k)];
                        quad.corner[static_cast<std::size_t>(k)] = corner_id(cc[0], cc[1], cc[2]);
                    }
                    quad.low = lo;
                    quad.axis = a;
                    quads[it->second].push_back(quad);
                }
            }
        }
    }

    // Names: the regions, then one surface per pair.
    auto region_name = [&](int c) {
        return c == 0 ? std::string("outside") : rep.regions[static_cast<std::size_t>(c - 1)].name;
    };
    model = Model();
    model.meta.name = std::filesystem::path(cube.source).stem().string();
    model.meta.z_positive_down = cube.z_positive_down;
    std::unordered_map<std::uint64_t, int> node_of;  // corner -> node id
    auto node = [&](std::uint64_t corner) {
        auto [it, fresh] = node_of.emplace(corner, static_cast<int>(node_of.size()));
        return it->second;
    };
    auto corner_point = [&](std::uint64_t id) {
        const auto i = static_cast<std::int64_t>(id % static_cast<std::uint64_t>(nu + 1));
        const auto j = static_cast<std::int64_t>(id / static_cast<std::uint64_t>(nu + 1) %
                                                 static_cast<std::uint64_t>(nv + 1));
        const auto k =
            static_cast<std::int64_t>(id / static_cast<std::uint64_t>((nu + 1) * (nv + 1)));
        return cube.origin + (static_cast<double>(i) - 0.5) * s0 +
               (static_cast<double>(j) - 0.5) * s1 + (static_cast<double>(k) - 0.5) * s2;
    };
    std::vector<Region> regions(rep.regions.size() + 1);
    regions[0].id = 0;
    regions[0].name = "universe";
    regions[0].is_universe = true;
    for (std::size_t r = 0; r < rep.regions.size(); ++r) {
        regions[r + 1].id = static_cast<int>(r + 1);
        regions[r + 1].name = rep.regions[r].name;
    }
    std::unordered_map<std::uint64_t, std::size_t> split_corners;
    for (const auto& [pair, si] : surface_of) {
        const auto& qs = quads[si];
        const std::string name = pair.first == 0
                                     ? "boundary_" + region_name(pair.second)
                                     : region_name(pair.first) + "|" + region_name(pair.second);
        Surface& surf = model.add_surface(
            name, pair.first == 0 ? SurfaceKind::boundary : SurfaceKind::extracted);
        const int patch = model.add_patch(surf.id);
        regions[static_cast<std::size_t>(pair.second)].sides.push_back({patch, true});
        regions[static_cast<std::size_t>(pair.first)].sides.push_back({patch, false});
        // One vertex per fan of the surface at each corner. Around a corner the 8 cells fall
        // into face-connected groups of one class; the quads between one group of the lower
        // region and one group of the higher region make one fan. Two cells of a region that
        // touch the corner only along an edge or at the corner itself are different groups, so
        // their sheets get their own vertices (same node: linked, not cracked).
        std::unordered_map<std::uint64_t, VertexHandle> vertex_of;  // corner * 64 + fan
        std::unordered_map<std::uint64_t, int> fans_at;             // corner -> fans made
        auto vertex = [&](const Quad& quad, int k) {
            const std::uint64_t corner = quad.corner[static_cast<std::size_t>(k)];
            const std::array<std::int64_t, 3> c = {
                static_cast<std::int64_t>(corner % static_cast<std::uint64_t>(nu + 1)),
                static_cast<std::int64_t>(corner / static_cast<std::uint64_t>(nu + 1) %
                                          static_cast<std::uint64_t>(nv + 1)),
                static_cast<std::int64_t>(corner /
                                          static_cast<std::uint64_t>((nu + 1) * (nv + 1)))};
            // Octant o = di + 2 dj + 4 dk holds cell (c - 1 + d).
            std::array<std::uint16_t, 8> oc;
            for (int o = 0; o < 8; ++o) {
                oc[static_cast<std::size_t>(o)] =
                    cls_at(c[0] - 1 + (o & 1), c[1] - 1 + ((o >> 1) & 1), c[2] - 1 + (o >> 2));
            }
            std::array<int, 8> group;
            group.fill(-1);
            for (int o = 0; o < 8; ++o) {
                if (group[static_cast<std::size_t>(o)] >= 0) continue;
                group[static_cast<std::size_t>(o)] = o;
                int stack[8], top = 0;
                stack[top++] = o;
                while (top > 0) {
                    const int x = stack[--top];
                    for (int bit : {1, 2, 4}) {
                        const int y = x ^ bit;
                        if (group[static_cast<std::size_t>(y)] < 0 &&
                            oc[static_cast<std::size_t>(y)] == oc[static_cast<std::size_t>(o)]) {
                            group[static_cast<std::size_t>(y)] = o;
                            stack[top++] = y;
                        }
                    }
                }
            }
            auto octant = [&](const std::array<std::int64_t, 3>& cell) {
                return static_cast<int>((cell[0] - c[0] + 1) + 2 * (cell[1] - c[1] + 1) +
                                        4 * (cell[2] - c[2] + 1));
            };
            std::array<std::int64_t, 3> high = quad.low;
            ++high[static_cast<std::size_t>(quad.axis)];
            const int g0 = group[static_cast<std::size_t>(octant(quad.low))];
            const int g1 = group[static_cast<std::size_t>(octant(high))];
            const std::uint64_t key =
                corner * 64 + static_cast<std::uint64_t>(8 * std::min(g0, g1) + std::max(g0, g1));
            auto it = vertex_of.find(key);
            if (it != vertex_of.end()) return it->second;
            if (++fans_at[corner] == 2) ++split_corners[corner];
            const VertexHandle v = surf.add_vertex(corner_point(corner), node(corner));
            vertex_of.emplace(key, v);
            return v;
        };
        // Corners of triangle t (0 or 1) of a quad: (0, 1, 2) and (0, 2, 3).
        auto corners_of = [](int t) { return std::array<std::size_t, 3>{0, 1u + t, 2u + t}; };
        std::vector<std::pair<std::size_t, int>> failed;  // quad, triangle
        for (std::size_t q = 0; q < qs.size(); ++q) {
            const std::array<VertexHandle, 4> v = {vertex(qs[q], 0), vertex(qs[q], 1),
                                                   vertex(qs[q], 2), vertex(qs[q], 3)};
            for (int t = 0; t < 2; ++t) {
                const auto c = corners_of(t);
                if (!surf.add_face(v[c[0]], v[c[1]], v[c[2]], patch).is_valid()) {
                    failed.emplace_back(q, t);
                }
            }
        }
        // OpenMesh may refuse a face for the order faces come in around a vertex: once more;
        // where a fan still is not a disk (two sheets of one group that meet only at the
        // corner), the face gets vertices of its own (same nodes: linked, not cracked).
        for (const auto& [q, t] : failed) {
            const std::array<VertexHandle, 4> v = {vertex(qs[q], 0), vertex(qs[q], 1),
                                                   vertex(qs[q], 2), vertex(qs[q], 3)};
            const auto c = corners_of(t);
            if (surf.add_face(v[c[0]], v[c[1]], v[c[2]], patch).is_valid()) continue;
            std::array<VertexHandle, 3> own;
            for (std::size_t k = 0; k < 3; ++k) {
                const std::uint64_t corner = qs[q].corner[c[k]];
                own[k] = surf.add_vertex(corner_point(corner), node(corner));
            }
            if (!surf.add_face(own[0], own[1], own[2], patch).is_valid()) {
                throw InvariantViolation("extract: surface '" + name +
                                         "': an isolated face was refused");
            }
            ++rep.isolated_faces;
        }
        rep.triangles += surf.mesh.n_faces();
    }
    model.regions = std::move(regions);
    model.rebuild_links();
    model.assign_face_regions();
    rep.surfaces = model.surfaces.size();
    rep.nodes = node_of.size();
    rep.split_nodes = split_corners.size();
    rep.seconds_staircase = seconds_since(t1);
    return rep;
}

nlohmann::json to_json(const ExtractReport& r) {
    nlohmann::json regions = nlohmann::json::array();
    for (const ExtractRegion& g : r.regions) {
        nlohmann::json j = {{"id", g.id}, {"name", g.name}};
        if (g.is_label) {
            j["label"] = g.label;
        } else {
            j["range"] = {g.lo, g.hi};
        }
        j["cells"] = g.cells;
        j["volume"] = g.volume;
        regions.push_back(j);
    }
    return {{"dims", r.dims},
            {"cell_volume", r.cell_volume},
            {"regions", regions},
            {"outside_cells", r.outside_cells},
            {"cleanup",
             {{"min_cells",
               {{"pieces", r.small_pieces},
                {"cells", r.small_piece_cells},
                {"examples", r.small_piece_examples}}}}},
            {"values",
             {{"count", r.read.values},
              {"no_data", r.read.no_data},
              {"nan", r.read.nan},
              {"min", r.read.min},
              {"max", r.read.max}}},
            {"surfaces", r.surfaces},
            {"triangles", r.triangles},
            {"nodes", r.nodes},
            {"split_nodes", r.split_nodes},
            {"isolated_faces", r.isolated_faces},
            {"timings",
             {{"read_classify", r.seconds_read_classify}, {"staircase", r.seconds_staircase}}},
            {"warnings", r.warnings}};
}

}  // namespace geomesh
