// Crossing horizons resolved by stratigraphic rule, and sliver regions merged (after the
// intersection, on the conforming model). See intersect.h.
//
// The curves of the intersection split every horizon into patches, so where two horizons cross
// each patch of one lies wholly on one side of the other (within the other's footprint). For a
// younger horizon Y and an older one O that share a curve:
// - Y erodes: the patches of O above Y go (Y truncates what it cuts);
// - Y onlaps (or is conformable, where a crossing is an error of the data): the patches of Y
//   below O go (Y ends where it meets O).
// A patch's side is decided by vertical rays from points of its faces onto the other horizon
// (exact orientation predicates), weighted by face area.

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <unordered_set>

#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/intersect.h"

namespace geomesh {

namespace {

std::array<Vec3, 3> corners(const Surface& s, FaceHandle f) { return face_corners(s.mesh, f); }

/// Horizons (and extracted interfaces) take part in the rules by default; a surface of unknown
/// kind only when the order names it.
bool is_layer_surface(const Surface& s) {
    return s.kind == SurfaceKind::horizon || s.kind == SurfaceKind::extracted;
}

/// The faces of one surface by their horizontal footprint: which lie above or below a point.
class Footprint {
public:
    explicit Footprint(const Surface& s) : surf_(s), index_(cell_of(s)) {
        for (auto f : s.mesh.faces()) {
            if (s.mesh.status(f).deleted()) continue;
            const auto p = corners(s, f);
            if (orientation_xy(p[0], p[1], p[2]) == 0) continue;  // vertical: no footprint
            Box3 b;
            for (const Vec3& q : p) b.extend(Vec3(q[0], q[1], 0.0));
            index_.insert(static_cast<std::uint64_t>(f.idx()), b);
        }
    }
    /// +1 when x lies above the surface (larger z), -1 below, 0 on it or outside its footprint.
    /// Where several faces lie over x (a fold), the nearest in z decides.
    int side(const Vec3& x) const {
        Box3 q;
        q.extend(Vec3(x[0], x[1], 0.0));
        int best_side = 0;
        double best = std::numeric_limits<double>::infinity();
        for (std::uint64_t id : index_.query(q)) {
            const FaceHandle f(static_cast<int>(id));
            const auto p = corners(surf_, f);
            const int o = orientation_xy(p[0], p[1], p[2]);
            if (orientation_xy(p[0], p[1], x) * o < 0 || orientation_xy(p[1], p[2], x) * o < 0 ||
                orientation_xy(p[2], p[0], x) * o < 0) {
                continue;
            }
            // Height of the face's plane over x (to choose among overlapping faces).
            const Vec3 n = OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
            const double z = p[0][2] - (n[0] * (x[0] - p[0][0]) + n[1] * (x[1] - p[0][1])) / n[2];
            const double d = std::abs(z - x[2]);
            if (d < best) {
                best = d;
                // orientation > 0: x on the side the face's normal points to, i.e. above a
                // face counter-clockwise seen from above.
                best_side = orientation(p[0], p[1], p[2], x) * o;
            }
        }
        return best_side;
    }

private:
    static double cell_of(const Surface& s) {
        double sum = 0.0;
        std::size_t n = 0;
        for (auto e : s.mesh.edges()) {
            if (s.mesh.status(e).deleted()) continue;
            sum += s.mesh.calc_edge_length(e);
            ++n;
        }
        return n > 0 && sum > 0.0 ? sum / double(n) : 1.0;
    }
    const Surface& surf_;
    BoxIndex index_;
};

}  // namespace

std::string_view to_string(StratRule r) {
    switch (r) {
        case StratRule::erode:
            return "erode";
        case StratRule::onlap:
            return "onlap";
        case StratRule::conformable:
            break;
    }
    return "conformable";
}

std::vector<StratUnit> parse_stratigraphy(const std::string& text) {
    std::vector<StratUnit> units;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
        if (b == std::string::npos) continue;
        item = item.substr(b, e - b + 1);
        StratUnit u;
        const auto colon = item.rfind(':');
        u.name = colon == std::string::npos ? item : item.substr(0, colon);
        if (colon != std::string::npos) {
            const std::string r = item.substr(colon + 1);
            if (r == "erode" || r == "erosion" || r == "erosional") {
                u.rule = StratRule::erode;
            } else if (r == "onlap" || r == "baselap") {
                u.rule = StratRule::onlap;
            } else if (r == "conformable") {
                u.rule = StratRule::conformable;
            } else {
                throw InvalidInput("stratigraphy: unknown rule '" + r + "' of '" + u.name +
                                   "' (conformable, erode or onlap)");
            }
        }
        if (u.name.empty()) throw InvalidInput("stratigraphy: an entry without a name");
        for (const StratUnit& o : units) {
            if (o.name == u.name) {
                throw InvalidInput("stratigraphy: '" + u.name + "' is listed twice");
            }
        }
        units.push_back(u);
    }
    return units;
}

