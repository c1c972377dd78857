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
#include <thread>

#include "classes.h"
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
    for (int d = 0; d < 3; ++d) {
        const char* axis[] = {"u", "v", "w"};
        if (p.merge[static_cast<std::size_t>(d)] < 1) {
            throw InvalidInput(std::string("merge must be >= 1 along each axis (") + axis[d] + ")");
        }
        if (p.min_thickness[static_cast<std::size_t>(d)] < 1) {
            throw InvalidInput(std::string("min_thickness must be >= 1 along each axis (") +
                               axis[d] + ")");
        }
    }
    if (!(p.separation_offset >= 0.0) || !std::isfinite(p.separation_offset)) {
        throw InvalidInput("separation_offset must be >= 0");
    }
    if (p.max_rounds < 1) throw InvalidInput("max_rounds must be >= 1");
    if (p.smooth_iterations < 0) throw InvalidInput("smooth_iterations must be >= 0");
    if (p.dip_property.empty() != p.azimuth_property.empty()) {
        throw InvalidInput("give both a dip and an azimuth property, or neither (estimated)");
    }
}

const char* to_string(Separation s) {
    switch (s) {
        case Separation::none:
            return "none";
        case Separation::discard:
            return "discard";
        case Separation::duplicate:
            return "duplicate";
    }
    return "?";
}

