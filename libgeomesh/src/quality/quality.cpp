// The paper's quality measures (sec. 6, Figs. 7, 8, 13, 17) and their JSON form.

#include "geomesh/quality.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geomesh/core/error.h"
#include "geomesh/core/predicates.h"
#include "predicates.h"

namespace geomesh {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Bands of acceptable values (paper sec. 6) and histogram ranges of the figures.
constexpr double kLengthBandLo = 1.0 / std::numbers::sqrt2;
constexpr double kLengthBandHi = std::numbers::sqrt2;
constexpr double kLengthHistHi = 2.5;
constexpr double kRatioBandLo = 0.5;
constexpr double kAngleBandLo = 30.0;
constexpr double kAngleBandHi = 60.0;

// Angle between u and v in [0, pi]. atan2 of |u x v| and u.v stays accurate for tiny and
// near-straight angles, and gives 0 (not NaN) for a zero vector.
double angle_between(const Vec3& u, const Vec3& v) {
    return std::atan2(OpenMesh::cross(u, v).norm(), OpenMesh::dot(u, v));
}

// The number of faces of one OpenMesh edge (1 on the boundary, 2 inside).
int edge_face_count(const TriMesh& mesh, EdgeHandle e) {
    int n = 0;
    for (int i = 0; i < 2; ++i) {
        if (mesh.face_handle(mesh.halfedge_handle(e, i)).is_valid()) {
            ++n;
        }
    }
    return n;
}

void count_edge(EdgeCounts& counts, int faces) {
    ++counts.edges;
    if (faces == 1) {
        ++counts.open;
    } else if (faces == 2) {
        ++counts.manifold;
    } else if (faces > 2) {
        ++counts.non_manifold;
    }
}

std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
    if (a > b) {
        std::swap(a, b);
    }
    return (static_cast<std::uint64_t>(a) << 32) | b;
}

// One occurrence of a model edge in a surface; sorting groups the occurrences of one model edge
// and orders them by surface and edge index, so "the first occurrence" is deterministic.
struct EdgeOccurrence {
    std::uint64_t key = 0;
    std::size_t surface = 0;
    int edge = 0;
    int faces = 0;
    auto tie() const { return std::tie(key, surface, edge); }
    bool operator<(const EdgeOccurrence& o) const { return tie() < o.tie(); }
};

std::vector<EdgeOccurrence> edge_occurrences(const Model& model, const detail::NodeKeys& keys) {
    std::vector<EdgeOccurrence> occ;
    for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
        const TriMesh& mesh = model.surfaces[s].mesh;
        for (const auto e : mesh.edges()) {
            const HalfedgeHandle h = mesh.halfedge_handle(e, 0);
            const auto a = keys.of_vertex[s][mesh.from_vertex_handle(h).idx()];
            const auto b = keys.of_vertex[s][mesh.to_vertex_handle(h).idx()];
            occ.push_back({pair_key(a, b), s, e.idx(), edge_face_count(mesh, e)});
        }
    }
    std::sort(occ.begin(), occ.end());
    return occ;
}

// How edge lengths are made dimensionless.
struct LengthScale {
    double spacing = 0.0;    // > 0: the requested uniform spacing
    bool by_vertex = false;  // the mean `v:spacing` of the two end vertices
    bool normalised() const { return spacing > 0.0 || by_vertex; }
};

LengthScale length_scale(const Model& model, const QualityParams& params) {
    LengthScale scale;
    if (params.spacing > 0.0) {
        scale.spacing = params.spacing;
        return scale;
    }
    // `v:spacing` normalises only when both ends of every edge have one: a distribution mixing
    // normalised and absolute lengths would mean nothing.
    bool any = false;
    for (const Surface& surface : model.surfaces) {
        const TriMesh& mesh = surface.mesh;
        if (!surface.prop.spacing.is_valid()) {
            if (mesh.n_edges() > 0) {
                return scale;
            }
            continue;
        }
        for (const auto e : mesh.edges()) {
            const HalfedgeHandle h = mesh.halfedge_handle(e, 0);
            for (const VertexHandle v : {mesh.from_vertex_handle(h), mesh.to_vertex_handle(h)}) {
                const double spacing = mesh.property(surface.prop.spacing, v);
                if (!(spacing > 0.0) || !std::isfinite(spacing)) {
                    return scale;
                }
            }
            any = true;
        }
    }
    scale.by_vertex = any;
    return scale;
}

