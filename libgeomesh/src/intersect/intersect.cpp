// gm-intersect's driver (paper sec. 3.1-3.3, Algorithm 1): input checks, insertion order, the
// domain's bounding faces, the exact corefinement (corefine.cpp), welding into the link layer,
// removal of what lies outside the domain, cleanup of slivers, and the report. Regions are
// found in regions.cpp.

#include "geomesh/intersect.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "geomesh/core/assemble.h"
#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/core/topology_ops.h"
#include "geomesh/quality.h"
#include "intersect/corefine.h"
#include "intersect/snap.h"

namespace geomesh {

const std::vector<ParamField<IntersectParams>>& intersect_fields() {
    using P = IntersectParams;
    static const std::vector<ParamField<P>> fields = {
        {"box", &P::box, "domain box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX"},
        {"polygon", &P::polygon,
         "domain polygon file (x y [z] per line, RMS .pol accepted), extruded vertically"},
        {"top", &P::top, "with --polygon: one z level of the extrusion"},
        {"bottom", &P::bottom, "with --polygon: the other z level"},
        {"spacing", &P::spacing,
         "edge length of the bounding faces [model units]; 0 = median input edge length"},
        {"order", &P::order,
         "comma-separated surface names to insert first (then faults, the rest, the domain)"},
        {"repair_self_intersections", &P::repair_self_intersections,
         "resolve a surface's own self-intersections (CGAL autorefine) instead of refusing it"},
        {"allow_outside", &P::allow_outside,
         "drop surfaces wholly outside the domain (with a warning) instead of refusing"},
        {"snap_tolerance", &P::snap_tolerance,
         "vertices closer than this to another surface become common vertices [model units]; "
         "0 = 1e-7 of the model's bounding diagonal; every snap is checked not to fold a face "
         "or make the surface intersect itself"},
        {"cleanup", &P::cleanup, "remove slivers and tiny edges left by the intersection"},
        {"sliver_angle_deg", &P::sliver_angle_deg,
         "(0,30): cleanup acts on triangles with an angle below this [deg]"},
        {"tiny_edge_rel", &P::tiny_edge_rel,
         "(0,0.5): and on edges shorter than this fraction of the surface's median edge"},
        {"trim", &P::trim,
         "remove pieces of horizons beyond a curve, with open edges, within this distance of "
         "it (extensions, overshoots); 0 = off"},
        {"stratigraphy", &P::stratigraphy,
         "stratigraphic order, youngest first: NAME[:conformable|erode|onlap],...; where two "
         "horizons cross, the younger one's rule says which piece ends; empty = from the input "
         "(TSurf STRATIGRAPHIC_POSITION, else elevation, all conformable); files = the input "
         "order; none = off"},
        {"min_region_thickness", &P::min_region_thickness,
         "merge a region thinner than this (2 volume / area of its sides) into the neighbour "
         "it shares most horizon area with [model units]; 0 = off"},
        {"min_region_volume", &P::min_region_volume,
         "merge a region of less volume than this likewise [model units^3]; 0 = from "
         "min_region_volume_rel"},
        {"min_region_volume_rel", &P::min_region_volume_rel,
         "without min_region_volume: this fraction of the domain's volume (lenses where "
         "horizons touch); 0 = off"},
        {"min_piece_thickness_rel", &P::min_piece_thickness_rel,
         "where horizons touch and pinch a layer into pieces: merge a piece thinner (mean) "
         "than this fraction of the layer's largest piece likewise (a lens); 0 = off"},
        {"kind", &P::kind,
         "surface kinds before the files' and the names': KIND:NAME,...;KIND:NAME (fault or "
         "horizon)"},
    };
    return fields;
}

void validate(const IntersectParams& p) {
    if (!p.box.empty() && !p.polygon.empty()) {
        throw InvalidInput("give either a box or a polygon, not both");
    }
    if (!p.polygon.empty() &&
        !(std::isfinite(p.top) && std::isfinite(p.bottom) && p.top != p.bottom)) {
        throw InvalidInput("a polygon domain needs --top and --bottom at different levels");
    }
    if (!(std::isfinite(p.spacing) && p.spacing >= 0.0)) {
        throw InvalidInput("spacing must be >= 0 (0 = from the input), got " +
                           std::to_string(p.spacing));
    }
    if (!(std::isfinite(p.snap_tolerance) && p.snap_tolerance >= 0.0)) {
        throw InvalidInput("snap_tolerance must be >= 0 (0 = automatic)");
    }
    if (!(p.sliver_angle_deg > 0.0 && p.sliver_angle_deg < 30.0)) {
        throw InvalidInput("sliver_angle_deg must be in (0, 30)");
    }
    if (!(p.tiny_edge_rel > 0.0 && p.tiny_edge_rel < 0.5)) {
        throw InvalidInput("tiny_edge_rel must be in (0, 0.5)");
    }
    if (!(std::isfinite(p.trim) && p.trim >= 0.0)) {
        throw InvalidInput("trim must be >= 0 (0 = off)");
    }
    if (!(std::isfinite(p.min_region_thickness) && p.min_region_thickness >= 0.0)) {
        throw InvalidInput("min_region_thickness must be >= 0 (0 = off)");
    }
    if (!(std::isfinite(p.min_region_volume) && p.min_region_volume >= 0.0)) {
        throw InvalidInput("min_region_volume must be >= 0 (0 = from min_region_volume_rel)");
    }
    if (!(p.min_piece_thickness_rel >= 0.0 && p.min_piece_thickness_rel < 1.0)) {
        throw InvalidInput("min_piece_thickness_rel must be in [0, 1) (0 = off)");
    }
    if (!(p.min_region_volume_rel >= 0.0 && p.min_region_volume_rel < 1.0)) {
        throw InvalidInput("min_region_volume_rel must be in [0, 1) (0 = off)");
    }
    if (p.stratigraphy != "none" && p.stratigraphy != "files") parse_stratigraphy(p.stratigraphy);
}

nlohmann::ordered_json to_json(const IntersectParams& p) {
    nlohmann::ordered_json j = params_to_json(p, intersect_fields());
    j["region_names"] = p.region_names;
    return j;
}

void normalize_intersect_json(nlohmann::json& j) {
    // Structured spellings of two string keys.
    if (j.is_object() && j.contains("stratigraphy") && j["stratigraphy"].is_array()) {
        std::string text;
        for (const auto& e : j["stratigraphy"]) {
            std::string item;
            if (e.is_string()) {
                item = e.get<std::string>();
            } else if (e.is_object() && e.contains("name") && e["name"].is_string()) {
                item = e["name"].get<std::string>();
                if (e.contains("rule")) {
                    if (!e["rule"].is_string()) {
                        throw InvalidInput("'stratigraphy': the rule of '" + item +
                                           "' must be a string");
                    }
                    item += ":" + e["rule"].get<std::string>();
                }
            } else {
                throw InvalidInput(
                    "'stratigraphy' entries must be \"NAME[:rule]\" or {\"name\", \"rule\"}");
            }
            text += (text.empty() ? "" : ",") + item;
        }
        j["stratigraphy"] = text;
    }
    if (j.is_object() && j.contains("kind") && j["kind"].is_object()) {
        std::map<std::string, std::string> groups;
        for (auto it = j["kind"].begin(); it != j["kind"].end(); ++it) {
            if (!it->is_string()) {
                throw InvalidInput("'kind." + it.key() + "' must be a string (fault or horizon)");
            }
            std::string& g = groups[it->get<std::string>()];
            g += (g.empty() ? "" : ",") + it.key();
        }
        std::string text;
        for (const auto& [kind, names] : groups)
            text += (text.empty() ? "" : ";") + kind + ":" + names;
        j["kind"] = text;
    }
}

void intersect_from_json(IntersectParams& p, const nlohmann::json& j_in) {
    nlohmann::json j = j_in;
    normalize_intersect_json(j);
    params_from_json(p, intersect_fields(), j, {"region_names"});
    if (j.contains("region_names")) {
        const nlohmann::json& names = j["region_names"];
        if (!names.is_object()) {
            throw InvalidInput("'region_names' must be an object {\"auto name or id\": \"name\"}");
        }
        for (auto it = names.begin(); it != names.end(); ++it) {
            if (!it->is_string()) {
                throw InvalidInput("'region_names." + it.key() + "' must be a string");
            }
            p.region_names[it.key()] = it->get<std::string>();
        }
    }
}

// --- the domain ---------------------------------------------------------------------------------

Domain make_domain(const IntersectParams& params) {
    Domain d;
    if (!params.box.empty()) {
        std::string s = params.box;
        for (char& c : s) {
            if (c == ',') c = ' ';
        }
        std::istringstream in(s);
        std::vector<double> v;
        double x;
        while (in >> x) v.push_back(x);
        if (!in.eof() || v.size() != 6 ||
            !std::all_of(v.begin(), v.end(), [](double t) { return std::isfinite(t); })) {
            throw InvalidInput("box must be XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (six numbers), got '" +
                               params.box + "'");
        }
        d.kind = Domain::Kind::box;
        d.lo = Vec3(v[0], v[1], v[2]);
        d.hi = Vec3(v[3], v[4], v[5]);
        for (int k = 0; k < 3; ++k) {
            if (!(d.lo[k] < d.hi[k])) {
                throw InvalidInput("box '" + params.box + "': minimum " + "XYZ"[k] +
                                   " must be below maximum " + "XYZ"[k]);
            }
        }
        return d;
    }
    if (!params.polygon.empty()) {
        d.kind = Domain::Kind::polygon;
        d.polygon = read_polygon(params.polygon);
        const auto crossing = detail::polygon_crossing(d.polygon);
        if (crossing[0] >= 0) {
            const auto& p = d.polygon;
            auto at = [&](int i) {
                char buf[96];
                std::snprintf(buf, sizeof buf, "(%.3f, %.3f)", p[i][0], p[i][1]);
                return std::string(buf);
            };
            const int n = int(p.size());
            if (crossing[0] == crossing[1]) {
                throw InvalidInput("polygon '" + params.polygon + "' is not simple: point " +
                                   std::to_string(crossing[0] + 1) + " " + at(crossing[0]) +
                                   " repeats the next one");
            }
            throw InvalidInput("polygon '" + params.polygon + "' is not simple: edge " +
                               std::to_string(crossing[0] + 1) + " " + at(crossing[0]) + "-" +
                               at((crossing[0] + 1) % n) + " crosses edge " +
                               std::to_string(crossing[1] + 1) + " " + at(crossing[1]) + "-" +
                               at((crossing[1] + 1) % n));
        }
        const int o = detail::polygon_orientation(d.polygon);
        if (o == 0) throw InvalidInput("polygon '" + params.polygon + "' has no area");
        if (o < 0) std::reverse(d.polygon.begin(), d.polygon.end());
        d.lo = Vec3(d.polygon[0][0], d.polygon[0][1], std::min(params.top, params.bottom));
        d.hi = Vec3(d.polygon[0][0], d.polygon[0][1], std::max(params.top, params.bottom));
        for (const auto& q : d.polygon) {
            d.lo[0] = std::min(d.lo[0], q[0]);
            d.lo[1] = std::min(d.lo[1], q[1]);
            d.hi[0] = std::max(d.hi[0], q[0]);
            d.hi[1] = std::max(d.hi[1], q[1]);
        }
    }
    return d;
}

namespace {

/// lo + (hi - lo) * i / n with the ends exact, so that faces sharing an edge share its points.
double lerp(double lo, double hi, int i, int n) {
    if (i == 0) return lo;
    if (i == n) return hi;
    return lo + (hi - lo) * (double(i) / double(n));
}

int divisions(double length, double spacing) {
    const double n = std::ceil(length / spacing - 1e-9);
    if (n > 4000.0) {
        throw InvalidInput("spacing " + std::to_string(spacing) +
                           " is too small for a domain side of " + std::to_string(length) +
                           " (more than 4000 divisions)");
    }
    return std::max(1, int(n));
}

/// A structured grid face: point(i, j) for i <= nu, j <= nv; normals along d/di x d/dj.
void add_grid(
    RawModel& raw, RawSurface& s, int nu, int nv, const std::function<Vec3(int, int)>& point) {
    const int base = int(raw.points.size());
    for (int j = 0; j <= nv; ++j) {
        for (int i = 0; i <= nu; ++i) raw.points.push_back(point(i, j));
    }
    auto id = [&](int i, int j) { return base + j * (nu + 1) + i; };
    for (int j = 0; j < nv; ++j) {
        for (int i = 0; i < nu; ++i) {
            // Alternate the diagonal so that the grid has no preferred direction.
            if ((i + j) % 2 == 0) {
                s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
                s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
            } else {
                s.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
                s.triangles.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
            }
        }
    }
}

double point_segment_distance(const std::array<double, 2>& p,
                              const std::array<double, 2>& a,
                              const std::array<double, 2>& b) {
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double l2 = dx * dx + dy * dy;
    double t = l2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return std::hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

bool inside_polygon(const std::vector<std::array<double, 2>>& poly, double x, double y) {
    bool in = false;
    for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
        const auto& a = poly[i];
        const auto& b = poly[j];
        if ((a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0]) {
            in = !in;
        }
    }
    return in;
}

/// Whether p lies in the closed domain (points within a relative 1e-9 of its boundary count as
/// inside).
bool inside_domain(const Domain& d, const Vec3& p) {
    const double eps = 1e-9 * (d.hi - d.lo).norm();
    for (int k = 0; k < 3; ++k) {
        if (p[k] < d.lo[k] - eps || p[k] > d.hi[k] + eps) return false;
    }
    if (d.kind != Domain::Kind::polygon) return true;
    if (inside_polygon(d.polygon, p[0], p[1])) return true;
    for (std::size_t e = 0; e < d.polygon.size(); ++e) {
        if (point_segment_distance({p[0], p[1]}, d.polygon[e],
                                   d.polygon[(e + 1) % d.polygon.size()]) <= eps) {
            return true;
        }
    }
    return false;
}

}  // namespace

Model bounding_surfaces(const Domain& domain, double spacing) {
    if (domain.kind == Domain::Kind::none) return Model{};
    if (!(spacing > 0.0)) throw InvalidInput("bounding faces need a spacing > 0");
    RawModel raw;
    raw.source = "domain";
    const Vec3 lo = domain.lo, hi = domain.hi;
    auto surface = [&](const std::string& name) -> RawSurface& {
        RawSurface s;
        s.name = name;
        s.kind = SurfaceKind::boundary;
        s.info["domain"] = "1";
        raw.surfaces.push_back(std::move(s));
        return raw.surfaces.back();
    };
    if (domain.kind == Domain::Kind::box) {
        // Axis a fixed at lo or hi; (u, v) chosen so that u x v points into the box.
        struct Side {
            const char* name;
            int a, u, v;
            bool at_hi;
        };
        const Side sides[] = {{"domain_xmin", 0, 1, 2, false}, {"domain_xmax", 0, 2, 1, true},
                              {"domain_ymin", 1, 2, 0, false}, {"domain_ymax", 1, 0, 2, true},
                              {"domain_zmin", 2, 0, 1, false}, {"domain_zmax", 2, 1, 0, true}};
        for (const Side& sd : sides) {
            RawSurface& s = surface(sd.name);
            const int nu = divisions(hi[sd.u] - lo[sd.u], spacing);
            const int nv = divisions(hi[sd.v] - lo[sd.v], spacing);
            add_grid(raw, s, nu, nv, [&](int i, int j) {
                Vec3 p;
                p[sd.a] = sd.at_hi ? hi[sd.a] : lo[sd.a];
                p[sd.u] = lerp(lo[sd.u], hi[sd.u], i, nu);
                p[sd.v] = lerp(lo[sd.v], hi[sd.v], j, nv);
                return p;
            });
        }
    } else {
        const auto& poly = domain.polygon;
        const int n = int(poly.size());
        const int nz = divisions(hi[2] - lo[2], spacing);
        std::vector<std::array<double, 2>> ring;  // cap boundary = the walls' rows
        // One surface for all the walls (welded along the polygon's corners): a wall per edge
        // would multiply the intersection work by the number of edges.
        const std::size_t walls = raw.surfaces.size();
        surface("domain_walls");
        for (int e = 0; e < n; ++e) {
            const auto& p = poly[e];
            const auto& q = poly[(e + 1) % n];
            const int nh = divisions(std::hypot(q[0] - p[0], q[1] - p[1]), spacing);
            RawSurface& s = raw.surfaces[walls];
            // i along z, j along the edge: z x edge points to the left = inside (ccw polygon).
            add_grid(raw, s, nz, nh, [&](int i, int j) {
                return Vec3(lerp(p[0], q[0], j, nh), lerp(p[1], q[1], j, nh),
                            lerp(lo[2], hi[2], i, nz));
            });
            for (int j = 0; j < nh; ++j) {
                ring.push_back({lerp(p[0], q[0], j, nh), lerp(p[1], q[1], j, nh)});
            }
        }
        // Interior points on a triangular lattice, away from the boundary.
        std::vector<std::array<double, 2>> interior;
        const double row = spacing * std::sqrt(3.0) / 2.0;
        const int rows = divisions(hi[1] - lo[1], row);
        const int cols = divisions(hi[0] - lo[0], spacing) + 1;
        if (double(rows) * double(cols) > 2.5e7)
            throw InvalidInput("spacing too small for the polygon");
        for (int r = 1; r < rows; ++r) {
            const double y = lo[1] + row * r;
            for (int c = 0; c <= cols; ++c) {
                const double x = lo[0] + spacing * (c + (r % 2 ? 0.5 : 0.0));
                if (!inside_polygon(poly, x, y)) continue;
                double dmin = std::numeric_limits<double>::infinity();
                for (int e = 0; e < n && dmin >= 0.6 * spacing; ++e) {
                    dmin =
                        std::min(dmin, point_segment_distance({x, y}, poly[e], poly[(e + 1) % n]));
                }
                if (dmin >= 0.6 * spacing) interior.push_back({x, y});
            }
        }
        const auto tris = detail::triangulate_polygon(ring, interior);
        for (int cap = 0; cap < 2; ++cap) {
            RawSurface& s = surface(cap == 0 ? "domain_zmin" : "domain_zmax");
            const double z = cap == 0 ? lo[2] : hi[2];
            const int base = int(raw.points.size());
            for (const auto& p : ring) raw.points.push_back(Vec3(p[0], p[1], z));
            for (const auto& p : interior) raw.points.push_back(Vec3(p[0], p[1], z));
            for (const auto& t : tris) {
                // Counter-clockwise from +z: normal up, into the domain at the bottom.
                if (cap == 0) {
                    s.triangles.push_back({base + t[0], base + t[1], base + t[2]});
                } else {
                    s.triangles.push_back({base + t[0], base + t[2], base + t[1]});
                }
            }
        }
    }
    for (RawSurface& s : raw.surfaces) {
        s.triangle_patch.assign(s.triangles.size(), -1);
    }
    AssembleOptions opt;
    opt.orient = false;
    return assemble(std::move(raw), opt);
}

// --- intersect() --------------------------------------------------------------------------------

namespace {

double median_edge_length(const Model& model) {
    std::vector<double> len;
    for (const Surface& s : model.surfaces) {
        for (auto e : s.mesh.edges()) len.push_back(s.mesh.calc_edge_length(e));
    }
    if (len.empty()) return 0.0;
    std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
    return len[len.size() / 2];
}

/// Refuses degenerate triangles and (unless they are to be repaired) self-intersections,
/// naming the surface, the triangle and where it is. Returns the surfaces that self-intersect.
std::vector<char> check_inputs(const Model& model,
                               bool repair,
                               std::vector<std::string>& warnings) {
    std::vector<char> self(model.surfaces.size(), 0);
    for (std::size_t i = 0; i < model.surfaces.size(); ++i) {
        const Surface& s = model.surfaces[i];
        if (s.mesh.n_faces() == 0) throw InvalidInput("surface '" + s.name + "' has no triangle");
        for (auto f : s.mesh.faces()) {
            auto it = s.mesh.cfv_iter(f);
            const Vec3 a = s.mesh.point(*it), b = s.mesh.point(*++it), c = s.mesh.point(*++it);
            if (collinear(a, b, c)) {
                throw InvalidInput("surface '" + s.name + "': triangle " + std::to_string(f.idx()) +
                                   " at " + format_point((a + b + c) / 3.0) +
                                   " is degenerate (zero area); remove it first (gm-remesh "
                                   "repairs such triangles)");
            }
        }
        Model one;
        one.surfaces.push_back(s);
        one.rebuild_links();
        std::vector<std::array<std::size_t, 4>> examples;
        const std::size_t pairs = count_self_intersections(one, &examples, 1);
        if (pairs == 0) continue;
        self[i] = 1;
        const FaceHandle f{int(examples[0][1])};
        auto it = s.mesh.cfv_iter(f);
        const Vec3 a = s.mesh.point(*it), b = s.mesh.point(*++it), c = s.mesh.point(*++it);
        const std::string msg =
            "surface '" + s.name + "' intersects itself: " + std::to_string(pairs) +
            " pairs of its triangles cross (e.g. " + std::to_string(examples[0][1]) + " and " +
            std::to_string(examples[0][3]) + " near " + format_point((a + b + c) / 3.0) + ")";
        if (!repair) {
            throw InvalidInput(msg + "; --repair-self-intersections resolves them");
        }
        warnings.push_back(msg + "; resolved by refinement (--repair-self-intersections)");
    }
    return self;
}

std::vector<std::size_t> insertion_order(const Model& model, const std::string& order) {
    std::vector<std::size_t> out;
    std::vector<char> used(model.surfaces.size(), 0);
    std::string list = order;
    for (char& c : list) {
        if (c == ',') c = '\n';
    }
    std::istringstream in(list);
    std::string name;
    while (std::getline(in, name)) {
        name.erase(0, name.find_first_not_of(" \t"));
        name.erase(name.find_last_not_of(" \t") + 1);
        if (name.empty()) continue;
        const int i = model.find_surface(name);
        if (i < 0) {
            std::string known;
            for (const Surface& s : model.surfaces) known += (known.empty() ? "" : ", ") + s.name;
            throw InvalidInput("order: no surface is called '" + name + "' (surfaces: " + known +
                               ")");
        }
        if (!used[i]) out.push_back(std::size_t(i));
        used[i] = 1;
    }
    auto rank = [&](const Surface& s) {
        if (s.info.count("domain")) return 3;
        if (s.kind == SurfaceKind::fault) return 0;
        if (s.kind == SurfaceKind::boundary) return 2;
        return 1;
    };
    for (int r = 0; r < 4; ++r) {
        for (std::size_t i = 0; i < model.surfaces.size(); ++i) {
            if (!used[i] && rank(model.surfaces[i]) == r) {
                out.push_back(i);
                used[i] = 1;
            }
        }
    }
    return out;
}

detail::SoupSurface to_soup(const Surface& s) {
    detail::SoupSurface out;
    out.name = s.name;
    std::vector<int> index(s.mesh.n_vertices(), -1);
    for (auto v : s.mesh.vertices()) {
        index[v.idx()] = int(out.points.size());
        out.points.push_back(s.mesh.point(v));
    }
    for (auto f : s.mesh.faces()) {
        std::array<int, 3> t{};
        int k = 0;
        for (auto v : s.mesh.fv_range(f)) t[k++] = index[v.idx()];
        out.triangles.push_back(t);
    }
    return out;
}

/// Exact intersection points rounded to doubles: where surfaces touch or cross at a grazing
/// angle, the curve is made of segments a few rounding errors long, and rounding folds the tiny
/// triangles around them. Every edge shorter than `eps` is collapsed, in every surface that holds
/// it (the link layer), onto its more shared end.
std::size_t collapse_micro_edges(Model& model, double eps) {
    std::size_t collapsed = 0;
    for (int pass = 0; pass < 5; ++pass) {
        std::size_t changed = 0;
        model.rebuild_links();
        for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
            TriMesh& m = model.surfaces[si].mesh;
            const auto& node = model.surfaces[si].prop.node;
            for (auto e : m.edges()) {
                if (m.status(e).deleted() || m.calc_edge_length(e) >= eps) continue;
                HalfedgeHandle h = m.halfedge_handle(e, 0);
                // The end that occurs in fewer surfaces goes; ties: the larger node id.
                auto weight = [&](VertexHandle v) {
                    const int n = m.property(node, v);
                    return std::pair<std::size_t, int>(model.links.occurrences(n).size(), -n);
                };
                if (weight(m.from_vertex_handle(h)) > weight(m.to_vertex_handle(h))) {
                    h = m.opposite_halfedge_handle(h);
                }
                for (int k = 0; k < 2; ++k, h = m.opposite_halfedge_handle(h)) {
                    if (!can_collapse(model, int(si), h)) continue;
                    collapse_edge(model, int(si), h, m.point(m.to_vertex_handle(h)));
                    ++changed;
                    break;
                }
            }
        }
        model.garbage_collection();
        collapsed += changed;
        if (changed == 0) break;
    }
    return collapsed;
}

/// Cleanup (paper sec. 3.3: "local mesh improvement using edge swap and edge collapse ... in the
/// vicinity of the modified elements preserving the established intersection edge"): collapses
/// tiny edges whose removed end is a plain interior node (never a curve, boundary or linked
/// node), and flips interior edges of slivers, where the result is better and the surface does
/// not turn.
void cleanup(Model& model, const IntersectParams& params, IntersectReport& report) {
    const double min_angle = params.sliver_angle_deg;
    for (int pass = 0; pass < 3; ++pass) {
        std::size_t changed = 0;
        model.rebuild_links();
        BoxIndex index = face_index(model);
        auto key = [](int s, FaceHandle f) {
            return (std::uint64_t(s) << 32) | std::uint64_t(f.idx());
        };
        auto face_of = [&](int s, FaceHandle f, std::array<Vec3, 3>& p, std::array<int, 3>& n) {
            const Surface& sf = model.surfaces[s];
            int j = 0;
            for (auto v : sf.mesh.fv_range(f)) {
                p[j] = sf.mesh.point(v);
                n[j++] = sf.mesh.property(sf.prop.node, v);
            }
        };
        // Whether triangle (p, n) would meet a face of the model other than those in `skip`.
        auto meets = [&](const std::array<Vec3, 3>& p, const std::array<int, 3>& n,
                         const std::vector<std::uint64_t>& skip) {
            Box3 b;
            for (const Vec3& x : p) b.extend(x);
            for (std::uint64_t id : index.query(b)) {
                if (std::find(skip.begin(), skip.end(), id) != skip.end()) continue;
                const int s = int(id >> 32);
                const FaceHandle g{int(id & 0xffffffffu)};
                if (model.surfaces[s].mesh.status(g).deleted()) continue;
                std::array<Vec3, 3> q;
                std::array<int, 3> m;
                face_of(s, g, q, m);
                if (triangles_meet(p, n, q, m)) return true;
            }
            return false;
        };
        for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
            Surface& s = model.surfaces[si];
            TriMesh& m = s.mesh;
            std::vector<double> len;
            for (auto e : m.edges()) len.push_back(m.calc_edge_length(e));
            if (len.empty()) continue;
            std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
            const double tiny = params.tiny_edge_rel * len[len.size() / 2];
            auto fixed = [&](VertexHandle v) {
                return m.is_boundary(v) || model.links.is_linked(m.property(s.prop.node, v));
            };
            auto face_min_angle = [&](FaceHandle f) {
                auto it = m.cfv_iter(f);
                const Vec3 a = m.point(*it), b = m.point(*++it), c = m.point(*++it);
                const auto ang = triangle_angles_deg(a, b, c);
                return std::min({ang[0], ang[1], ang[2]});
            };
            // Collapses of tiny edges whose removed end is a free node of this surface.
            for (auto e : m.edges()) {
                if (m.status(e).deleted()) continue;
                if (m.calc_edge_length(e) >= tiny) continue;
                for (int k = 0; k < 2; ++k) {
                    const HalfedgeHandle h = m.halfedge_handle(e, k);
                    const VertexHandle from = m.from_vertex_handle(h), to = m.to_vertex_handle(h);
                    if (fixed(from)) continue;
                    if (!can_collapse(model, int(si), h).reason.empty()) continue;
                    // The faces around `from` may not flip, degenerate or meet another face.
                    bool ok = true;
                    const Vec3 target = m.point(to);
                    const int to_node = m.property(s.prop.node, to);
                    std::vector<std::uint64_t> around;
                    for (auto f : m.vf_range(from)) around.push_back(key(int(si), f));
                    for (auto f : m.vf_range(from)) {
                        std::array<Vec3, 3> p;
                        std::array<int, 3> n;
                        face_of(int(si), f, p, n);
                        if (std::find(n.begin(), n.end(), to_node) != n.end()) continue;
                        const Vec3 n0 = (p[1] - p[0]) % (p[2] - p[0]);
                        for (int q = 0; q < 3; ++q) {
                            if (n[q] == m.property(s.prop.node, from)) {
                                p[q] = target;
                                n[q] = to_node;
                            }
                        }
                        const Vec3 n1 = (p[1] - p[0]) % (p[2] - p[0]);
                        if (collinear(p[0], p[1], p[2]) ||
                            (n0 | n1) <= 0.5 * n0.norm() * n1.norm() || meets(p, n, around)) {
                            ok = false;
                            break;
                        }
                    }
                    if (!ok) continue;
                    collapse_edge(model, int(si), h, target);
                    for (auto f : m.vf_range(to)) index.update(key(int(si), f), face_box(m, f));
                    ++report.collapses;
                    ++changed;
                    break;
                }
            }
            // Flips of the longest edge of slivers, inside the surface, off the curves.
            for (auto f : m.faces()) {
                if (m.status(f).deleted() || face_min_angle(f) >= min_angle) continue;
                HalfedgeHandle longest;
                double best = -1.0;
                for (auto h : m.fh_range(f)) {
                    const double l = m.calc_edge_length(h);
                    if (l > best) {
                        best = l;
                        longest = h;
                    }
                }
                const EdgeHandle e = m.edge_handle(longest);
                if (!can_flip(model, int(si), e).reason.empty()) continue;
                const HalfedgeHandle h0 = longest, h1 = m.opposite_halfedge_handle(longest);
                const VertexHandle va = m.from_vertex_handle(h0), vb = m.to_vertex_handle(h0);
                const VertexHandle vc = m.to_vertex_handle(m.next_halfedge_handle(h0));
                const VertexHandle vd = m.to_vertex_handle(m.next_halfedge_handle(h1));
                const Vec3 a = m.point(va), b = m.point(vb), c = m.point(vc), d = m.point(vd);
                // Before: (a, b, c) and (b, a, d); after: (c, a, d) and (d, b, c).
                const Vec3 n1 = (b - a) % (c - a), n2 = (a - b) % (d - b);
                const Vec3 m1 = (a - c) % (d - c), m2 = (b - d) % (c - d);
                if (collinear(c, a, d) || collinear(d, b, c)) continue;
                if ((m1 | n1) <= 0.0 || (m2 | n2) <= 0.0 || (m1 | m2) <= 0.0) continue;
                // The two old faces must be nearly coplanar (the surface may not change).
                const double cosn = (n1 | n2) / (n1.norm() * n2.norm());
                if (cosn < std::cos(2.0 * M_PI / 180.0)) continue;
                const auto before = std::min(face_min_angle(f), face_min_angle(m.face_handle(h1)));
                const auto x1 = triangle_angles_deg(c, a, d), x2 = triangle_angles_deg(d, b, c);
                const double after = std::min({x1[0], x1[1], x1[2], x2[0], x2[1], x2[2]});
                if (after <= before) continue;
                auto node = [&](VertexHandle v) { return m.property(s.prop.node, v); };
                const std::vector<std::uint64_t> skip{key(int(si), f),
                                                      key(int(si), m.face_handle(h1))};
                if (meets({c, a, d}, {node(vc), node(va), node(vd)}, skip) ||
                    meets({d, b, c}, {node(vd), node(vb), node(vc)}, skip)) {
                    continue;
                }
                const FaceHandle g = m.face_handle(h1);
                flip_edge(model, int(si), e);
                index.update(key(int(si), f), face_box(m, f));
                index.update(key(int(si), g), face_box(m, g));
                ++report.flips;
                ++changed;
            }
        }
        model.garbage_collection();
        if (changed == 0) break;
    }
}

}  // namespace