Separation parse_separation(const std::string& text) {
    for (Separation s : {Separation::none, Separation::discard, Separation::duplicate}) {
        if (text == to_string(s)) return s;
    }
    throw InvalidInput("separate: '" + text + "' is not one of none, discard, duplicate");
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

namespace {

// Classes while the cube is read: one byte per cell until a 256th class appears, then two.
struct ClassStore {
    std::vector<std::uint8_t> c8;
    std::vector<std::uint16_t> c16;
    bool wide = false;
    void init(std::size_t n, bool start_wide) {
        wide = start_wide;
        if (wide) {
            c16.assign(n, 0);
        } else {
            c8.assign(n, 0);
        }
    }
    void set(std::size_t i, std::uint16_t v) {
        if (!wide && v > 255) {
            c16.assign(c8.begin(), c8.end());
            c8 = std::vector<std::uint8_t>();
            wide = true;
        }
        if (wide) {
            c16[i] = v;
        } else {
            c8[i] = static_cast<std::uint8_t>(v);
        }
    }
    std::uint16_t get(std::size_t i) const { return wide ? c16[i] : c8[i]; }
};

std::string fmt_coord(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
}

template <class C>
void finish(extract_detail::Classes<C>& g,
            const CubeHeader& cube,
            const extract_detail::Frame& fr,
            const ExtractParams& params,
            ExtractReport& rep,
            Model& model) {
    using extract_detail::Index3;
    auto class_name = [&](int c) {
        return c == 0 ? std::string("outside") : rep.regions[static_cast<std::size_t>(c - 1)].name;
    };
    auto cell_name = [&](const Index3& q) {
        const Vec3 x = fr.origin + static_cast<double>(q[0]) * fr.step[0] +
                       static_cast<double>(q[1]) * fr.step[1] +
                       static_cast<double>(q[2]) * fr.step[2];
        return "cell (" + std::to_string(q[0]) + ", " + std::to_string(q[1]) + ", " +
               std::to_string(q[2]) + ") at (" + fmt_coord(x[0]) + ", " + fmt_coord(x[1]) + ", " +
               fmt_coord(x[2]) + ")";
    };
    const auto t0 = std::chrono::steady_clock::now();
    if (params.progress) params.progress("cleanup", 0.0);
    extract_detail::cleanup(g, params, rep, class_name, cell_name);
    for (const char* r : {"min_cells", "min_thickness", "warts", "separation"}) {
        bool found = false;
        for (const CleanupRule& c : rep.cleanup) found = found || c.rule == r;
        if (!found) rep.cleanup.push_back({r, 0, 0, {}});
    }
    std::sort(rep.cleanup.begin(), rep.cleanup.end(),
              [](const CleanupRule& a, const CleanupRule& b) {
                  auto rank = [](const std::string& r) {
                      return r == "min_cells" ? 0 : r == "min_thickness" ? 1 : r == "warts" ? 2 : 3;
                  };
                  return rank(a.rule) < rank(b.rule);
              });
    for (C c : g.c) {
        if (c == 0) {
            ++rep.outside_cells;
        } else {
            ++rep.regions[c - 1u].cells;
        }
    }
    // A stratum or label left without cells (none in the cube, or all given away by the
    // cleanup) is no region: the others are numbered 1.. in order.
    {
        std::vector<C> renumber(rep.regions.size() + 1, 0);
        std::vector<ExtractRegion> kept;
        for (std::size_t i = 0; i < rep.regions.size(); ++i) {
            if (rep.regions[i].cells == 0) continue;
            kept.push_back(rep.regions[i]);
            renumber[i + 1] = static_cast<C>(kept.size());
        }
        if (kept.size() != rep.regions.size()) {
            for (C& c : g.c) c = renumber[c];
            rep.regions = std::move(kept);
        }
    }
    for (std::size_t i = 0; i < rep.regions.size(); ++i) {
        rep.regions[i].id = static_cast<int>(i + 1);
        rep.regions[i].volume = static_cast<double>(rep.regions[i].cells) * rep.cell_volume;
    }
    {
        const auto pieces = extract_detail::count_pieces(g, rep.regions.size() + 1);
        for (std::size_t i = 0; i < rep.regions.size(); ++i) rep.regions[i].pieces = pieces[i + 1];
    }
    rep.seconds_cleanup = seconds_since(t0);
    if (rep.outside_cells == g.c.size()) {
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

    if (params.classes_out) params.classes_out->assign(g.c.begin(), g.c.end());
    const auto t1 = std::chrono::steady_clock::now();
    std::vector<std::string> names(rep.regions.size() + 1, "outside");
    for (std::size_t i = 0; i < rep.regions.size(); ++i) names[i + 1] = rep.regions[i].name;
    extract_detail::build_staircase(g, fr, names, params, model, rep);
    model.meta.name = std::filesystem::path(cube.source).stem().string();
    model.meta.z_positive_down = cube.z_positive_down;
    rep.seconds_staircase = seconds_since(t1);
    if (params.progress) params.progress("staircase", 1.0);

    if (params.smooth_iterations > 0) {
        const auto t2 = std::chrono::steady_clock::now();
        extract_detail::smooth_staircase(g, fr, cube, params, model, rep);
        rep.seconds_smooth = seconds_since(t2);
    }
    for (const auto& e : model.links.non_manifold_edges(model)) {
        (void)e;
        ++rep.curves;
    }
}

}  // namespace

ExtractReport extract_staircase(const CubeHeader& cube, const ExtractParams& params, Model& model) {
    using extract_detail::Index3;
    validate(params);
    ExtractReport rep;
    rep.separation = params.separate;
    rep.input_dims = cube.dims;
    const auto& m = params.merge;
    Index3 n{};
    extract_detail::Frame fr;
    fr.origin = cube.origin;
    for (std::size_t d = 0; d < 3; ++d) {
        n[d] = (cube.dims[d] + m[d] - 1) / m[d];
        fr.step[d] = static_cast<double>(m[d]) * cube.step[d];
        fr.origin += 0.5 * static_cast<double>(m[d] - 1) * cube.step[d];
        if (cube.dims[d] % m[d] != 0) {
            const char* axis[] = {"u", "v", "w"};
            rep.warnings.push_back(
                std::string("merge: ") + std::to_string(cube.dims[d]) + " cells along " + axis[d] +
                " are not a multiple of " + std::to_string(m[d]) +
                ": the last merged cells hold fewer cells and the grid reaches " +
                std::to_string(m[d] * n[d] - cube.dims[d]) + " cells beyond the cube");
        }
    }
    rep.dims = n;
    fr.det = OpenMesh::dot(fr.step[0], OpenMesh::cross(fr.step[1], fr.step[2]));
    if (fr.det == 0.0) throw InvalidInput(cube.source + ": the cube's axes are coplanar");
    rep.cell_volume = std::abs(fr.det);
    const std::uint64_t n_cells = static_cast<std::uint64_t>(n[0] * n[1] * n[2]);
    if (n_cells > (std::uint64_t(1) << 34)) {
        throw InvalidInput(cube.source + ": " + std::to_string(n_cells) +
                           " cells: more than extraction holds in memory (2^34)");
    }

    // -- read and classify (streamed), merging blocks of cells -------------------------------
    const auto t0 = std::chrono::steady_clock::now();
    double classify_seconds = 0.0;
    ClassStore store;
    store.init(static_cast<std::size_t>(n_cells), !params.labels && params.strata.size() > 255);
    std::map<long long, std::uint16_t> label_class;  // label -> provisional class
    const std::int64_t nu = cube.dims[0], nv = cube.dims[1], nw = cube.dims[2];
    auto cell_text = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
        return "(" + std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) + ")";
    };
    auto check_label = [&](double x, std::int64_t i, std::int64_t j, std::int64_t k) {
        if (x != std::floor(x) || std::abs(x) > 9e15) {
            throw InvalidInput(cube.source + ": value " + fmt_number(x) + " at cell " +
                               cell_text(i, j, k) +
                               " is not an integer: a labels cube holds integer labels");
        }
    };
    std::vector<double> lows, highs;
    for (const Stratum& st : params.strata) {
        lows.push_back(st.lo);
        highs.push_back(st.hi);
    }
    const bool few_strata = !params.labels && params.strata.size() <= 16;
    auto class_of = [&](double x) -> std::uint16_t {
        if (std::isnan(x)) return 0;
        if (params.labels) {
            auto [it, fresh] = label_class.emplace(static_cast<long long>(x), 0);
            if (fresh) {
                if (label_class.size() > 65535) {
                    throw InvalidInput(cube.source + ": more than 65535 labels");
                }
                it->second = static_cast<std::uint16_t>(label_class.size());
            }
            return it->second;
        }
        if (few_strata) {
            // Branch-free: the number of lower bounds at or below x (NaN: none).
            std::size_t c = 0;
            for (std::size_t q = 0; q < lows.size(); ++q) c += x >= lows[q];
            return c > 0 && x < highs[c - 1] ? static_cast<std::uint16_t>(c) : 0;
        }
        auto it = std::upper_bound(params.strata.begin(), params.strata.end(), x,
                                   [](double val, const Stratum& s) { return val < s.lo; });
        if (it == params.strata.begin()) return 0;
        --it;
        return x < it->hi ? static_cast<std::uint16_t>(it - params.strata.begin() + 1) : 0;
    };
    const bool merging = m[0] > 1 || m[1] > 1 || m[2] > 1;
    const std::int64_t slab = m[2] * ((params.slab_layers + m[2] - 1) / m[2]);
    std::vector<double> block;
    rep.read = read_cube_slabs(
        cube, params.property, slab,
        [&](std::int64_t k0, std::int64_t nk, const std::vector<double>& v) {
            const auto tc = std::chrono::steady_clock::now();
            const std::size_t layer = static_cast<std::size_t>(nu * nv);
            if (!merging && !params.labels && v.size() >= (std::size_t(1) << 20)) {
                // Ranges: no shared state, the slab in two halves at once.
                const std::size_t base = static_cast<std::size_t>(k0) * layer, half = v.size() / 2;
                auto part = [&](std::size_t from, std::size_t to) {
                    for (std::size_t q = from; q < to; ++q) store.set(base + q, class_of(v[q]));
                };
                std::thread other(part, half, v.size());
                part(0, half);
                other.join();
            } else if (!merging) {
                const std::size_t base = static_cast<std::size_t>(k0) * layer;
                for (std::size_t q = 0; q < v.size(); ++q) {
                    const double x = v[q];
                    if (params.labels && !std::isnan(x)) {
                        const std::size_t c = base + q;
                        check_label(x, static_cast<std::int64_t>(c % static_cast<std::size_t>(nu)),
                                    static_cast<std::int64_t>(c / static_cast<std::size_t>(nu) %
                                                              static_cast<std::size_t>(nv)),
                                    static_cast<std::int64_t>(c / layer));
                    }
                    store.set(base + q, class_of(x));
                }
            } else {
                for (std::int64_t K = k0 / m[2]; K * m[2] < k0 + nk; ++K) {
                    for (std::int64_t J = 0; J < n[1]; ++J) {
                        for (std::int64_t I = 0; I < n[0]; ++I) {
                            block.clear();
                            for (std::int64_t k = K * m[2]; k < std::min((K + 1) * m[2], nw); ++k) {
                                for (std::int64_t j = J * m[1]; j < std::min((J + 1) * m[1], nv);
                                     ++j) {
                                    for (std::int64_t i = I * m[0];
                                         i < std::min((I + 1) * m[0], nu); ++i) {
                                        const double x = v[static_cast<std::size_t>(
                                            i + nu * (j + nv * (k - k0)))];
                                        if (std::isnan(x)) continue;
                                        if (params.labels) check_label(x, i, j, k);
                                        block.push_back(x);
                                    }
                                }
                            }
                            double x = std::numeric_limits<double>::quiet_NaN();
                            if (!block.empty() && params.labels) {
                                // The most frequent label; ties to the lower.
                                std::sort(block.begin(), block.end());
                                std::size_t best = 0, run = 0;
                                for (std::size_t q = 0; q < block.size(); ++q) {
                                    run = q > 0 && block[q] == block[q - 1] ? run + 1 : 1;
                                    if (run > best) {
                                        best = run;
                                        x = block[q];
                                    }
                                }
                            } else if (!block.empty()) {
                                double sum = 0.0;
                                for (double b : block) sum += b;
                                x = sum / static_cast<double>(block.size());
                            }
                            store.set(static_cast<std::size_t>(I + n[0] * (J + n[1] * K)),
                                      class_of(x));
                        }
                    }
                }
            }
            classify_seconds += seconds_since(tc);
            if (params.progress) {
                params.progress("read", static_cast<double>(k0 + nk) / static_cast<double>(nw));
            }
        });
    rep.seconds_classify = classify_seconds;
    rep.seconds_read = seconds_since(t0) - classify_seconds;

    // Regions in label order (labels were numbered as they came).
    if (params.labels) {
        std::vector<std::uint16_t> remap(label_class.size() + 1, 0);
        std::uint16_t next = 0;
        for (auto& [label, c] : label_class) remap[c] = ++next;
        for (std::size_t q = 0; q < n_cells; ++q) store.set(q, remap[store.get(q)]);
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
    if (store.wide) {
        extract_detail::Classes<std::uint16_t> g;
        g.n = n;
        g.c = std::move(store.c16);
        finish(g, cube, fr, params, rep, model);
    } else {
        extract_detail::Classes<std::uint8_t> g;
        g.n = n;
        g.c = std::move(store.c8);
        finish(g, cube, fr, params, rep, model);
    }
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
        j["pieces"] = g.pieces;
        j["volume"] = g.volume;
        regions.push_back(j);
    }
    nlohmann::json cleanup = nlohmann::json::object();
    for (const CleanupRule& c : r.cleanup) {
        cleanup[c.rule] = {{"applied", c.applied}, {"cells", c.cells}, {"examples", c.examples}};
    }
    cleanup["separation"]["mode"] = to_string(r.separation);
    cleanup["separation"]["duplicated_points"] = r.duplicated_points;
    return {{"dims", r.dims},
            {"input_dims", r.input_dims},
            {"cell_volume", r.cell_volume},
            {"regions", regions},
            {"outside_cells", r.outside_cells},
            {"cleanup", cleanup},
            {"values",
             {{"count", r.read.values},
              {"no_data", r.read.no_data},
              {"nan", r.read.nan},
              {"min", r.read.min},
              {"max", r.read.max}}},
            {"surfaces", r.surfaces},
            {"triangles", r.triangles},
            {"nodes", r.nodes},
            {"curves", r.curves},
            {"split_nodes", r.split_nodes},
            {"isolated_faces", r.isolated_faces},
            {"smoothing",
             {{"iterations", r.smooth_iterations},
              {"nodes_moved", r.smooth_moved},
              {"moves_refused", r.smooth_refused},
              {"misfit_deg_before", r.misfit_before},
              {"misfit_deg_after", r.misfit_after}}},
            {"timings",
             {{"read", r.seconds_read},
              {"classify", r.seconds_classify},
              {"cleanup", r.seconds_cleanup},
              {"staircase", r.seconds_staircase},
              {"smooth", r.seconds_smooth},
              {"write", r.seconds_write}}},
            {"warnings", r.warnings}};
}

}  // namespace geomesh