double edge_value(const Surface& surface, EdgeHandle e, const LengthScale& scale) {
    const TriMesh& mesh = surface.mesh;
    const HalfedgeHandle h = mesh.halfedge_handle(e, 0);
    const VertexHandle a = mesh.from_vertex_handle(h);
    const VertexHandle b = mesh.to_vertex_handle(h);
    const double length = (mesh.point(b) - mesh.point(a)).norm();
    if (scale.spacing > 0.0) {
        return length / scale.spacing;
    }
    if (scale.by_vertex) {
        const double hs =
            0.5 * (mesh.property(surface.prop.spacing, a) + mesh.property(surface.prop.spacing, b));
        return length / hs;
    }
    return length;
}

Distribution make_length_distribution(const std::vector<double>& values,
                                      bool normalised,
                                      std::size_t bins) {
    double hist_hi = kLengthHistHi;
    double band_lo = kLengthBandLo;
    double band_hi = kLengthBandHi;
    if (!normalised) {
        // Absolute lengths have no band; the histogram spans [0, longest edge].
        band_lo = 0.0;
        band_hi = kInf;
        hist_hi = values.empty() ? 1.0 : *std::max_element(values.begin(), values.end());
    }
    DistributionBuilder builder(band_lo, band_hi, 0.0, hist_hi, bins);
    for (const double v : values) {
        builder.add(v);
    }
    return builder.finish();
}

DistributionBuilder make_ratio_builder(std::size_t bins) {
    return DistributionBuilder(kRatioBandLo, 1.0, 0.0, 1.0, bins);
}

DistributionBuilder make_angle_builder(std::size_t bins) {
    return DistributionBuilder(kAngleBandLo, kAngleBandHi, 0.0, kAngleBandHi, bins);
}

// The ratio of the shortest to the longest edge at a node; 0 when every edge there has zero
// length (the worst value rather than NaN).
double node_ratio(double shortest, double longest) {
    return longest > 0.0 ? shortest / longest : 0.0;
}

nlohmann::json number(double v) {
    if (!std::isfinite(v)) {
        return nullptr;
    }
    return v;
}

nlohmann::json edge_counts_json(const EdgeCounts& c) {
    return {{"edges", c.edges},
            {"open", c.open},
            {"manifold", c.manifold},
            {"non_manifold", c.non_manifold}};
}

nlohmann::json surface_json(const SurfaceQuality& s) {
    return {{"id", s.id},
            {"name", s.name},
            {"vertices", s.vertices},
            {"triangles", s.triangles},
            {"degenerate", s.degenerate},
            {"self_intersecting_pairs", s.self_intersecting_pairs},
            {"crossing_pairs_with_other_surfaces", s.crossing_pairs_with_others},
            {"edge_length", to_json(s.edge_length)},
            {"node_ratio", to_json(s.node_ratio)},
            {"min_angle_deg", to_json(s.min_angle_deg)},
            {"edges", edge_counts_json(s.edges)}};
}

}  // namespace