IntersectReport intersect(Model& input,
                          const IntersectParams& params,
                          const IntersectProgress& progress) {
    validate(params);
    const auto t0 = std::chrono::steady_clock::now();
    IntersectReport report;
    if (input.surfaces.empty()) throw InvalidInput("no surface to intersect");
    Model model = input;  // the caller's model changes only when everything succeeded
    assign_kinds(model, params.kind);
    report.input_surfaces = model.surfaces.size();
    report.input_triangles = model.face_count();
    for (const Surface& s : model.surfaces) {
        if (!s.vertex_attributes.empty()) {
            report.warnings.push_back("surface '" + s.name +
                                      "': its vertex attributes are not carried through the "
                                      "intersection");
        }
    }
    const std::vector<char> self =
        check_inputs(model, params.repair_self_intersections, report.warnings);

    // The domain's faces join the model as boundary surfaces.
    const Domain domain = make_domain(params);
    if (domain.kind != Domain::Kind::none) {
        const double h = params.spacing > 0.0 ? params.spacing : median_edge_length(model);
        Model faces = bounding_surfaces(domain, h);
        int next_node = 0;
        for (const Surface& s : model.surfaces) {
            for (auto v : s.mesh.vertices())
                next_node = std::max(next_node, s.mesh.property(s.prop.node, v) + 1);
        }
        for (Surface& s : faces.surfaces) {
            if (model.find_surface(s.name) >= 0) {
                throw InvalidInput("the input has a surface called '" + s.name +
                                   "', the name of a bounding face of the domain");
            }
            Surface& t = model.add_surface(s.name, s.kind);
            t.info = s.info;
            const int base = next_node;
            for (auto v : s.mesh.vertices()) {
                const int node = base + s.mesh.property(s.prop.node, v);
                t.add_vertex(s.mesh.point(v), node);
                next_node = std::max(next_node, node + 1);
            }
            for (auto f : s.mesh.faces()) {
                std::array<VertexHandle, 3> vh;
                int k = 0;
                for (auto v : s.mesh.fv_range(f)) vh[k++] = VertexHandle(v.idx());
                t.add_face(vh[0], vh[1], vh[2], -1);
            }
        }
    }
    const bool bounded =
        std::any_of(model.surfaces.begin(), model.surfaces.end(),
                    [](const Surface& s) { return s.kind == SurfaceKind::boundary; });

    // Algorithm 1: insert the surfaces one at a time.
    const std::vector<std::size_t> order = insertion_order(model, params.order);
    const double tol = params.snap_tolerance > 0.0 ? params.snap_tolerance
                                                   : 1e-7 * detail::bounding_diagonal(model);
    report.snap_tolerance = tol;
    report.snapped_vertices = detail::snap_surfaces(model, order, tol);
    model.garbage_collection();
    std::vector<detail::SoupSurface> soups;
    for (std::size_t i : order) {
        soups.push_back(to_soup(model.surfaces[i]));
        soups.back().autorefine = i < self.size() && self[i];
        report.insertion_order.push_back(model.surfaces[i].name);
    }
    detail::CorefineStats stats;
    detail::corefine_all(soups, &stats, progress);
    report.pairs_overlapping = stats.pairs_overlapping;
    report.pairs_intersecting = stats.pairs_intersecting;
    report.covered_triangles = stats.covered_triangles;
    report.repaired_surfaces = stats.self_intersecting_surfaces;
    report.repaired_pieces = stats.self_intersecting_pieces;
    report.seconds_corefine = stats.seconds;

    // Weld: one node per distinct point, in every surface that holds it.
    RawModel raw;
    raw.source = "intersection";
    raw.meta = model.meta;
    std::map<std::array<double, 3>, int> node_of_point;
    for (std::size_t k = 0; k < order.size(); ++k) {
        const Surface& src = model.surfaces[order[k]];
        const detail::SoupSurface& soup = soups[k];
        RawSurface s;
        s.name = src.name;
        s.kind = src.kind;
        s.id = src.id;
        s.info = src.info;
        std::vector<int> index(soup.points.size());
        for (std::size_t v = 0; v < soup.points.size(); ++v) {
            const Vec3& p = soup.points[v];
            auto [it, fresh] =
                node_of_point.try_emplace({p[0], p[1], p[2]}, int(raw.points.size()));
            if (fresh) raw.points.push_back(p);
            index[v] = it->second;
        }
        for (const auto& t : soup.triangles) {
            s.triangles.push_back({index[t[0]], index[t[1]], index[t[2]]});
        }
        if (s.triangles.empty()) {
            report.warnings.push_back("surface '" + s.name +
                                      "' lies wholly on earlier surfaces and was dropped");
            continue;
        }
        s.triangle_patch.assign(s.triangles.size(), -1);
        raw.surfaces.push_back(std::move(s));
    }
    AssembleOptions opt;
    opt.orient = false;
    AssembleReport repairs;
    Model out = assemble(std::move(raw), opt, &repairs);
    for (const std::string& w : repairs.warnings)
        report.warnings.push_back("after intersection: " + w);
    report.micro_collapses = collapse_micro_edges(out, 0.01 * tol);

    // Remove what lies outside the domain. The intersection cut every surface at the domain's
    // faces, so each patch lies wholly inside or outside: a box or polygon domain decides by a
    // point of the patch's largest face (on the boundary = inside: a surface lying on a domain
    // face is kept, the face gave way); bounding surfaces from the input decide by the regions
    // (a patch with the outside on both sides).
    const auto t_regions = std::chrono::steady_clock::now();
    identify_regions(out, {});
    if (bounded) {
        std::map<int, std::array<bool, 2>> universe_side;  // patch -> [front, back] in universe
        for (const Region& r : out.regions) {
            if (!r.is_universe) continue;
            for (const RegionSide& side : r.sides)
                universe_side[side.patch][side.front ? 0 : 1] = true;
        }
        std::map<int, bool> patch_outside;
        if (domain.kind != Domain::Kind::none) {
            std::map<int, std::pair<double, Vec3>> largest;  // patch -> (area, centroid)
            for (const Surface& s : out.surfaces) {
                if (s.kind == SurfaceKind::boundary) continue;
                for (auto f : s.mesh.faces()) {
                    auto it = s.mesh.cfv_iter(f);
                    const Vec3 a = s.mesh.point(*it), b = s.mesh.point(*++it),
                               c = s.mesh.point(*++it);
                    const double area = ((b - a) % (c - a)).norm();
                    auto& best = largest[s.mesh.property(s.prop.patch, f)];
                    if (area > best.first) best = {area, (a + b + c) / 3.0};
                }
            }
            for (const auto& [patch, best] : largest) {
                patch_outside[patch] = !inside_domain(domain, best.second);
            }
        } else {
            for (const auto& [patch, sides] : universe_side)
                patch_outside[patch] = sides[0] && sides[1];
        }
        std::vector<std::string> emptied;
        for (Surface& s : out.surfaces) {
            if (s.kind == SurfaceKind::boundary) continue;
            std::size_t removed = 0;
            for (auto f : s.mesh.faces()) {
                const auto it = patch_outside.find(s.mesh.property(s.prop.patch, f));
                if (it != patch_outside.end() && it->second) {
                    s.mesh.delete_face(f, true);
                    ++removed;
                }
            }
            report.removed_outside += removed;
            if (removed == s.mesh.n_faces()) emptied.push_back(s.name);
        }
        out.garbage_collection();
        if (emptied.size() == std::size_t(std::count_if(out.surfaces.begin(), out.surfaces.end(),
                                                        [](const Surface& s) {
                                                            return s.kind != SurfaceKind::boundary;
                                                        }))) {
            if (domain.kind != Domain::Kind::none) {
                throw InvalidInput("no input surface reaches into the domain (box/polygon " +
                                   format_point(domain.lo) + " - " + format_point(domain.hi) + ")");
            }
        }
        if (!emptied.empty()) {
            std::string names;
            for (const std::string& n : emptied) names += (names.empty() ? "'" : ", '") + n + "'";
            if (!params.allow_outside) {
                throw InvalidInput("surface(s) " + names +
                                   " lie wholly outside the domain (--allow-outside drops them)");
            }
            report.warnings.push_back("dropped, wholly outside the domain: " + names);
            report.dropped_surfaces = emptied;
            out.surfaces.erase(
                std::remove_if(out.surfaces.begin(), out.surfaces.end(),
                               [](const Surface& s) { return s.mesh.n_faces() == 0; }),
                out.surfaces.end());
            out.rebuild_links();
        }
    }
    if (params.cleanup) cleanup(out, params, report);
    identify_regions(out);
    if (params.trim > 0.0) {
        const TrimReport tr = trim_overshoots(out, params.trim);
        report.trimmed_patches = tr.patches;
        report.trimmed_triangles = tr.triangles;
        report.trimmed = tr.examples;
        if (tr.patches > 0) identify_regions(out);
    }
    // Crossing horizons by stratigraphic rule, then sliver regions.
    report.stratigraphy = apply_stratigraphy(out, params.stratigraphy);
    for (const std::string& w : report.stratigraphy.warnings) report.warnings.push_back(w);
    std::vector<std::string> strat_order;
    for (const StratUnit& u : report.stratigraphy.order) strat_order.push_back(u.name);
    identify_regions(out, {}, strat_order);
    double min_volume = params.min_region_volume;
    if (min_volume == 0.0 && params.min_region_volume_rel > 0.0) {
        double total = 0.0;
        for (const RegionMeasure& m : measure_regions(out)) {
            if (!m.universe) total += m.volume;
        }
        min_volume = params.min_region_volume_rel * total;
    }
    report.merged = merge_sliver_regions(out, params.min_region_thickness, min_volume,
                                         params.min_piece_thickness_rel, {}, strat_order);
    for (const std::string& w : report.merged.warnings) report.warnings.push_back(w);
    identify_regions(out, params.region_names, strat_order);
    report.region_measures = measure_regions(out);
    report.seconds_regions =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_regions).count();

    // Figures of the result.
    report.output_triangles = out.face_count();
    const auto curves = out.links.curves(out);
    report.curves = curves.size();
    report.curve_edges = out.links.shared_edges().size();
    report.non_manifold_edges = out.links.non_manifold_edges(out).size();
    std::size_t open = 0;
    std::vector<std::string> open_examples;
    std::map<std::string, std::size_t> open_by_surface;
    double min_angle = 180.0;
    for (std::size_t si = 0; si < out.surfaces.size(); ++si) {
        const Surface& s = out.surfaces[si];
        for (auto e : s.mesh.edges()) {
            if (!s.mesh.is_boundary(e)) continue;
            const int a = s.mesh.property(s.prop.node,
                                          s.mesh.from_vertex_handle(s.mesh.halfedge_handle(e, 0)));
            const int b =
                s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(s.mesh.halfedge_handle(e, 0)));
            if (out.links.fan_size(out, NodePair::make(a, b)) != 1) continue;
            ++open;
            if (open_by_surface[s.name]++ == 0) {  // the first of each surface
                open_examples.push_back(s.name + " at " +
                                        format_point(s.mesh.calc_edge_midpoint(e)));
            }
        }
        for (auto f : s.mesh.faces()) {
            auto it = s.mesh.cfv_iter(f);
            const Vec3 a = s.mesh.point(*it), b = s.mesh.point(*++it), c = s.mesh.point(*++it);
            const auto ang = triangle_angles_deg(a, b, c);
            min_angle = std::min({min_angle, ang[0], ang[1], ang[2]});
        }
    }
    report.open_edges = open;
    report.min_angle_deg = min_angle;
    if (!bounded) {
        report.warnings.push_back(
            "no domain: nothing closes the model, so every volume is the universe and the " +
            std::to_string(open) +
            " open edges stay open; add --box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX or --polygon FILE "
            "--top Z --bottom Z (or surfaces of kind boundary)");
    }
    if (open > 0 && bounded) {
        std::string by, ex;
        for (const auto& [name, n] : open_by_surface)
            by += (by.empty() ? "" : ", ") + name + " " + std::to_string(n);
        for (std::size_t k = 0; k < open_examples.size() && k < 10; ++k)
            ex += (ex.empty() ? "" : "; ") + open_examples[k];
        report.warnings.push_back(std::to_string(open) +
                                  " open edges inside the domain (surface tips or gaps): " + by +
                                  "; e.g. " + ex);
    }
    std::vector<std::array<std::size_t, 4>> examples;
    report.self_intersecting_pairs = count_self_intersections(out, &examples, 3);
    if (report.self_intersecting_pairs > 0) {
        std::string ex;
        for (const auto& e : examples) {
            ex += (ex.empty() ? "" : "; ") + out.surfaces[e[0]].name + " #" + std::to_string(e[1]) +
                  " x " + out.surfaces[e[2]].name + " #" + std::to_string(e[3]);
        }
        report.warnings.push_back(std::to_string(report.self_intersecting_pairs) +
                                  " pairs of triangles of the result intersect (" + ex + ")");
    }
    input = std::move(out);
    report.seconds_total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return report;
}