StratigraphyReport apply_stratigraphy(Model& model, const std::string& spec) {
    StratigraphyReport rep;
    if (spec == "none") {
        rep.source = "none";
        return rep;
    }
    const double up = model.meta.z_positive_down ? -1.0 : 1.0;
    std::vector<int> layer;  // indices of the surfaces in the order, youngest first
    std::vector<StratRule> rules;
    if (spec == "files") {
        rep.source = "files";
        for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
            if (is_layer_surface(model.surfaces[s])) {
                layer.push_back(static_cast<int>(s));
                rules.push_back(StratRule::conformable);
            }
        }
    } else if (!spec.empty()) {
        rep.source = "given";
        for (const StratUnit& u : parse_stratigraphy(spec)) {
            const int i = model.find_surface(u.name);
            if (i < 0) {
                std::string names;
                for (const Surface& s : model.surfaces) {
                    if (is_layer_surface(s)) names += (names.empty() ? "" : ", ") + s.name;
                }
                throw InvalidInput("stratigraphy: no horizon called '" + u.name +
                                   "' (there are: " + names + ")");
            }
            const SurfaceKind k = model.surfaces[static_cast<std::size_t>(i)].kind;
            if (!is_layer_surface(model.surfaces[static_cast<std::size_t>(i)]) &&
                k != SurfaceKind::unknown) {
                throw InvalidInput("stratigraphy: '" + u.name + "' is a " +
                                   std::string(to_string(model.surfaces[std::size_t(i)].kind)) +
                                   ", not a horizon");
            }
            layer.push_back(i);
            rules.push_back(u.rule);
        }
        for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
            if (is_layer_surface(model.surfaces[s]) &&
                std::find(layer.begin(), layer.end(), int(s)) == layer.end()) {
                rep.warnings.push_back("stratigraphy: horizon '" + model.surfaces[s].name +
                                       "' is not in the order; no rule applies to it");
            }
        }
    } else {
        // From the input: every horizon's STRATIGRAPHIC_POSITION (its last number is its age:
        // larger is older), else by elevation (area-weighted mean; higher is younger).
        std::vector<std::pair<double, int>> keyed;
        bool positions = true;
        for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
            const Surface& surf = model.surfaces[s];
            if (!is_layer_surface(surf)) continue;
            const auto it = surf.info.find("gocad_stratigraphic_position");
            double age = 0.0;
            bool have = false;
            if (it != surf.info.end()) {
                std::stringstream ss(it->second);
                std::string tok;
                while (ss >> tok) {
                    char* end = nullptr;
                    const double v = std::strtod(tok.c_str(), &end);
                    if (end && *end == '\0' && std::isfinite(v)) age = v, have = true;
                }
            }
            positions = positions && have;
            keyed.emplace_back(age, int(s));
        }
        if (!positions || keyed.empty()) {
            for (auto& [key, s] : keyed) {
                const Surface& surf = model.surfaces[static_cast<std::size_t>(s)];
                double sum = 0.0, area = 0.0;
                for (auto f : surf.mesh.faces()) {
                    const auto p = corners(surf, f);
                    const double a = OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
                    sum += a * (p[0][2] + p[1][2] + p[2][2]) / 3.0;
                    area += a;
                }
                key = area > 0.0 ? -up * sum / area : 0.0;  // smaller key = younger
            }
            rep.source = "elevation";
        } else {
            rep.source = "STRATIGRAPHIC_POSITION";
        }
        std::stable_sort(keyed.begin(), keyed.end(),
                         [](const auto& a, const auto& b) { return a.first < b.first; });
        for (const auto& [key, s] : keyed) {
            layer.push_back(s);
            rules.push_back(StratRule::conformable);
        }
    }
    for (std::size_t k = 0; k < layer.size(); ++k) {
        rep.order.push_back({model.surfaces[static_cast<std::size_t>(layer[k])].name, rules[k]});
    }

    // Node sets, made once (the cuts only delete faces); footprints when first asked for.
    std::vector<std::unordered_set<int>> nodes(model.surfaces.size());
    for (int s : layer) {
        const Surface& surf = model.surfaces[static_cast<std::size_t>(s)];
        for (auto v : surf.mesh.vertices())
            nodes[std::size_t(s)].insert(surf.mesh.property(surf.prop.node, v));
    }
    std::map<int, Footprint> footprints;
    auto footprint = [&](int s) -> const Footprint& {
        auto it = footprints.find(s);
        if (it == footprints.end()) {
            it =
                footprints.emplace(s, Footprint(model.surfaces[static_cast<std::size_t>(s)])).first;
        }
        return it->second;
    };
    bool cut_any = false;
    for (std::size_t iy = 0; iy < layer.size(); ++iy) {
        for (std::size_t io = iy + 1; io < layer.size(); ++io) {
            const int y = layer[iy], o = layer[io];
            bool shared = false;
            for (int n : nodes[std::size_t(y)]) {
                if (nodes[std::size_t(o)].count(n)) {
                    shared = true;
                    break;
                }
            }
            if (!shared) continue;
            // Which one ends, and on which side of the other its pieces go.
            const bool erode = rules[iy] == StratRule::erode;
            const int cut = erode ? o : y, by = erode ? y : o;
            const int wrong = erode ? +1 : -1;  // geologically above (+1) or below (-1) `by`
            Surface& cs = model.surfaces[static_cast<std::size_t>(cut)];
            const Footprint& fp = footprint(by);
            std::map<int, std::vector<FaceHandle>> by_patch;
            for (auto f : cs.mesh.faces()) {
                if (!cs.mesh.status(f).deleted())
                    by_patch[cs.mesh.property(cs.prop.patch, f)].push_back(f);
            }
            double surface_area = 0.0;
            for (const auto& [patch, faces] : by_patch) {
                for (FaceHandle f : faces) {
                    const auto p = corners(cs, f);
                    surface_area += 0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
                }
            }
            for (const auto& [patch, faces] : by_patch) {
                bool touches = false;
                for (FaceHandle f : faces) {
                    for (auto v : cs.mesh.fv_range(f)) {
                        touches = touches || nodes[std::size_t(by)].count(
                                                 cs.mesh.property(cs.prop.node, v)) > 0;
                    }
                    if (touches) break;
                }
                if (!touches) continue;
                // Area-weighted vote of (at most 512) faces spread over the patch.
                const std::size_t stride = std::max<std::size_t>(1, faces.size() / 512);
                double wrong_area = 0.0, right_area = 0.0, area = 0.0;
                for (std::size_t k = 0; k < faces.size(); ++k) {
                    const auto p = corners(cs, faces[k]);
                    const double a = 0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
                    area += a;
                    if (k % stride != 0) continue;
                    const int side = fp.side((p[0] + p[1] + p[2]) / 3.0) * (up > 0 ? 1 : -1);
                    if (side == wrong) wrong_area += a;
                    if (side == -wrong) right_area += a;
                }
                if (!(wrong_area > right_area)) continue;
                StratigraphyReport::Cut c;
                c.surface = cs.name;
                c.by = model.surfaces[static_cast<std::size_t>(by)].name;
                c.rule = rules[iy];
                c.triangles = faces.size();
                c.area = area;
                c.at = cs.mesh.calc_face_centroid(faces.front());
                rep.cuts.push_back(c);
                if (rules[iy] == StratRule::conformable) {
                    rep.warnings.push_back(
                        "stratigraphy: conformable horizons '" + c.surface + "' and '" + c.by +
                        "' cross; " + std::to_string(c.triangles) + " triangles of '" + c.surface +
                        "' below it removed, at " + format_point(c.at));
                }
                if (area > 0.5 * surface_area) {
                    rep.warnings.push_back("stratigraphy: more than half of '" + c.surface +
                                           "' lies on the wrong side of '" + c.by +
                                           "' and was removed: is the order right?");
                }
                for (FaceHandle f : faces) cs.mesh.delete_face(f, true);
                footprints.erase(cut);  // made again without the pieces, should it be asked
                cut_any = true;
            }
        }
    }
    if (cut_any) model.garbage_collection();
    return rep;
}