namespace detail {

NodeKeys node_keys(const Model& model) {
    NodeKeys keys;
    keys.of_vertex.resize(model.surfaces.size());
    int max_node = -1;
    std::size_t total = 0;
    for (const Surface& surface : model.surfaces) {
        total += surface.mesh.n_vertices();
        if (!surface.prop.node.is_valid()) {
            continue;
        }
        for (std::size_t i = 0; i < surface.mesh.n_vertices(); ++i) {
            max_node =
                std::max(max_node, surface.mesh.property(surface.prop.node, VertexHandle(int(i))));
        }
    }
    constexpr std::uint32_t kUnset = std::numeric_limits<std::uint32_t>::max();
    // Node ids are dense in practice; a sparse numbering falls back to a hash map.
    const bool dense = max_node < 0 || static_cast<std::size_t>(max_node) < 4 * total + 1024;
    std::vector<std::uint32_t> dense_map(dense ? static_cast<std::size_t>(max_node + 1) : 0,
                                         kUnset);
    std::unordered_map<int, std::uint32_t> sparse_map;
    std::uint32_t next = 0;
    for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
        const Surface& surface = model.surfaces[s];
        auto& out = keys.of_vertex[s];
        out.resize(surface.mesh.n_vertices());
        for (std::size_t i = 0; i < out.size(); ++i) {
            const int node = surface.prop.node.is_valid()
                                 ? surface.mesh.property(surface.prop.node, VertexHandle(int(i)))
                                 : -1;
            if (node < 0) {
                out[i] = next++;
            } else if (dense) {
                std::uint32_t& k = dense_map[static_cast<std::size_t>(node)];
                if (k == kUnset) {
                    k = next++;
                }
                out[i] = k;
            } else {
                const auto [it, inserted] = sparse_map.emplace(node, next);
                if (inserted) {
                    ++next;
                }
                out[i] = it->second;
            }
        }
    }
    keys.count = next;
    return keys;
}

}  // namespace detail

DistributionBuilder::DistributionBuilder(
    double band_lo, double band_hi, double hist_lo, double hist_hi, std::size_t bins) {
    if (!(band_lo <= band_hi) || !(hist_lo <= hist_hi) || !std::isfinite(hist_lo) ||
        !std::isfinite(hist_hi)) {
        throw InvalidInput("DistributionBuilder: band [" + std::to_string(band_lo) + ", " +
                           std::to_string(band_hi) + "] and histogram range [" +
                           std::to_string(hist_lo) + ", " + std::to_string(hist_hi) +
                           "] must be ordered and the histogram range finite");
    }
    d_.band_lo = band_lo;
    d_.band_hi = band_hi;
    d_.hist_lo = hist_lo;
    d_.hist_hi = hist_hi;
    d_.bins.assign(bins, 0);
}

void DistributionBuilder::add(double value) {
    if (std::isnan(value)) {
        return;  // no measure produces NaN; ignoring one keeps min/max/mean meaningful
    }
    if (d_.count == 0) {
        d_.min = value;
        d_.max = value;
    } else {
        d_.min = std::min(d_.min, value);
        d_.max = std::max(d_.max, value);
    }
    ++d_.count;
    sum_ += value;
    if (value >= d_.band_lo && value <= d_.band_hi) {
        ++d_.in_band;
    }
    const std::size_t n = d_.bins.size();
    if (n == 0) {
        return;
    }
    std::size_t bin = 0;
    const double width = d_.hist_hi - d_.hist_lo;
    if (width > 0.0) {
        const double t = (value - d_.hist_lo) / width * static_cast<double>(n);
        if (t >= static_cast<double>(n)) {
            bin = n - 1;  // the upper end of the range and everything above
        } else if (t > 0.0) {
            bin = static_cast<std::size_t>(t);
        }
    } else if (value > d_.hist_hi) {
        bin = n - 1;
    }
    ++d_.bins[bin];
}

Distribution DistributionBuilder::finish() const {
    Distribution d = d_;
    d.mean = d.count ? sum_ / static_cast<double>(d.count) : kNaN;
    return d;
}

void validate(const QualityParams& params) {
    if (!std::isfinite(params.spacing) || params.spacing < 0.0) {
        throw InvalidInput("QualityParams.spacing: must be finite and >= 0, got " +
                           std::to_string(params.spacing));
    }
    if (params.bins < 1 || params.bins > 100000) {
        throw InvalidInput("QualityParams.bins: must be in [1, 100000], got " +
                           std::to_string(params.bins));
    }
}

std::array<double, 3> triangle_angles_deg(const Vec3& a, const Vec3& b, const Vec3& c) {
    return {angle_between(b - a, c - a) * kRadToDeg, angle_between(c - b, a - b) * kRadToDeg,
            angle_between(a - c, b - c) * kRadToDeg};
}