nlohmann::ordered_json to_json(const IntersectReport& r, const Model& model) {
    nlohmann::ordered_json j;
    j["input_surfaces"] = r.input_surfaces;
    j["input_triangles"] = r.input_triangles;
    j["output_triangles"] = r.output_triangles;
    j["insertion_order"] = r.insertion_order;
    j["pairs_overlapping"] = r.pairs_overlapping;
    j["pairs_intersecting"] = r.pairs_intersecting;
    j["snap_tolerance"] = r.snap_tolerance;
    j["snapped_vertices"] = r.snapped_vertices;
    j["covered_triangles"] = r.covered_triangles;
    j["repaired_surfaces"] = r.repaired_surfaces;
    j["repaired_pieces"] = r.repaired_pieces;
    j["removed_outside_triangles"] = r.removed_outside;
    j["dropped_surfaces"] = r.dropped_surfaces;
    j["curves"] = r.curves;
    j["curve_edges"] = r.curve_edges;
    j["non_manifold_edges"] = r.non_manifold_edges;
    j["open_edges"] = r.open_edges;
    j["trimmed"] = {{"patches", r.trimmed_patches},
                    {"triangles", r.trimmed_triangles},
                    {"examples", r.trimmed}};
    {
        nlohmann::ordered_json order = nlohmann::ordered_json::array(),
                               cuts = nlohmann::ordered_json::array();
        for (const StratUnit& u : r.stratigraphy.order)
            order.push_back({{"name", u.name}, {"rule", std::string(to_string(u.rule))}});
        for (const auto& c : r.stratigraphy.cuts) {
            cuts.push_back({{"surface", c.surface},
                            {"by", c.by},
                            {"rule", std::string(to_string(c.rule))},
                            {"triangles", c.triangles},
                            {"area", c.area},
                            {"at", {c.at[0], c.at[1], c.at[2]}}});
        }
        j["stratigraphy"] = {{"source", r.stratigraphy.source}, {"order", order}, {"cuts", cuts}};
        nlohmann::ordered_json merged = nlohmann::ordered_json::array();
        for (const auto& m : r.merged.merged) {
            merged.push_back({{"region", m.region},
                              {"into", m.into},
                              {"volume", m.volume},
                              {"mean_thickness", m.mean_thickness},
                              {"triangles_removed", m.triangles}});
        }
        j["merged_regions"] = merged;
    }
    j["self_intersecting_pairs"] = r.self_intersecting_pairs;
    j["min_angle_deg"] = r.min_angle_deg;
    j["cleanup"] = {{"micro_edge_collapses", r.micro_collapses},
                    {"collapses", r.collapses},
                    {"flips", r.flips}};
    // Surfaces with their patches; patches with their two sides' regions.
    std::map<int, std::array<int, 2>> side_region;
    for (const Region& reg : model.regions) {
        for (const RegionSide& s : reg.sides) side_region[s.patch][s.front ? 0 : 1] = reg.id;
    }
    nlohmann::ordered_json surfaces = nlohmann::ordered_json::array();
    for (const Surface& s : model.surfaces) {
        nlohmann::ordered_json js;
        js["name"] = s.name;
        js["kind"] = std::string(to_string(s.kind));
        js["triangles"] = s.mesh.n_faces();
        std::vector<int> patches;
        for (const Patch& p : model.patches) {
            if (p.surface_id == s.id) patches.push_back(p.id);
        }
        js["patches"] = patches;
        surfaces.push_back(js);
    }
    j["surfaces"] = surfaces;
    nlohmann::ordered_json patches = nlohmann::ordered_json::array();
    for (const Patch& p : model.patches) {
        nlohmann::ordered_json jp;
        jp["id"] = p.id;
        jp["name"] = p.name;
        jp["surface"] = model.surfaces[model.surface_index(p.surface_id)].name;
        const auto it = side_region.find(p.id);
        const std::array<int, 2> sr =
            it == side_region.end() ? std::array<int, 2>{-1, -1} : it->second;
        jp["front_region"] = sr[0];
        jp["back_region"] = sr[1];
        bool universe = false;
        for (const Region& reg : model.regions) {
            if (reg.is_universe && (reg.id == sr[0] || reg.id == sr[1])) universe = true;
        }
        jp["two_sided"] = !universe && sr[0] >= 0 && sr[1] >= 0;
        patches.push_back(jp);
    }
    j["patches"] = patches;
    nlohmann::ordered_json regions = nlohmann::ordered_json::array();
    for (const Region& reg : model.regions) {
        nlohmann::ordered_json jr;
        jr["id"] = reg.id;
        jr["name"] = reg.name;
        jr["universe"] = reg.is_universe;
        nlohmann::ordered_json sides = nlohmann::ordered_json::array();
        std::set<std::string> bounding;
        for (const RegionSide& s : reg.sides) {
            sides.push_back(std::string(s.front ? "+" : "-") + std::to_string(s.patch));
            const Patch* p = model.find_patch(s.patch);
            if (p) bounding.insert(model.surfaces[model.surface_index(p->surface_id)].name);
        }
        jr["sides"] = sides;
        jr["bounding_surfaces"] = bounding;
        for (const RegionMeasure& m : r.region_measures) {
            if (m.id != reg.id || reg.is_universe) continue;
            jr["volume"] = m.volume;
            jr["side_area"] = m.area;
            jr["mean_thickness"] = m.mean_thickness;
        }
        regions.push_back(jr);
    }
    j["regions"] = regions;
    j["warnings"] = r.warnings;
    j["seconds"] = {{"corefine", r.seconds_corefine},
                    {"regions_and_cleanup", r.seconds_regions},
                    {"total", r.seconds_total}};
    j["seconds_total"] = r.seconds_total;
    return j;
}

}  // namespace geomesh