std::vector<RegionMeasure> measure_regions(const Model& model) {
    // A local origin: the volume integral over UTM-sized coordinates cancels badly otherwise.
    Vec3 origin(0.0, 0.0, 0.0);
    std::size_t n = 0;
    for (const Surface& s : model.surfaces) {
        for (auto v : s.mesh.vertices()) {
            origin += s.mesh.point(v);
            ++n;
        }
    }
    if (n > 0) origin /= double(n);
    std::map<int, std::pair<double, double>> patch;  // patch -> (6 x volume term, area)
    for (const Surface& s : model.surfaces) {
        for (auto f : s.mesh.faces()) {
            const auto p = corners(s, f);
            const Vec3 a = p[0] - origin, b = p[1] - origin, c = p[2] - origin;
            auto& pv = patch[s.mesh.property(s.prop.patch, f)];
            pv.first += OpenMesh::dot(a, OpenMesh::cross(b, c));
            pv.second += 0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
        }
    }
    std::vector<RegionMeasure> out;
    for (const Region& r : model.regions) {
        RegionMeasure m;
        m.id = r.id;
        m.name = r.name;
        std::map<int, int> seen;  // patch -> sides of it in the region (a patch inside counts 0)
        for (const RegionSide& sd : r.sides) seen[sd.patch] += sd.front ? 1 : 2;
        for (const RegionSide& sd : r.sides) {
            const auto it = patch.find(sd.patch);
            if (it == patch.end()) continue;
            if (seen[sd.patch] == 3) continue;
            // Normals pointing into the region: the region is on the front side.
            m.volume += (sd.front ? -it->second.first : it->second.first) / 6.0;
            m.area += it->second.second;
        }
        m.universe = r.is_universe;
        if (r.is_universe) m.volume = 0.0;
        m.mean_thickness = m.area > 0.0 ? 2.0 * std::abs(m.volume) / m.area : 0.0;
        out.push_back(m);
    }
    return out;
}