double tet_min_dihedral_deg(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    const std::array<Vec3, 4> p = {a, b, c, d};
    // Edge (i, j) with the two other corners (k, l).
    static constexpr int kEdges[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                         {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
    double best = kInf;
    for (const auto& e : kEdges) {
        const Vec3 axis = p[e[1]] - p[e[0]];
        // e x (pk - pi) is the component of pk - pi normal to the edge, turned by 90 degrees
        // about it, so the angle between the two products is the dihedral angle at the edge. A
        // zero edge or a flat corner gives a zero product and angle 0.
        const Vec3 nk = OpenMesh::cross(axis, p[e[2]] - p[e[0]]);
        const Vec3 nl = OpenMesh::cross(axis, p[e[3]] - p[e[0]]);
        best = std::min(best, angle_between(nk, nl));
    }
    const double deg = best * kRadToDeg;
    return std::isfinite(deg) ? deg : 0.0;
}

EdgeCounts model_edge_counts(const Model& model) {
    const detail::NodeKeys keys = detail::node_keys(model);
    const std::vector<EdgeOccurrence> occ = edge_occurrences(model, keys);
    EdgeCounts counts;
    for (std::size_t i = 0; i < occ.size();) {
        int faces = 0;
        std::size_t j = i;
        for (; j < occ.size() && occ[j].key == occ[i].key; ++j) {
            faces += occ[j].faces;
        }
        count_edge(counts, faces);
        i = j;
    }
    return counts;
}

QualityReport measure_quality(const Model& model, const QualityParams& params) {
    validate(params);
    QualityReport report;
    const LengthScale scale = length_scale(model, params);
    report.normalised = scale.normalised();
    report.regions = model.regions.size();

    const detail::NodeKeys keys = detail::node_keys(model);
    // Shortest and longest edge at each model node over all surfaces.
    std::vector<double> node_min(keys.count, kInf);
    std::vector<double> node_max(keys.count, -kInf);
    std::vector<char> node_used(keys.count, 0);

    DistributionBuilder overall_angle = make_angle_builder(params.bins);
    report.overall.id = -1;
    report.overall.name = "overall";

    for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
        const Surface& surface = model.surfaces[s];
        const TriMesh& mesh = surface.mesh;
        SurfaceQuality q;
        q.id = surface.id;
        q.name = surface.name;

        std::vector<double> lengths;
        std::vector<double> v_min(mesh.n_vertices(), kInf);
        std::vector<double> v_max(mesh.n_vertices(), -kInf);
        for (const auto e : mesh.edges()) {
            const HalfedgeHandle h = mesh.halfedge_handle(e, 0);
            const VertexHandle a = mesh.from_vertex_handle(h);
            const VertexHandle b = mesh.to_vertex_handle(h);
            const double length = (mesh.point(b) - mesh.point(a)).norm();
            for (const VertexHandle v : {a, b}) {
                v_min[v.idx()] = std::min(v_min[v.idx()], length);
                v_max[v.idx()] = std::max(v_max[v.idx()], length);
                const auto k = keys.of_vertex[s][v.idx()];
                node_min[k] = std::min(node_min[k], length);
                node_max[k] = std::max(node_max[k], length);
            }
            lengths.push_back(edge_value(surface, e, scale));
            count_edge(q.edges, edge_face_count(mesh, e));
        }
        q.edge_length = make_length_distribution(lengths, report.normalised, params.bins);

        DistributionBuilder ratio = make_ratio_builder(params.bins);
        for (const auto v : mesh.vertices()) {
            ++q.vertices;
            node_used[keys.of_vertex[s][v.idx()]] = 1;
            if (v_max[v.idx()] >= 0.0) {  // isolated vertices have no edge to compare
                ratio.add(node_ratio(v_min[v.idx()], v_max[v.idx()]));
            }
        }
        q.node_ratio = ratio.finish();

        DistributionBuilder angle = make_angle_builder(params.bins);
        for (const auto f : mesh.faces()) {
            ++q.triangles;
            const HalfedgeHandle h0 = mesh.halfedge_handle(f);
            const HalfedgeHandle h1 = mesh.next_halfedge_handle(h0);
            const Vec3& p0 = mesh.point(mesh.to_vertex_handle(h0));
            const Vec3& p1 = mesh.point(mesh.to_vertex_handle(h1));
            const Vec3& p2 = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h1)));
            if (collinear(p0, p1, p2)) {
                ++q.degenerate;
            }
            // Degenerate triangles stay in the distribution (min angle 0): they are the worst
            // elements and must show in the histogram.
            const auto angles = triangle_angles_deg(p0, p1, p2);
            const double min_angle = std::min({angles[0], angles[1], angles[2]});
            angle.add(min_angle);
            overall_angle.add(min_angle);
        }
        q.min_angle_deg = angle.finish();

        report.overall.triangles += q.triangles;
        report.overall.degenerate += q.degenerate;
        report.surfaces.push_back(std::move(q));
    }

    // Overall: every model node and every model edge once.
    DistributionBuilder overall_ratio = make_ratio_builder(params.bins);
    for (std::size_t k = 0; k < keys.count; ++k) {
        if (!node_used[k]) {
            continue;
        }
        ++report.overall.vertices;
        if (node_max[k] >= 0.0) {
            overall_ratio.add(node_ratio(node_min[k], node_max[k]));
        }
    }
    report.overall.node_ratio = overall_ratio.finish();
    report.overall.min_angle_deg = overall_angle.finish();

    const std::vector<EdgeOccurrence> occ = edge_occurrences(model, keys);
    std::vector<double> lengths;
    for (std::size_t i = 0; i < occ.size();) {
        int faces = 0;
        std::size_t j = i;
        for (; j < occ.size() && occ[j].key == occ[i].key; ++j) {
            faces += occ[j].faces;
        }
        count_edge(report.overall.edges, faces);
        lengths.push_back(
            edge_value(model.surfaces[occ[i].surface], EdgeHandle(occ[i].edge), scale));
        i = j;
    }
    report.overall.edge_length = make_length_distribution(lengths, report.normalised, params.bins);

    if (params.self_intersections) {
        const std::vector<std::array<std::size_t, 4>> pairs = self_intersecting_face_pairs(model);
        report.self_intersecting_pairs = pairs.size();
        report.overall.self_intersecting_pairs = pairs.size();
        for (const auto& p : pairs) {
            if (p[0] == p[2]) {
                ++report.self_intersecting_within;
                ++report.surfaces[p[0]].self_intersecting_pairs;
            } else {
                ++report.surfaces[p[0]].crossing_pairs_with_others;
                ++report.surfaces[p[2]].crossing_pairs_with_others;
            }
        }
        report.self_intersection_examples.assign(
            pairs.begin(),
            pairs.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(10, pairs.size())));
    }
    return report;
}

