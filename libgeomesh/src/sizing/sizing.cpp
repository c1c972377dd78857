#include "geomesh/sizing.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>

#include "geomesh/core/analysis.h"
#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/spatial_index.h"

namespace geomesh {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double l2 = ab.sqrnorm();
    double t = l2 > 0.0 ? OpenMesh::dot(p - a, ab) / l2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return (p - (a + t * ab)).norm();
}

Vec3 vec_from_json(const nlohmann::json& j, const char* what) {
    if (!j.is_array() || j.size() != 3) {
        throw InvalidInput(std::string("source '") + what + "' must be [x, y, z]");
    }
    return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}
}  // namespace

double Source::at(const Vec3& p) const {
    const double d = type == Type::line ? point_segment_distance(p, a, b) : (p - a).norm();
    if (d <= inner_radius) {
        return spacing;
    }
    // FLITE: the spacing doubles over every (outer - inner) beyond the inner radius.
    return spacing * std::exp(std::log(2.0) * (d - inner_radius) / (outer_radius - inner_radius));
}

void validate(const SizingParams& p) {
    auto positive_or_zero = [](double v, const char* name) {
        if (!(v >= 0.0) || !std::isfinite(v)) {
            throw InvalidInput(std::string(name) + " must be a finite number >= 0, got " +
                               std::to_string(v));
        }
    };
    positive_or_zero(p.spacing, "spacing");
    positive_or_zero(p.curvature_tolerance, "curvature_tolerance");
    positive_or_zero(p.min_spacing, "min_spacing");
    positive_or_zero(p.max_spacing, "max_spacing");
    positive_or_zero(p.gradation, "gradation");
    positive_or_zero(p.thickness, "thickness");
    if (p.max_spacing > 0.0 && p.min_spacing > p.max_spacing) {
        throw InvalidInput("min_spacing (" + std::to_string(p.min_spacing) +
                           ") is larger than max_spacing (" + std::to_string(p.max_spacing) + ")");
    }
    if (p.curvature_tolerance > 0.0 && p.spacing == 0.0 && p.max_spacing == 0.0) {
        throw InvalidInput("curvature control needs spacing or max_spacing");
    }
    if (p.gradation_passes < 0 || p.gradation_passes > 1000) {
        throw InvalidInput("gradation_passes must be in [0, 1000]");
    }
    for (const auto& [name, h] : p.surface_spacing) {
        if (!(h > 0.0) || !std::isfinite(h)) {
            throw InvalidInput("surface_spacing of '" + name + "' must be > 0");
        }
    }
    for (std::size_t i = 0; i < p.sources.size(); ++i) {
        const Source& s = p.sources[i];
        if (!(s.spacing > 0.0) || !(s.inner_radius >= 0.0) || !(s.outer_radius > s.inner_radius)) {
            throw InvalidInput("source " + std::to_string(i + 1) +
                               ": needs spacing > 0 and 0 <= inner_radius < outer_radius");
        }
    }
    const bool any = p.spacing > 0.0 || !p.surface_spacing.empty() || !p.sources.empty() ||
                     !p.background.empty() || p.max_spacing > 0.0;
    if (!any) {
        throw InvalidInput("no sizing given: set spacing (or sources, a background mesh, ...)");
    }
}

const std::vector<ParamField<SizingParams>>& sizing_fields() {
    static const std::vector<ParamField<SizingParams>> kFields = {
        {"spacing", &SizingParams::spacing, "uniform spacing H [model units]"},
        {"curvature_tolerance", &SizingParams::curvature_tolerance,
         "chord deviation allowed by curvature control [model units]; 0 = off"},
        {"min_spacing", &SizingParams::min_spacing, "smallest curvature spacing [model units]"},
        {"max_spacing", &SizingParams::max_spacing,
         "largest curvature spacing [model units]; 0 = spacing"},
        {"gradation", &SizingParams::gradation,
         "largest growth of the spacing per unit length (0.15 = 15%)"},
        {"gradation_passes", &SizingParams::gradation_passes, "passes of the gradation"},
        {"background", &SizingParams::background,
         "background mesh (.vtu, tets or triangles, point data 'spacing')"},
        {"thickness", &SizingParams::thickness,
         "spacing at most this times the distance to the nearest point of the input facing it "
         "(normals within 30 deg) across from it (within 60 deg of the normal): another surface, "
         "another block of the same surface, the same surface across a fold; not below "
         "min_spacing (0: spacing/8); 0 = off"},
    };
    return kFields;
}