MergeReport merge_sliver_regions(Model& model,
                                 double min_thickness,
                                 double min_volume,
                                 double min_piece_thickness_rel,
                                 const std::map<std::string, std::string>& names,
                                 const std::vector<std::string>& order) {
    MergeReport rep;
    if (!(min_thickness > 0.0) && !(min_volume > 0.0) && !(min_piece_thickness_rel > 0.0)) {
        return rep;
    }
    std::set<std::string> kept;  // slivers no horizon separates from another region
    for (std::size_t round = 0; round < 10000; ++round) {
        const std::vector<RegionMeasure> ms = measure_regions(model);
        // Slivers, the smallest first.
        // The largest piece of each layer (regions of one unit: a layer the horizons pinch into
        // pieces where they touch).
        std::map<std::string, std::size_t> main_piece;
        for (std::size_t k = 0; k < ms.size(); ++k) {
            const Region& r = model.regions[k];
            if (r.is_universe || r.unit.empty()) continue;
            auto [it, fresh] = main_piece.emplace(r.unit, k);
            if (!fresh && ms[k].volume > ms[it->second].volume) it->second = k;
        }
        std::vector<std::size_t> slivers;
        for (std::size_t k = 0; k < ms.size(); ++k) {
            const Region& r = model.regions[k];
            if (r.is_universe) continue;
            const bool thin = min_thickness > 0.0 && ms[k].mean_thickness < min_thickness;
            const bool small = min_volume > 0.0 && std::abs(ms[k].volume) < min_volume;
            const auto it = main_piece.find(r.unit);
            const bool piece =
                min_piece_thickness_rel > 0.0 && it != main_piece.end() && it->second != k &&
                ms[k].mean_thickness < min_piece_thickness_rel * ms[it->second].mean_thickness;
            if (thin || small || piece) slivers.push_back(k);
        }
        std::stable_sort(slivers.begin(), slivers.end(), [&](std::size_t a, std::size_t b) {
            return std::abs(ms[a].volume) < std::abs(ms[b].volume);
        });
        std::map<std::pair<int, bool>, int> region_of;  // (patch, front) -> region
        for (const Region& q : model.regions) {
            for (const RegionSide& sd : q.sides) region_of[{sd.patch, sd.front}] = q.id;
        }
        std::map<int, double> patch_area;
        std::map<int, const Surface*> patch_surface;
        for (const Surface& s : model.surfaces) {
            for (auto f : s.mesh.faces()) {
                const auto p = corners(s, f);
                const int pid = s.mesh.property(s.prop.patch, f);
                patch_area[pid] += 0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
                patch_surface[pid] = &s;
            }
        }
        bool merged = false;
        for (std::size_t k : slivers) {
            const Region& r = model.regions[k];
            // Its neighbours across horizon patches, by the area shared.
            std::map<int, double> shared;
            std::map<int, std::vector<int>> between;
            for (const RegionSide& sd : r.sides) {
                const Surface* s = patch_surface[sd.patch];
                if (!s || !is_layer_surface(*s)) continue;
                const auto it = region_of.find({sd.patch, !sd.front});
                if (it == region_of.end() || it->second == r.id) continue;
                if (model.regions[static_cast<std::size_t>(it->second)].is_universe) continue;
                shared[it->second] += patch_area[sd.patch];
                between[it->second].push_back(sd.patch);
            }
            if (shared.empty()) {
                kept.insert(r.name);
                continue;
            }
            int into = shared.begin()->first;
            for (const auto& [q, a] : shared) {
                if (a > shared[into]) into = q;
            }
            MergeReport::Merged mr;
            mr.region = r.name;
            mr.into = model.regions[static_cast<std::size_t>(into)].name;
            mr.volume = std::abs(ms[k].volume);
            mr.mean_thickness = ms[k].mean_thickness;
            const std::set<int> drop(between[into].begin(), between[into].end());
            for (Surface& s : model.surfaces) {
                for (auto f : s.mesh.faces()) {
                    if (drop.count(s.mesh.property(s.prop.patch, f))) {
                        s.mesh.delete_face(f, true);
                        ++mr.triangles;
                    }
                }
            }
            rep.merged.push_back(mr);
            merged = true;
            break;
        }
        if (!merged) break;
        model.garbage_collection();
        identify_regions(model, names, order);
    }
    for (const std::string& name : kept) {
        rep.warnings.push_back("region '" + name +
                               "' is a sliver but no horizon separates it from another region "
                               "(only faults or the domain's faces); kept");
    }
    return rep;
}

}  // namespace geomesh