nlohmann::json to_json(const Distribution& d) {
    nlohmann::json bins = nlohmann::json::array();
    for (const std::size_t b : d.bins) {
        bins.push_back(b);
    }
    return {{"count", d.count},
            {"min", number(d.min)},
            {"max", number(d.max)},
            {"mean", number(d.mean)},
            {"band", {number(d.band_lo), number(d.band_hi)}},
            {"in_band", d.in_band},
            {"share_in_band", d.share_in_band()},
            {"histogram", {{"lo", number(d.hist_lo)}, {"hi", number(d.hist_hi)}, {"bins", bins}}}};
}

nlohmann::json to_json(const QualityReport& r) {
    nlohmann::json surfaces = nlohmann::json::array();
    for (const SurfaceQuality& s : r.surfaces) {
        surfaces.push_back(surface_json(s));
    }
    nlohmann::json examples = nlohmann::json::array();
    for (const auto& e : r.self_intersection_examples) {
        examples.push_back({e[0], e[1], e[2], e[3]});
    }
    return {{"normalised", r.normalised},
            {"overall", surface_json(r.overall)},
            {"surfaces", surfaces},
            {"self_intersecting_pairs", r.self_intersecting_pairs},
            {"self_intersecting_pairs_within_surfaces", r.self_intersecting_within},
            {"self_intersecting_pairs_between_surfaces",
             r.self_intersecting_pairs - r.self_intersecting_within},
            {"self_intersection_examples", examples},
            {"regions", r.regions}};
}

}  // namespace geomesh