nlohmann::ordered_json to_json(const SizingParams& p) {
    nlohmann::ordered_json j = params_to_json(p, sizing_fields());
    j["surface_spacing"] = p.surface_spacing;
    nlohmann::ordered_json sources = nlohmann::ordered_json::array();
    for (const Source& s : p.sources) {
        nlohmann::ordered_json o;
        o["type"] = s.type == Source::Type::line     ? "line"
                    : s.type == Source::Type::sphere ? "sphere"
                                                     : "point";
        o["a"] = {s.a[0], s.a[1], s.a[2]};
        if (s.type == Source::Type::line) o["b"] = {s.b[0], s.b[1], s.b[2]};
        o["spacing"] = s.spacing;
        o["inner_radius"] = s.inner_radius;
        o["outer_radius"] = s.outer_radius;
        sources.push_back(o);
    }
    j["sources"] = sources;
    return j;
}

void sizing_from_json(SizingParams& p,
                      const nlohmann::json& j,
                      const std::vector<std::string>& extra) {
    std::vector<std::string> skip = extra;
    skip.push_back("surface_spacing");
    skip.push_back("sources");
    params_from_json(p, sizing_fields(), j, skip);
    if (j.contains("surface_spacing")) {
        const auto& ss = j["surface_spacing"];
        if (!ss.is_object())
            throw InvalidInput("surface_spacing must be an object {name: spacing}");
        for (auto it = ss.begin(); it != ss.end(); ++it) {
            if (!it.value().is_number())
                throw InvalidInput("surface_spacing values must be numbers");
            p.surface_spacing[it.key()] = it.value().get<double>();
        }
    }
    if (j.contains("sources")) {
        const auto& src = j["sources"];
        if (!src.is_array()) throw InvalidInput("sources must be an array");
        for (const auto& o : src) {
            if (!o.is_object()) throw InvalidInput("each source must be an object");
            Source s;
            const std::string type = o.value("type", "point");
            if (type == "point")
                s.type = Source::Type::point;
            else if (type == "line")
                s.type = Source::Type::line;
            else if (type == "sphere")
                s.type = Source::Type::sphere;
            else
                throw InvalidInput("unknown source type '" + type + "' (point, line, sphere)");
            for (auto it = o.begin(); it != o.end(); ++it) {
                const std::string& k = it.key();
                if (k == "type")
                    continue;
                else if (k == "a" || k == "center" || k == "point")
                    s.a = vec_from_json(it.value(), "a");
                else if (k == "b")
                    s.b = vec_from_json(it.value(), "b");
                else if (k == "spacing")
                    s.spacing = it.value().get<double>();
                else if (k == "inner_radius")
                    s.inner_radius = it.value().get<double>();
                else if (k == "outer_radius")
                    s.outer_radius = it.value().get<double>();
                else
                    throw InvalidInput("unknown source key '" + k + "'");
            }
            p.sources.push_back(s);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Background mesh: an ASCII .vtu of tetrahedra or triangles with point data "spacing".

namespace {

struct Background {
    std::vector<Vec3> points;
    std::vector<double> spacing;
    std::vector<std::array<int, 4>> cells;  // triangles have [3] = -1
    std::unique_ptr<BoxIndex> index;

    double at(const Vec3& p) const;
};

std::string xml_array(const std::string& text, const std::string& name, const std::string& path) {
    // The DataArray element whose Name is `name` (or, for points, the first in <Points>).
    std::size_t pos = 0;
    if (name == "Points") {
        pos = text.find("<Points");
        if (pos == std::string::npos) throw IoError(path + ": no <Points> in background mesh");
        pos = text.find("<DataArray", pos);
    } else {
        pos = text.find("Name=\"" + name + "\"");
        if (pos == std::string::npos) {
            throw IoError(path + ": background mesh has no DataArray named '" + name + "'");
        }
        pos = text.rfind("<DataArray", pos);
    }
    const std::size_t open_end = text.find('>', pos);
    const std::string tag = text.substr(pos, open_end - pos);
    if (tag.find("format=\"ascii\"") == std::string::npos) {
        throw IoError(path + ": background DataArray '" + name + "' must be ASCII");
    }
    const std::size_t close = text.find("</DataArray>", open_end);
    if (open_end == std::string::npos || close == std::string::npos) {
        throw IoError(path + ": truncated DataArray '" + name + "'");
    }
    return text.substr(open_end + 1, close - open_end - 1);
}

template <class T>
std::vector<T> numbers(const std::string& text, const std::string& path, const std::string& what) {
    std::istringstream in(text);
    std::vector<T> out;
    T v;
    while (in >> v) out.push_back(v);
    if (!in.eof()) throw IoError(path + ": bad number in '" + what + "'");
    return out;
}

std::unique_ptr<Background> read_background(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError("cannot open background mesh '" + path + "'");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    if (text.find("UnstructuredGrid") == std::string::npos) {
        throw IoError(path + ": not a VTK UnstructuredGrid (.vtu)");
    }
    auto bg = std::make_unique<Background>();
    const auto xyz = numbers<double>(xml_array(text, "Points", path), path, "Points");
    if (xyz.size() % 3 != 0) throw IoError(path + ": point coordinates not a multiple of 3");
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3)
        bg->points.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
    bg->spacing = numbers<double>(xml_array(text, "spacing", path), path, "spacing");
    if (bg->spacing.size() != bg->points.size()) {
        throw IoError(path + ": " + std::to_string(bg->spacing.size()) + " spacing values for " +
                      std::to_string(bg->points.size()) + " points");
    }
    for (double h : bg->spacing) {
        if (!(h > 0.0) || !std::isfinite(h)) throw IoError(path + ": spacing values must be > 0");
    }
    const auto conn =
        numbers<long long>(xml_array(text, "connectivity", path), path, "connectivity");
    const auto offs = numbers<long long>(xml_array(text, "offsets", path), path, "offsets");
    long long start = 0;
    for (long long end : offs) {
        const long long n = end - start;
        if ((n != 3 && n != 4) || end > static_cast<long long>(conn.size())) {
            throw IoError(path + ": background cells must be triangles or tetrahedra");
        }
        std::array<int, 4> c{-1, -1, -1, -1};
        for (long long k = 0; k < n; ++k) {
            const long long idx = conn[static_cast<std::size_t>(start + k)];
            if (idx < 0 || idx >= static_cast<long long>(bg->points.size())) {
                throw IoError(path + ": cell index out of range");
            }
            c[static_cast<std::size_t>(k)] = static_cast<int>(idx);
        }
        bg->cells.push_back(c);
        start = end;
    }
    if (bg->cells.empty()) throw IoError(path + ": background mesh has no cells");
    double total = 0.0;
    for (const auto& c : bg->cells)
        total += (bg->points[static_cast<std::size_t>(c[0])] -
                  bg->points[static_cast<std::size_t>(c[1])])
                     .norm();
    bg->index = std::make_unique<BoxIndex>(
        std::max(1e-9, 2.0 * total / static_cast<double>(bg->cells.size())));
    for (std::size_t i = 0; i < bg->cells.size(); ++i) {
        Box3 b;
        for (int k : bg->cells[i])
            if (k >= 0) b.extend(bg->points[static_cast<std::size_t>(k)]);
        bg->index->insert(i, b);
    }
    return bg;
}

// Barycentric coordinates of p in tet (a,b,c,d).
bool tet_bary(
    const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, double w[4]) {
    Eigen::Matrix3d m;
    m << (b - a)[0], (c - a)[0], (d - a)[0], (b - a)[1], (c - a)[1], (d - a)[1], (b - a)[2],
        (c - a)[2], (d - a)[2];
    const double det = m.determinant();
    if (std::abs(det) < 1e-300) return false;
    const Eigen::Vector3d x = m.inverse() * Eigen::Vector3d((p - a)[0], (p - a)[1], (p - a)[2]);
    w[1] = x[0];
    w[2] = x[1];
    w[3] = x[2];
    w[0] = 1.0 - x[0] - x[1] - x[2];
    const double tol = -1e-9;
    return w[0] >= tol && w[1] >= tol && w[2] >= tol && w[3] >= tol;
}

double Background::at(const Vec3& p) const {
    Box3 q;
    q.extend(p);
    double best_d = kInf, best_h = kInf;
    for (std::uint64_t id : index->query(q)) {
        const auto& c = cells[id];
        if (c[3] >= 0) {
            double w[4];
            if (tet_bary(p, points[static_cast<std::size_t>(c[0])],
                         points[static_cast<std::size_t>(c[1])],
                         points[static_cast<std::size_t>(c[2])],
                         points[static_cast<std::size_t>(c[3])], w)) {
                double h = 0.0;
                for (int k = 0; k < 4; ++k)
                    h += w[k] * spacing[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])];
                return h;
            }
        }
    }
    // Outside every tet, or a triangle background: the nearest node's spacing (linear on
    // triangles through their closest point would need a projection; nodes are dense enough).
    Box3 wide = q;
    double r = index->size() ? 1.0 : 0.0;
    for (int tries = 0; tries < 40 && best_d == kInf; ++tries, r *= 2.0) {
        wide = q;
        wide.inflate(r);
        for (std::uint64_t id : index->query(wide)) {
            for (int k : cells[id]) {
                if (k < 0) continue;
                const double d = (points[static_cast<std::size_t>(k)] - p).norm();
                if (d < best_d) {
                    best_d = d;
                    best_h = spacing[static_cast<std::size_t>(k)];
                }
            }
        }
    }
    return best_h;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Thickness

namespace {

// The thickness control: the spacing it allows at points of each input surface, measured at
// the corners of sampling triangles (the input's, split where longer than half the surface's
// spacing) and interpolated linearly on them at the closest point.
struct Thickness {
    std::vector<std::unique_ptr<TriangleGrid>> grids;         // per surface (null: none)
    std::vector<std::vector<std::array<double, 3>>> corners;  // spacing at the corners
    SizingField::ThicknessSummary summary;

    double at(int s, const Vec3& p) const {
        if (s < 0 || static_cast<std::size_t>(s) >= grids.size()) return kInf;
        const TriangleGrid* g = grids[static_cast<std::size_t>(s)].get();
        if (!g || g->size() == 0) return kInf;
        const TriangleGrid::Hit hit = g->closest(p);
        const auto& t = g->triangle(hit.triangle);
        const auto& h = corners[static_cast<std::size_t>(s)][hit.triangle];
        // Barycentric coordinates of the closest point, by sub-areas (it lies in the triangle).
        const Vec3 n = OpenMesh::cross(t[1] - t[0], t[2] - t[0]);
        const double area = n.sqrnorm();
        if (!(area > 0.0)) return std::min({h[0], h[1], h[2]});
        const double w1 = OpenMesh::dot(OpenMesh::cross(hit.point - t[0], t[2] - t[0]), n) / area;
        const double w2 = OpenMesh::dot(OpenMesh::cross(t[1] - t[0], hit.point - t[0]), n) / area;
        const double a = std::clamp(w1, 0.0, 1.0), b = std::clamp(w2, 0.0, 1.0 - a);
        return (1.0 - a - b) * h[0] + a * h[1] + b * h[2];
    }
};

std::unique_ptr<Thickness> measure_thickness(const Model& model,
                                             double factor,
                                             double min_spacing,
                                             const std::vector<double>& spacing) {
    // Every input triangle, with its unit normal, surface and face, in a search tree.
    struct Tri {
        std::array<Vec3, 3> p;
        Vec3 n;
        int surface, face;
    };
    std::vector<Tri> tris;
    std::vector<Box3> boxes;
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const TriMesh& m = model.surfaces[si].mesh;
        for (auto f : m.faces()) {
            Tri t;
            t.p = face_corners(m, f);
            t.n = OpenMesh::cross(t.p[1] - t.p[0], t.p[2] - t.p[0]);
            const double len = t.n.norm();
            if (!(len > 0.0) || !std::isfinite(len)) continue;  // no direction to face
            t.n /= len;
            t.surface = static_cast<int>(si);
            t.face = f.idx();
            Box3 b;
            for (const Vec3& q : t.p) b.extend(q);
            tris.push_back(t);
            boxes.push_back(b);
        }
    }
    const BoxTree tree(boxes);
    const double facing = std::cos(kThicknessFacingDeg * std::numbers::pi / 180.0);
    const double across = std::cos(kThicknessAcrossDeg * std::numbers::pi / 180.0);
    // Whether face `target` of a surface is reached from the faces `seed` through faces within
    // r of q, each sharing a node with the last: then it is q's own neighbourhood (a fold-over,
    // the inside of a bend), not the other limb of a fold, reached only the long way round.
    // A search that meets more than kMaxFaces faces gives up and says so too (the candidate is
    // not counted: the spacing stays the larger).
    constexpr std::size_t kMaxFaces = 4096;
    std::vector<std::uint32_t> stamp;
    std::uint32_t round = 0;
    std::vector<FaceHandle> stack;
    auto nearby = [&](const TriMesh& m, const std::vector<FaceHandle>& seed, int target,
                      const Vec3& q, double r) {
        stamp.resize(std::max(stamp.size(), m.n_faces()), 0);
        if (++round == 0) {
            std::fill(stamp.begin(), stamp.end(), 0);
            round = 1;
        }
        stack.clear();
        for (FaceHandle f : seed) {
            stamp[static_cast<std::size_t>(f.idx())] = round;
            stack.push_back(f);
        }
        std::size_t met = 0;
        while (!stack.empty()) {
            const FaceHandle f = stack.back();
            stack.pop_back();
            if (f.idx() == target || ++met > kMaxFaces) return true;
            for (auto w : m.fv_range(f)) {
                for (auto g : m.vf_range(w)) {
                    std::uint32_t& st = stamp[static_cast<std::size_t>(g.idx())];
                    if (st == round) continue;
                    st = round;
                    const std::array<Vec3, 3> p = face_corners(m, g);
                    if ((closest_on_triangle(q, p[0], p[1], p[2]).point - q).sqrnorm() <= r * r) {
                        stack.push_back(g);
                    }
                }
            }
        }
        return false;
    };
    auto out = std::make_unique<Thickness>();
    SizingField::ThicknessSummary& sum = out->summary;
    sum.min_spacing = kInf;
    // The spacing allowed at q (unit normal n; on the faces `seed` of surface s, whose own
    // spacing is hs): the nearest point of the input facing q across from it, searched in
    // boxes doubling up to the distance beyond which the thickness would not bind. On s itself,
    // a point q's neighbourhood reaches within twice its distance does not count.
    std::vector<std::pair<double, int>> own;
    auto allowed = [&](int s, const std::vector<FaceHandle>& seed, const Vec3& q, const Vec3& n,
                       double hs, double floor) {
        ++sum.samples;
        const TriMesh& m = model.surfaces[static_cast<std::size_t>(s)].mesh;
        const double reach = hs / factor;
        double best2 = kInf;
        int best_surface = -1;
        own.clear();
        for (double r = reach / 16.0;; r *= 2.0) {
            Box3 box;
            box.extend(q);
            box.inflate(std::min(r, reach));
            tree.visit(box, [&](std::uint32_t i) {
                const Tri& t = tris[i];
                if (std::abs(OpenMesh::dot(t.n, n)) < facing) return false;
                const Vec3 d = closest_on_triangle(q, t.p[0], t.p[1], t.p[2]).point - q;
                const double d2 = d.sqrnorm();
                if (!(d2 > 0.0) || std::abs(OpenMesh::dot(d, n)) < across * std::sqrt(d2) ||
                    !(d2 < best2)) {
                    return false;
                }
                if (t.surface == s) {
                    own.emplace_back(d2, t.face);
                } else {
                    best2 = d2;
                    best_surface = t.surface;
                }
                return false;
            });
            // The nearest of s's own candidates that its neighbourhood does not reach.
            std::sort(own.begin(), own.end());
            for (const auto& [d2, face] : own) {
                if (!(d2 < best2)) break;
                if (!nearby(m, seed, face, q, 2.0 * std::sqrt(d2))) {
                    best2 = d2;
                    best_surface = s;
                    break;
                }
            }
            own.clear();
            if (best2 <= r * r || r >= reach) break;
        }
        const double h = factor * std::sqrt(best2);
        if (!(h < hs)) return hs;
        const double limited = std::max(floor, h);
        ++sum.limited;
        if (limited < sum.min_spacing) {
            sum.min_spacing = limited;
            sum.at = q;
            sum.surface = model.surfaces[static_cast<std::size_t>(s)].name;
            sum.facing = model.surfaces[static_cast<std::size_t>(best_surface)].name;
        }
        return limited;
    };
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const int s = static_cast<int>(si);
        const TriMesh& m = model.surfaces[si].mesh;
        const double hs = spacing[si];
        const double floor = min_spacing > 0.0 ? std::min(min_spacing, hs) : hs / 8.0;
        // At the vertices, with the area-weighted normal of their faces.
        std::vector<double> at_vertex(m.n_vertices(), hs);
        std::vector<FaceHandle> seed;
        for (auto v : m.vertices()) {
            const Vec3 n = vertex_normal(model, s, v);
            const double len = n.norm();
            if (len > 0.0 && std::isfinite(len)) {
                seed.clear();
                for (auto f : m.vf_range(v)) seed.push_back(f);
                at_vertex[static_cast<std::size_t>(v.idx())] =
                    allowed(s, seed, m.point(v), n, hs, floor);
            }
        }
        // The sampling triangles: each input triangle, split into k x k where its longest edge
        // exceeds half the spacing (the new corners with the triangle's normal).
        std::vector<std::array<Vec3, 3>> sample;
        std::vector<std::array<double, 3>> values;
        for (auto f : m.faces()) {
            std::array<Vec3, 3> p;
            std::array<double, 3> h;
            int k = 0;
            for (auto w : m.fv_range(f)) {
                p[static_cast<std::size_t>(k)] = m.point(w);
                h[static_cast<std::size_t>(k++)] = at_vertex[static_cast<std::size_t>(w.idx())];
            }
            const double longest =
                std::max({(p[1] - p[0]).norm(), (p[2] - p[1]).norm(), (p[0] - p[2]).norm()});
            const Vec3 cross = OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
            const double len = cross.norm();
            const int parts =
                len > 0.0 && std::isfinite(len)
                    ? static_cast<int>(std::clamp(std::ceil(longest / (0.5 * hs)), 1.0, 16.0))
                    : 1;
            if (parts == 1) {
                sample.push_back(p);
                values.push_back(h);
                continue;
            }
            const Vec3 n = cross / len;
            seed.assign(1, f);
            // Grid points (i, j) at p0 + i/k (p1 - p0) + j/k (p2 - p0), i + j <= k.
            auto index = [&](int i, int j) {
                return static_cast<std::size_t>(j * (parts + 1) - j * (j - 1) / 2 + i);
            };
            std::vector<Vec3> gp;
            std::vector<double> gh;
            for (int j = 0; j <= parts; ++j) {
                for (int i = 0; i + j <= parts; ++i) {
                    const Vec3 q = p[0] + (static_cast<double>(i) / parts) * (p[1] - p[0]) +
                                   (static_cast<double>(j) / parts) * (p[2] - p[0]);
                    gp.push_back(q);
                    gh.push_back(i == 0 && j == 0       ? h[0]
                                 : i == parts && j == 0 ? h[1]
                                 : i == 0 && j == parts ? h[2]
                                                        : allowed(s, seed, q, n, hs, floor));
                }
            }
            for (int j = 0; j < parts; ++j) {
                for (int i = 0; i + j < parts; ++i) {
                    const std::size_t a = index(i, j), b = index(i + 1, j), c = index(i, j + 1);
                    sample.push_back({gp[a], gp[b], gp[c]});
                    values.push_back({gh[a], gh[b], gh[c]});
                    if (i + j + 1 < parts) {
                        const std::size_t d = index(i + 1, j + 1);
                        sample.push_back({gp[b], gp[d], gp[c]});
                        values.push_back({gh[b], gh[d], gh[c]});
                    }
                }
            }
        }
        out->grids.push_back(sample.empty() ? nullptr
                                            : std::make_unique<TriangleGrid>(std::move(sample)));
        out->corners.push_back(std::move(values));
    }
    if (sum.limited == 0) sum.min_spacing = 0.0;
    return out;
}

}  // namespace

struct SizingField::Impl {
    SizingParams params;
    std::vector<double> uniform;  // per surface index
    std::unique_ptr<Background> background;
    std::unique_ptr<Thickness> thickness;
};

SizingField::SizingField(const SizingParams& params, const Model& model)
    : impl_(std::make_unique<Impl>()) {
    validate(params);
    impl_->params = params;
    for (const Surface& s : model.surfaces) {
        double h = params.spacing > 0.0 ? params.spacing : kInf;
        auto it = params.surface_spacing.find(s.name);
        if (it == params.surface_spacing.end()) {
            it = params.surface_spacing.find(std::to_string(s.id));
        }
        if (it != params.surface_spacing.end()) {
            h = it->second;
        }
        impl_->uniform.push_back(h);
    }
    std::set<std::string> known;
    for (const Surface& s : model.surfaces) {
        known.insert(s.name);
        known.insert(std::to_string(s.id));
    }
    for (const auto& [name, h] : params.surface_spacing) {
        if (!known.count(name)) {
            throw InvalidInput("surface_spacing names '" + name +
                               "', which is not a surface of the model");
        }
    }
    if (!params.background.empty()) {
        impl_->background = read_background(params.background);
    }
    if (params.thickness > 0.0) {
        // Against each surface's own spacing (the largest one where it has none).
        std::vector<double> h = impl_->uniform;
        for (double& u : h) {
            if (!std::isfinite(u)) u = max_spacing();
        }
        const auto t0 = std::chrono::steady_clock::now();
        impl_->thickness = measure_thickness(model, params.thickness, params.min_spacing, h);
        impl_->thickness->summary.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
}

SizingField::ThicknessSummary SizingField::thickness_summary() const {
    return impl_->thickness ? impl_->thickness->summary : ThicknessSummary{};
}

SizingField::~SizingField() = default;
SizingField::SizingField(SizingField&&) noexcept = default;
SizingField& SizingField::operator=(SizingField&&) noexcept = default;

double SizingField::uniform(int s) const { return impl_->uniform[static_cast<std::size_t>(s)]; }

bool SizingField::uses_curvature() const { return impl_->params.curvature_tolerance > 0.0; }

bool SizingField::volume_varies() const {
    return !impl_->params.sources.empty() || impl_->background != nullptr;
}

double SizingField::from_curvature(double k) const {
    const SizingParams& p = impl_->params;
    if (p.curvature_tolerance <= 0.0) {
        return kInf;
    }
    const double hmax = p.max_spacing > 0.0 ? p.max_spacing : p.spacing;
    double h = hmax;
    if (k > 0.0) {
        // Chord of a circle of radius r whose sagitta is the tolerance: 2 sqrt(e (2r - e)).
        const double r = 1.0 / k;
        const double e = std::min(p.curvature_tolerance, r);
        h = 2.0 * std::sqrt(e * (2.0 * r - e));
    }
    return std::clamp(h, p.min_spacing, hmax);
}

double SizingField::max_spacing() const {
    double h = 0.0;
    for (double u : impl_->uniform) {
        if (std::isfinite(u)) h = std::max(h, u);
    }
    h = std::max(h, impl_->params.max_spacing);
    for (const Source& s : impl_->params.sources) h = std::max(h, s.spacing);
    return h > 0.0 ? h : 1.0;
}

double SizingField::volume_at(const Vec3& p) const {
    double h = impl_->params.spacing > 0.0 ? impl_->params.spacing : kInf;
    for (const Source& src : impl_->params.sources) {
        h = std::min(h, src.at(p));
    }
    if (impl_->background) {
        h = std::min(h, impl_->background->at(p));
    }
    return h;
}

double SizingField::at(int s, const Vec3& p, double curvature) const {
    double h = uniform(s);
    h = std::min(h, from_curvature(curvature));
    for (const Source& src : impl_->params.sources) {
        h = std::min(h, src.at(p));
    }
    if (impl_->background) {
        h = std::min(h, impl_->background->at(p));
    }
    if (impl_->thickness) {
        h = std::min(h, impl_->thickness->at(s, p));
    }
    if (!std::isfinite(h)) {
        h = max_spacing();
    }
    return h;
}

// ---------------------------------------------------------------------------------------------
// Curvature

void compute_curvature(Model& model, int s) {
    Surface& surf = model.surfaces[static_cast<std::size_t>(s)];
    TriMesh& m = surf.mesh;
    constexpr std::uint8_t kCurveEdge = kEdgeRidge | kEdgeCurve | kEdgeBoundary;
    std::vector<VertexHandle> ring;
    std::vector<int> mark(m.n_vertices(), -1);
    for (auto v : m.vertices()) {
        double k = 0.0;
        // Curve nodes: Menger curvature of the curve through the node.
        std::vector<VertexHandle> curve_nb;
        for (auto h : m.voh_range(v)) {
            if (m.property(surf.prop.edge_flags, h.edge()) & kCurveEdge) curve_nb.push_back(h.to());
        }
        if (curve_nb.size() == 2) {
            k = menger_curvature(m.point(curve_nb[0]), m.point(v), m.point(curve_nb[1]));
            m.property(surf.prop.curvature, v) = k;
            continue;
        }
        if (!curve_nb.empty()) {  // corners: curvature is not defined
            m.property(surf.prop.curvature, v) = 0.0;
            continue;
        }
        // Interior node: least-squares quadric over the 2-ring in the tangent frame.
        ring.clear();
        mark[static_cast<std::size_t>(v.idx())] = v.idx();
        for (auto w : m.vv_range(v)) {
            if (mark[static_cast<std::size_t>(w.idx())] != v.idx()) {
                mark[static_cast<std::size_t>(w.idx())] = v.idx();
                ring.push_back(w);
            }
        }
        const std::size_t first_ring = ring.size();
        for (std::size_t i = 0; i < first_ring; ++i) {
            for (auto w : m.vv_range(ring[i])) {
                if (mark[static_cast<std::size_t>(w.idx())] != v.idx()) {
                    mark[static_cast<std::size_t>(w.idx())] = v.idx();
                    ring.push_back(w);
                }
            }
        }
        const Vec3 n = vertex_normal(model, s, v);
        if (ring.size() < 5 || n.norm() == 0.0) {
            m.property(surf.prop.curvature, v) = 0.0;
            continue;
        }
        Vec3 t1 = std::abs(n[0]) < 0.9 ? OpenMesh::cross(n, Vec3(1, 0, 0))
                                       : OpenMesh::cross(n, Vec3(0, 1, 0));
        t1.normalize();
        const Vec3 t2 = OpenMesh::cross(n, t1);
        double scale = 0.0;
        for (VertexHandle w : ring) scale = std::max(scale, (m.point(w) - m.point(v)).norm());
        if (scale == 0.0) {
            m.property(surf.prop.curvature, v) = 0.0;
            continue;
        }
        Eigen::MatrixXd A(static_cast<Eigen::Index>(ring.size()), 5);
        Eigen::VectorXd b(static_cast<Eigen::Index>(ring.size()));
        for (std::size_t i = 0; i < ring.size(); ++i) {
            const Vec3 d = (m.point(ring[i]) - m.point(v)) / scale;  // scaled for conditioning
            const double x = OpenMesh::dot(d, t1), y = OpenMesh::dot(d, t2),
                         z = OpenMesh::dot(d, n);
            const auto r = static_cast<Eigen::Index>(i);
            A(r, 0) = x * x;
            A(r, 1) = x * y;
            A(r, 2) = y * y;
            A(r, 3) = x;
            A(r, 4) = y;
            b(r) = z;
        }
        const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
        // Shape operator of z = a x^2 + b xy + c y^2 + d x + e y at the origin.
        const double fx = c(3), fy = c(4), fxx = 2 * c(0), fxy = c(1), fyy = 2 * c(2);
        const double g = std::sqrt(1.0 + fx * fx + fy * fy);
        Eigen::Matrix2d I, II;
        I << 1 + fx * fx, fx * fy, fx * fy, 1 + fy * fy;
        II << fxx / g, fxy / g, fxy / g, fyy / g;
        const Eigen::Matrix2d S = I.inverse() * II;
        const Eigen::EigenSolver<Eigen::Matrix2d> es(S);
        const double k1 = es.eigenvalues()[0].real(), k2 = es.eigenvalues()[1].real();
        k = std::max(std::abs(k1), std::abs(k2)) / scale;
        m.property(surf.prop.curvature, v) = std::isfinite(k) ? k : 0.0;
    }
}

double assign_spacing(Model& model, const SizingField& field, double gradation, int passes) {
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        Surface& s = model.surfaces[si];
        for (auto v : s.mesh.vertices()) {
            s.mesh.property(s.prop.spacing, v) = field.at(static_cast<int>(si), s.mesh.point(v),
                                                          s.mesh.property(s.prop.curvature, v));
        }
    }
    auto unify_nodes = [&]() {
        for (std::size_t node = 0; node < model.links.node_count(); ++node) {
            const auto& refs = model.links.occurrences(static_cast<int>(node));
            if (refs.size() < 2) continue;
            double h = kInf;
            for (const NodeRef& r : refs) {
                const Surface& s = model.surfaces[static_cast<std::size_t>(r.surface)];
                h = std::min(h, s.mesh.property(s.prop.spacing, r.vertex));
            }
            for (const NodeRef& r : refs) {
                Surface& s = model.surfaces[static_cast<std::size_t>(r.surface)];
                s.mesh.property(s.prop.spacing, r.vertex) = h;
            }
        }
    };
    unify_nodes();
    for (int pass = 0; pass < passes && gradation > 0.0; ++pass) {
        bool changed = false;
        for (Surface& s : model.surfaces) {
            for (auto e : s.mesh.edges()) {
                auto h = s.mesh.halfedge_handle(e, 0);
                const VertexHandle a = s.mesh.from_vertex_handle(h), b = s.mesh.to_vertex_handle(h);
                const double len = s.mesh.calc_edge_length(e);
                double& ha = s.mesh.property(s.prop.spacing, a);
                double& hb = s.mesh.property(s.prop.spacing, b);
                if (hb > ha + gradation * len) {
                    hb = ha + gradation * len;
                    changed = true;
                } else if (ha > hb + gradation * len) {
                    ha = hb + gradation * len;
                    changed = true;
                }
            }
        }
        unify_nodes();
        if (!changed) break;
    }
    double worst = 1.0;
    for (const Surface& s : model.surfaces) {
        for (auto e : s.mesh.edges()) {
            auto h = s.mesh.halfedge_handle(e, 0);
            const double ha = s.mesh.property(s.prop.spacing, s.mesh.from_vertex_handle(h));
            const double hb = s.mesh.property(s.prop.spacing, s.mesh.to_vertex_handle(h));
            if (ha > 0.0 && hb > 0.0) worst = std::max(worst, std::max(ha, hb) / std::min(ha, hb));
        }
    }
    return worst;
}

}  // namespace geomesh
