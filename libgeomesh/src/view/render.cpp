// gm-view's pictures: the scene (coloured, lit triangles and lines in world space), an
// orthographic camera fitted to it, a z-buffered rasteriser, a depth-sorted SVG writer, and the
// legend, scale bar, north arrow and caption around the view.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "font.h"
#include "geomesh/core/error.h"
#include "geomesh/core/model.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/quality.h"
#include "geomesh/view.h"

namespace geomesh {

namespace {

using RGB = std::array<std::uint8_t, 3>;
constexpr RGB kBackground{255, 255, 255};
constexpr RGB kInk{20, 20, 20};
constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kSvgMaxTriangles = 200000;
constexpr std::size_t kLegendMaxEntries = 24;

// A categorical palette (Tableau 20 order: strong colours first, then their light companions),
// continued by golden-ratio hues for models with more parts.
RGB category_color(std::size_t i) {
    static const RGB table[] = {{31, 119, 180},  {255, 127, 14},  {44, 160, 44},   {214, 39, 40},
                                {148, 103, 189}, {140, 86, 75},   {227, 119, 194}, {127, 127, 127},
                                {188, 189, 34},  {23, 190, 207},  {174, 199, 232}, {255, 187, 120},
                                {152, 223, 138}, {255, 152, 150}, {197, 176, 213}, {196, 156, 148},
                                {247, 182, 210}, {199, 199, 199}, {219, 219, 141}, {158, 218, 229}};
    if (i < std::size(table)) return table[i];
    const double h = std::fmod(0.6180339887498949 * static_cast<double>(i), 1.0) * 6.0;
    const double s = 0.65, v = 0.85;
    const int k = static_cast<int>(h);
    const double f = h - k, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    double r = v, g = t, b = p;
    switch (k % 6) {
        case 0:
            r = v, g = t, b = p;
            break;
        case 1:
            r = q, g = v, b = p;
            break;
        case 2:
            r = p, g = v, b = t;
            break;
        case 3:
            r = p, g = q, b = v;
            break;
        case 4:
            r = t, g = p, b = v;
            break;
        default:
            r = v, g = p, b = q;
            break;
    }
    return {static_cast<std::uint8_t>(std::lround(r * 255)),
            static_cast<std::uint8_t>(std::lround(g * 255)),
            static_cast<std::uint8_t>(std::lround(b * 255))};
}

// A perceptually ordered colour map (viridis, sampled at nine points) for continuous fields.
RGB ramp_color(double t) {
    static const double keys[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                      {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                      {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
    if (!std::isfinite(t)) t = 0.0;
    t = std::clamp(t, 0.0, 1.0) * 8.0;
    const int i = std::min(static_cast<int>(t), 7);
    const double f = t - i;
    RGB c{};
    for (int k = 0; k < 3; ++k) {
        c[static_cast<std::size_t>(k)] =
            static_cast<std::uint8_t>(std::lround(keys[i][k] * (1 - f) + keys[i + 1][k] * f));
    }
    return c;
}

RGB scale_color(const RGB& c, double f) {
    RGB out{};
    for (int k = 0; k < 3; ++k) {
        out[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(
            std::clamp(std::lround(c[static_cast<std::size_t>(k)] * f), 0L, 255L));
    }
    return out;
}

RGB mix(const RGB& a, const RGB& b, double t) {
    RGB out{};
    for (int k = 0; k < 3; ++k) {
        const auto i = static_cast<std::size_t>(k);
        out[i] = static_cast<std::uint8_t>(std::lround(a[i] * (1 - t) + b[i] * t));
    }
    return out;
}

std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

struct SceneTri {
    std::array<Vec3, 3> p;  // world (display) coordinates
    std::array<RGB, 3> c;   // colour per corner, before lighting
    bool dim = false;       // a surface behind the cut
};

struct SceneLine {
    Vec3 a, b;
    RGB c;
    double width = 2.0;  // pixels
};

struct Scene {
    std::vector<SceneTri> tris;
    std::vector<SceneLine> lines;
    Box3 box;
    std::vector<LegendEntry> legend;
    std::size_t legend_more = 0;
    bool ramp = false;
    std::string field, unit;
    double lo = 0.0, hi = 1.0;
    std::vector<std::string> caption;
};

// The display frame: z flipped for depth-positive models, then exaggerated about the centre.
struct Display {
    double zsign = 1.0, ve = 1.0, zc = 0.0;
    Vec3 operator()(const Vec3& p) const { return {p[0], p[1], zc + (zsign * p[2] - zc) * ve}; }
};

// Orthographic camera: looking along `look`, screen right `right` (horizontal), screen up `up`.
struct Camera {
    Vec3 look, right, up, eye;
    double scale = 1.0;  // pixels per model unit
    double cx = 0.0, cy = 0.0, ox = 0.0, oy = 0.0;
    std::array<double, 3> project(const Vec3& p) const {
        return {ox + ((p | right) - cx) * scale, oy - ((p | up) - cy) * scale, p | eye};
    }
};

Camera make_camera(double azimuth_deg, double elevation_deg) {
    const double a = azimuth_deg * kPi / 180.0, e = elevation_deg * kPi / 180.0;
    Camera c;
    c.look = Vec3(std::sin(a) * std::cos(e), std::cos(a) * std::cos(e), -std::sin(e));
    c.eye = -c.look;
    c.right = Vec3(std::cos(a), -std::sin(a), 0.0);
    c.up = c.eye % c.right;
    c.up.normalize();
    return c;
}

// Where the view goes in the picture, and the legend and caption beside it.
struct Layout {
    int view_w = 0, view_h = 0;  // the 3-D view: [0, view_w) x [0, view_h)
    int font_px = 12;
};

Layout make_layout(int w, int h) {
    Layout l;
    l.font_px = std::clamp(h / 60, 9, 22);
    l.view_w = w - std::clamp(w / 4, 120, 420);
    l.view_h = h - 3 * l.font_px - l.font_px / 2;
    return l;
}

void fit(Camera& cam, const Box3& box, const Layout& layout) {
    double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
    for (int i = 0; i < 8; ++i) {
        const Vec3 p((i & 1) ? box.hi[0] : box.lo[0], (i & 2) ? box.hi[1] : box.lo[1],
                     (i & 4) ? box.hi[2] : box.lo[2]);
        lo_x = std::min(lo_x, p | cam.right), hi_x = std::max(hi_x, p | cam.right);
        lo_y = std::min(lo_y, p | cam.up), hi_y = std::max(hi_y, p | cam.up);
    }
    const double ex = std::max(hi_x - lo_x, 1e-300), ey = std::max(hi_y - lo_y, 1e-300);
    cam.scale = std::min(0.92 * layout.view_w / ex, 0.92 * layout.view_h / ey);
    if (!std::isfinite(cam.scale) || cam.scale <= 0.0) cam.scale = 1.0;
    cam.cx = 0.5 * (lo_x + hi_x), cam.cy = 0.5 * (lo_y + hi_y);
    cam.ox = 0.5 * layout.view_w, cam.oy = 0.5 * layout.view_h;
}

// Light intensity of a face with normal n: ambient plus diffuse from a light over the viewer's
// left shoulder, two-sided (open surfaces are seen from both sides).
double shade(const Vec3& n, const Camera& cam, bool lighting) {
    if (!lighting) return 1.0;
    Vec3 light = cam.eye * 0.85 + cam.up * 0.45 - cam.right * 0.3;
    light.normalize();
    const double len = n.norm();
    if (!(len > 0.0)) return 0.6;
    return 0.35 + 0.65 * std::abs((n | light) / len);
}

CutPlane unit(const CutPlane& c) {
    CutPlane u = c;
    u.normal.normalize();
    return u;
}

// A coordinate as a user would type it (UTM northings need ten digits).
std::string coord(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

std::string describe_cut(const CutPlane& c) {
    const Vec3& n = c.normal;
    if (c.fraction >= 0.0) {
        for (int k = 0; k < 3; ++k) {
            if (n[k] != 0.0) return std::string(1, "XYZ"[k]) + " = " + fmt(100 * c.fraction) + "%";
        }
    }
    for (int k = 0; k < 3; ++k) {
        if (n[(k + 1) % 3] == 0.0 && n[(k + 2) % 3] == 0.0) {
            return std::string(1, "XYZ"[k]) + " = " + coord(c.point[k]);
        }
    }
    return "plane through " + coord(c.point[0]) + ", " + coord(c.point[1]) + ", " +
           coord(c.point[2]) + " normal " + fmt(n[0]) + ", " + fmt(n[1]) + ", " + fmt(n[2]);
}

// Per-vertex mean length of the incident edges.
std::vector<double> vertex_edge_length(const Surface& s) {
    std::vector<double> sum(s.mesh.n_vertices(), 0.0);
    std::vector<int> count(s.mesh.n_vertices(), 0);
    for (auto e : s.mesh.edges()) {
        const double l = s.mesh.calc_edge_length(e);
        for (int i = 0; i < 2; ++i) {
            const auto v = static_cast<std::size_t>(
                s.mesh.to_vertex_handle(s.mesh.halfedge_handle(e, i)).idx());
            sum[v] += l;
            ++count[v];
        }
    }
    for (std::size_t v = 0; v < sum.size(); ++v) {
        if (count[v] > 0) sum[v] /= count[v];
    }
    return sum;
}

class SceneBuilder {
public:
    SceneBuilder(const Model& m,
                 const ViewParams& p,
                 const std::vector<std::vector<double>>* deviation,
                 const Camera& cam,
                 const Display& display)
        : m_(m), p_(p), dev_(deviation), cam_(cam), disp_(display) {}

    Scene build() {
        select_surfaces();
        if (p_.color == ViewColor::deviation) {
            if (!dev_) throw InvalidInput("--color deviation needs --reference MODEL");
            if (p_.cut && !m_.volume.empty()) {
                throw InvalidInput(
                    "--color deviation colours surfaces: a cut through tetrahedra has none to "
                    "colour (use region, quality or spacing)");
            }
        }
        if (p_.cut) {
            cut_ = unit(*p_.cut);
            // The side kept is the one behind the plane as the viewer sees it.
            side_ = (cut_.normal | to_model_dir(cam_.look)) < 0.0 ? -1.0 : 1.0;
        }
        prepare_categories();
        prepare_field();
        if (p_.cut && !m_.volume.empty()) add_cut_tets();
        // A tet mesh read without its surfaces (an .inp names them only as element faces):
        // its boundary stands in for them.
        if (m_.surfaces.empty() && !m_.volume.empty()) add_volume_boundary();
        add_surfaces();
        if (p_.curves) add_curves();
        if (s_.tris.empty() && s_.lines.empty()) {
            throw InvalidInput(p_.cut ? "the cut plane " + describe_cut(*p_.cut) +
                                            " misses the model (" + extent_text() + ")"
                                      : std::string("nothing to draw: the model has no triangle"));
        }
        finish_legend();
        return std::move(s_);
    }

    ViewReport report;

private:
    // A direction of the display frame back in the model's (z flipped for depth models; the
    // exaggeration does not change the side a point is on for horizontal or vertical planes,
    // and the kept side is judged in model coordinates).
    Vec3 to_model_dir(const Vec3& d) const { return {d[0], d[1], d[2] * disp_.zsign}; }

    double side_of(const Vec3& model_point) const {
        return side_ * ((model_point - cut_.point) | cut_.normal);
    }

    std::string extent_text() const {
        Box3 b;
        for (const Surface& s : m_.surfaces)
            for (auto v : s.mesh.vertices()) b.extend(s.mesh.point(v));
        for (const Vec3& p : m_.volume.points) b.extend(p);
        if (b.empty()) return "the model is empty";
        return "the model spans x " + fmt(b.lo[0]) + " .. " + fmt(b.hi[0]) + ", y " + fmt(b.lo[1]) +
               " .. " + fmt(b.hi[1]) + ", z " + fmt(b.lo[2]) + " .. " + fmt(b.hi[2]);
    }

    void select_surfaces() {
        selected_.assign(m_.surfaces.size(), p_.surfaces.empty());
        for (const std::string& name : p_.surfaces) {
            const int i = m_.find_surface(name);
            if (i < 0) {
                std::string known;
                for (const Surface& s : m_.surfaces) known += (known.empty() ? "" : ", ") + s.name;
                throw InvalidInput("--surfaces: no surface named '" + name +
                                   "' in the model (it has: " + known + ")");
            }
            selected_[static_cast<std::size_t>(i)] = true;
        }
    }

    void prepare_categories() {
        for (std::size_t i = 0; i < m_.surfaces.size(); ++i) {
            surface_color_[m_.surfaces[i].id] = category_color(i);
        }
        std::size_t k = 0;
        for (const Region& r : m_.regions) {
            if (!r.is_universe) region_color_[r.id] = category_color(k++);
        }
        for (std::size_t i = 0; i < m_.patches.size(); ++i) {
            patch_color_[m_.patches[i].id] = category_color(i);
        }
    }

    void prepare_field() {
        const bool tets = p_.cut && !m_.volume.empty();
        switch (p_.color) {
            case ViewColor::quality:
                s_.ramp = true;
                if (tets) {
                    s_.field = "minimum dihedral angle", s_.unit = "deg";
                    s_.lo = 0.0, s_.hi = 70.53;
                } else {
                    s_.field = "minimum angle", s_.unit = "deg";
                    s_.lo = 0.0, s_.hi = 60.0;
                }
                break;
            case ViewColor::spacing: {
                s_.ramp = true;
                s_.field =
                    p_.spacing > 0.0 ? "edge length / spacing " + fmt(p_.spacing) : "edge length";
                s_.unit = p_.spacing > 0.0 ? "" : m_.meta.units;
                std::vector<double> values;
                if (tets) {
                    for (const auto& t : m_.volume.tets) values.push_back(tet_edge_length(t));
                }
                for (std::size_t i = 0; i < m_.surfaces.size(); ++i) {
                    lengths_.push_back(vertex_edge_length(m_.surfaces[i]));
                    if (selected_[i] && !tets) {
                        values.insert(values.end(), lengths_.back().begin(), lengths_.back().end());
                    }
                }
                if (p_.spacing > 0.0) {
                    s_.lo = 0.5, s_.hi = 2.0;  // the band [1/sqrt2, sqrt2] sits in the middle
                } else {
                    range_of(values, 0.01, 0.99);
                }
                break;
            }
            case ViewColor::deviation: {
                s_.ramp = true;
                s_.field = "distance to the reference", s_.unit = m_.meta.units;
                std::vector<double> values;
                for (std::size_t i = 0; i < m_.surfaces.size() && i < dev_->size(); ++i) {
                    if (selected_[i])
                        values.insert(values.end(), (*dev_)[i].begin(), (*dev_)[i].end());
                }
                range_of(values, 0.0, 1.0);
                s_.lo = 0.0;
                break;
            }
            default:
                break;
        }
    }

    void range_of(std::vector<double> v, double qlo, double qhi) {
        if (v.empty()) {
            s_.lo = 0.0, s_.hi = 1.0;
            return;
        }
        std::sort(v.begin(), v.end());
        const auto at = [&](double q) {
            return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
        };
        s_.lo = at(qlo), s_.hi = at(qhi);
        if (!(s_.hi > s_.lo)) s_.hi = s_.lo + (s_.lo == 0.0 ? 1.0 : std::abs(s_.lo) * 1e-3);
    }

    RGB field_color(double v) const { return ramp_color((v - s_.lo) / (s_.hi - s_.lo)); }

    double tet_edge_length(const std::array<int, 4>& t) const {
        double sum = 0.0;
        for (int i = 0; i < 4; ++i) {
            for (int j = i + 1; j < 4; ++j) {
                sum += (m_.volume.points[static_cast<std::size_t>(t[static_cast<std::size_t>(i)])] -
                        m_.volume.points[static_cast<std::size_t>(t[static_cast<std::size_t>(j)])])
                           .norm();
            }
        }
        const double l = sum / 6.0;
        return p_.spacing > 0.0 ? l / p_.spacing : l;
    }

    RGB tet_color(std::size_t t) const {
        const auto& tet = m_.volume.tets[t];
        const auto P = [&](int i) {
            return m_.volume.points[static_cast<std::size_t>(tet[static_cast<std::size_t>(i)])];
        };
        switch (p_.color) {
            case ViewColor::quality:
                return field_color(tet_min_dihedral_deg(P(0), P(1), P(2), P(3)));
            case ViewColor::spacing:
                return field_color(tet_edge_length(tet));
            case ViewColor::surface:
            case ViewColor::patch:
            case ViewColor::region:
            default: {
                const int r = t < m_.volume.tet_region.size() ? m_.volume.tet_region[t] : 0;
                used_regions_.insert(r);
                auto it = region_color_.find(r);
                if (it == region_color_.end()) {
                    it = region_color_.emplace(r, category_color(region_color_.size())).first;
                }
                return it->second;
            }
        }
    }

    void add_tet(std::size_t t, bool dim) {
        static const int faces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
        const auto& tet = m_.volume.tets[t];
        const RGB c = tet_color(t);
        for (const auto& f : faces) {
            SceneTri tri;
            for (int k = 0; k < 3; ++k) {
                const Vec3 p = disp_(
                    m_.volume
                        .points[static_cast<std::size_t>(tet[static_cast<std::size_t>(f[k])])]);
                tri.p[static_cast<std::size_t>(k)] = p;
                tri.c[static_cast<std::size_t>(k)] = c;
                s_.box.extend(p);
            }
            tri.dim = dim;
            s_.tris.push_back(tri);
        }
    }

    void add_cut_tets() {
        for (std::size_t t = 0; t < m_.volume.tets.size(); ++t) {
            double lo = 1e300, hi = -1e300;
            for (int v : m_.volume.tets[t]) {
                const double d = side_of(m_.volume.points[static_cast<std::size_t>(v)]);
                lo = std::min(lo, d), hi = std::max(hi, d);
            }
            // Crossed, or reaching the plane from the kept side (a plane through a layer of
            // nodes crosses no tet strictly).
            if (lo <= 0.0 && hi > 0.0) {
                add_tet(t, false);
                ++report.tets_cut;
            }
        }
        if (report.tets_cut == 0) {
            throw InvalidInput("the cut plane " + describe_cut(*p_.cut) +
                               " crosses no tetrahedron (" + extent_text() + ")");
        }
    }

    // A tet mesh read without surfaces: its boundary faces (faces of one tet only).
    void add_volume_boundary() {
        std::map<std::array<int, 3>, std::pair<std::size_t, int>> faces;
        static const int fv[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
        for (std::size_t t = 0; t < m_.volume.tets.size(); ++t) {
            for (int f = 0; f < 4; ++f) {
                std::array<int, 3> key{};
                for (int k = 0; k < 3; ++k) {
                    key[static_cast<std::size_t>(k)] =
                        m_.volume.tets[t][static_cast<std::size_t>(fv[f][k])];
                }
                std::sort(key.begin(), key.end());
                auto [it, fresh] = faces.emplace(key, std::make_pair(t, f));
                if (!fresh) it->second.second = -1;
            }
        }
        for (const auto& [key, tf] : faces) {
            if (tf.second < 0) continue;
            SceneTri tri;
            double side = 0.0;
            for (int k = 0; k < 3; ++k) {
                const Vec3& q = m_.volume.points[static_cast<std::size_t>(
                    m_.volume.tets[tf.first][static_cast<std::size_t>(fv[tf.second][k])])];
                if (p_.cut) side += side_of(q);
                tri.p[static_cast<std::size_t>(k)] = disp_(q);
            }
            if (side < 0.0) continue;  // in front of the cut
            const RGB c = tet_color(tf.first);
            for (int k = 0; k < 3; ++k) {
                tri.c[static_cast<std::size_t>(k)] = c;
                s_.box.extend(tri.p[static_cast<std::size_t>(k)]);
            }
            tri.dim = p_.cut.has_value();
            s_.tris.push_back(tri);
            ++report.boundary_faces;
        }
    }

    RGB face_color(std::size_t si, FaceHandle f, const Vec3& normal_model) {
        const Surface& s = m_.surfaces[si];
        switch (p_.color) {
            case ViewColor::region: {
                const auto r = s.mesh.property(s.prop.region, f);
                // The region on the viewer's side; the other side's where that is the universe
                // or no region.
                const bool front = (normal_model | to_model_dir(cam_.eye)) >= 0.0;
                int id = front ? r[0] : r[1];
                if (region_color_.count(id) == 0) id = front ? r[1] : r[0];
                const auto it = region_color_.find(id);
                if (it == region_color_.end()) return {190, 190, 190};
                used_regions_.insert(id);
                return it->second;
            }
            case ViewColor::patch: {
                const int id = s.mesh.property(s.prop.patch, f);
                used_patches_.insert(id);
                const auto it = patch_color_.find(id);
                if (it == patch_color_.end()) {
                    return patch_color_.emplace(id, category_color(patch_color_.size()))
                        .first->second;
                }
                return it->second;
            }
            case ViewColor::quality: {
                auto it = s.mesh.cfv_iter(f);
                const Vec3 a = s.mesh.point(*it), b = s.mesh.point(*++it), c = s.mesh.point(*++it);
                const auto ang = triangle_angles_deg(a, b, c);
                return field_color(std::min({ang[0], ang[1], ang[2]}));
            }
            case ViewColor::surface:
            default:
                return surface_color_.at(s.id);
        }
    }

    void add_surfaces() {
        const bool regions = p_.color == ViewColor::region;
        if (regions && m_.regions.empty() && m_.volume.empty()) {
            throw InvalidInput(
                "--color region: the model has no regions (run gm-intersect first, or colour by "
                "surface)");
        }
        for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
            if (!selected_[si]) continue;
            const Surface& s = m_.surfaces[si];
            const bool per_vertex =
                p_.color == ViewColor::spacing || p_.color == ViewColor::deviation;
            const bool by_surface = p_.color == ViewColor::surface;
            const RGB surface_rgb = surface_color_.at(s.id);
            for (auto f : s.mesh.faces()) {
                auto it = s.mesh.cfv_iter(f);
                const VertexHandle v[3] = {*it, *++it, *++it};
                const Vec3 a = s.mesh.point(v[0]), b = s.mesh.point(v[1]), c = s.mesh.point(v[2]);
                bool dim = false;
                if (p_.cut) {
                    const double da = side_of(a), db = side_of(b), dc = side_of(c);
                    if (!m_.volume.empty()) {
                        if (da + db + dc < 0.0) continue;  // in front of the plane: cut away
                        dim = true;
                    } else {
                        add_trace(si, a, b, c, da, db, dc);
                        if (da + db + dc < 0.0) continue;
                        dim = true;
                    }
                }
                SceneTri tri;
                tri.dim = dim;
                const Vec3 n = (b - a) % (c - a);
                RGB flat{};
                if (by_surface) {
                    flat = surface_rgb;
                } else if (!per_vertex) {
                    flat = face_color(si, f, n);
                }
                for (int k = 0; k < 3; ++k) {
                    const auto kk = static_cast<std::size_t>(k);
                    tri.p[kk] = disp_(s.mesh.point(v[k]));
                    s_.box.extend(tri.p[kk]);
                    const auto vi = static_cast<std::size_t>(v[k].idx());
                    if (p_.color == ViewColor::spacing) {
                        const double l = lengths_[si][vi];
                        tri.c[kk] = field_color(p_.spacing > 0.0 ? l / p_.spacing : l);
                    } else if (p_.color == ViewColor::deviation) {
                        const double d =
                            si < dev_->size() && vi < (*dev_)[si].size() ? (*dev_)[si][vi] : 0.0;
                        tri.c[kk] = field_color(d);
                    } else {
                        tri.c[kk] = flat;
                    }
                }
                s_.tris.push_back(tri);
                ++report.triangles;
            }
            if (p_.color == ViewColor::surface) used_surfaces_.insert(s.id);
        }
    }

    // A surface model cut by a plane: the trace of each triangle on the plane, in the
    // surface's colour (a cross-section).
    void add_trace(std::size_t si,
                   const Vec3& a,
                   const Vec3& b,
                   const Vec3& c,
                   double da,
                   double db,
                   double dc) {
        const Vec3 p[3] = {a, b, c};
        const double d[3] = {da, db, dc};
        std::vector<Vec3> hits;
        for (int i = 0; i < 3; ++i) {
            const int j = (i + 1) % 3;
            if ((d[i] < 0.0) != (d[j] < 0.0)) {
                const double t = d[i] / (d[i] - d[j]);
                hits.push_back(p[i] + (p[j] - p[i]) * t);
            }
        }
        if (hits.size() != 2) return;
        RGB col = p_.color == ViewColor::surface ? surface_color_.at(m_.surfaces[si].id) : kInk;
        s_.lines.push_back({disp_(hits[0]), disp_(hits[1]), col, 3.0});
        s_.box.extend(s_.lines.back().a);
        s_.box.extend(s_.lines.back().b);
        used_surfaces_.insert(m_.surfaces[si].id);
        ++traces_;
    }

    void add_curves() {
        for (const Curve& curve : m_.links.curves(m_)) {
            bool shown = false;
            for (int s : curve.surfaces) {
                if (s >= 0 && static_cast<std::size_t>(s) < selected_.size() &&
                    selected_[static_cast<std::size_t>(s)]) {
                    shown = true;
                }
            }
            if (!shown) continue;
            for (std::size_t i = 0; i + 1 < curve.nodes.size(); ++i) {
                const Vec3 a = node_point(curve.nodes[i]), b = node_point(curve.nodes[i + 1]);
                if (p_.cut && side_of(a) + side_of(b) < 0.0) continue;
                s_.lines.push_back({disp_(a), disp_(b), kInk, 2.0});
                ++report.curve_edges;
            }
        }
    }

    Vec3 node_point(int node) const {
        const NodeRef& r = m_.links.occurrences(node).front();
        return m_.surfaces[static_cast<std::size_t>(r.surface)].mesh.point(r.vertex);
    }

    void finish_legend() {
        if (s_.ramp) return;
        if (p_.color == ViewColor::region) {
            for (const Region& r : m_.regions) {
                if (!r.is_universe && used_regions_.count(r.id)) {
                    s_.legend.push_back({r.name, region_color_.at(r.id), r.id});
                }
            }
            for (int id : used_regions_) {  // tet regions the model does not name
                if (std::none_of(m_.regions.begin(), m_.regions.end(),
                                 [&](const Region& r) { return r.id == id; })) {
                    s_.legend.push_back({"region " + std::to_string(id), region_color_.at(id), id});
                }
            }
        } else if (p_.color == ViewColor::patch) {
            for (int id : used_patches_) {
                const Patch* p = m_.find_patch(id);
                std::string name = p && !p->name.empty() ? p->name : "patch " + std::to_string(id);
                if (p) {
                    name = m_.surfaces[m_.surface_index(p->surface_id)].name + ": " + name;
                }
                s_.legend.push_back({name, patch_color_.at(id), id});
            }
        } else {
            for (const Surface& s : m_.surfaces) {
                if (used_surfaces_.count(s.id)) {
                    s_.legend.push_back({s.name, surface_color_.at(s.id), s.id});
                }
            }
            if (!m_.volume.empty() && (p_.cut || m_.surfaces.empty())) {  // tets: by region
                // Said apart from the surfaces only where both are in the legend.
                const std::string suffix = used_surfaces_.empty() ? "" : " (tets)";
                for (int id : used_regions_) {
                    std::string name = "region " + std::to_string(id);
                    for (const Region& r : m_.regions) {
                        if (r.id == id) name = r.name;
                    }
                    s_.legend.push_back({name + suffix, region_color_.at(id), id});
                }
            }
        }
        report.legend = s_.legend;
        if (s_.legend.size() > kLegendMaxEntries) {
            s_.legend_more = s_.legend.size() - (kLegendMaxEntries - 1);
            s_.legend.resize(kLegendMaxEntries - 1);
        }
    }

public:
    std::size_t traces_ = 0;

private:
    const Model& m_;
    const ViewParams& p_;
    const std::vector<std::vector<double>>* dev_;
    const Camera& cam_;
    const Display& disp_;
    Scene s_;
    CutPlane cut_;
    double side_ = 1.0;
    std::vector<bool> selected_;
    std::map<int, RGB> surface_color_, patch_color_;
    mutable std::map<int, RGB> region_color_;
    mutable std::set<int> used_regions_;
    std::set<int> used_patches_, used_surfaces_;
    std::vector<std::vector<double>> lengths_;
};

// Everything both renderers need: the scene, the camera fitted to it, the layout.
struct Prepared {
    Scene scene;
    Camera cam;
    Layout layout;
    ViewReport report;
};

Prepared prepare_resolved(const Model& model,
                          const ViewParams& params,
                          const std::vector<std::vector<double>>* deviation,
                          double az,
                          double el);

Prepared prepare(const Model& model,
                 const ViewParams& params,
                 const std::vector<std::vector<double>>* deviation) {
    validate(params);
    double az = params.azimuth, el = params.elevation;
    if (params.cut && !params.view_given) {
        // Look along the cut's normal: down for a horizontal cut, nearly level otherwise, a
        // little oblique so that the tets show their depth.
        Vec3 n = params.cut->normal;
        n.normalize();
        if (std::abs(n[2]) >= 0.7) {
            az = 20.0, el = 60.0;
        } else {
            az = std::atan2(n[0], n[1]) * 180.0 / kPi + 20.0, el = 20.0;
        }
    }
    ViewParams resolved = params;
    if (resolved.cut && resolved.cut->fraction >= 0.0) {
        Box3 b;
        for (const Surface& s : model.surfaces)
            for (auto v : s.mesh.vertices()) b.extend(s.mesh.point(v));
        for (const Vec3& p : model.volume.points) b.extend(p);
        if (!b.empty()) {
            CutPlane& c = *resolved.cut;
            for (int k = 0; k < 3; ++k) {
                if (c.normal[k] != 0.0) c.point[k] = b.lo[k] + c.fraction * (b.hi[k] - b.lo[k]);
            }
            c.fraction = -1.0;
        }
    }
    return prepare_resolved(model, resolved, deviation, az, el);
}

Prepared prepare_resolved(const Model& model,
                          const ViewParams& params,
                          const std::vector<std::vector<double>>* deviation,
                          double az,
                          double el) {
    Prepared out;
    out.cam = make_camera(az, el);
    Display disp;
    disp.zsign = model.meta.z_positive_down ? -1.0 : 1.0;
    disp.ve = params.vertical_exaggeration;
    {
        Box3 b;
        for (const Surface& s : model.surfaces)
            for (auto v : s.mesh.vertices()) b.extend(s.mesh.point(v));
        for (const Vec3& p : model.volume.points) b.extend(p);
        if (!b.empty()) disp.zc = disp.zsign * 0.5 * (b.lo[2] + b.hi[2]);
    }
    SceneBuilder builder(model, params, deviation, out.cam, disp);
    out.scene = builder.build();
    out.report = builder.report;
    out.layout = make_layout(params.width, params.height);
    fit(out.cam, out.scene.box, out.layout);
    const Scene& s = out.scene;
    out.report.field = s.field;
    out.report.field_unit = s.unit;
    out.report.field_min = s.ramp ? s.lo : 0.0;
    out.report.field_max = s.ramp ? s.hi : 0.0;
    out.report.box = {s.box.lo[0], s.box.lo[1], s.box.lo[2], s.box.hi[0], s.box.hi[1], s.box.hi[2]};
    // Caption: what, how seen, in which frame.
    std::string title = params.title.empty() ? model.meta.name : params.title;
    std::string what = out.report.triangles > 0 || model.volume.empty()
                           ? std::to_string(out.report.triangles) + " triangles"
                           : std::to_string(model.volume.tets.size()) + " tetrahedra";
    if (params.cut) {
        what += model.volume.empty() ? ", section " + describe_cut(*params.cut)
                                     : ", cut " + describe_cut(*params.cut) + ": " +
                                           std::to_string(out.report.tets_cut) + " crossed";
    }
    std::string colour = s.ramp                              ? s.field
                         : params.color == ViewColor::region ? "region"
                         : params.color == ViewColor::patch  ? "patch"
                                                             : "surface";
    if (!model.volume.empty() && !s.ramp && params.color != ViewColor::region &&
        (params.cut || model.surfaces.empty())) {
        colour += " (tetrahedra: region)";
    }
    if (out.report.boundary_faces > 0) {
        what += ", " + std::to_string(out.report.boundary_faces) + " boundary faces of the tets";
    }
    out.scene.caption.push_back((title.empty() ? std::string() : title + " - ") + what +
                                " - colour: " + colour);
    std::string frame =
        "view toward " + fmt(az) + " deg, elevation " + fmt(el) +
        " deg - CRS: " + (model.meta.crs.empty() ? "not given" : model.meta.crs) + " - " +
        (model.meta.z_positive_down ? "z positive down (depth), drawn down" : "z up (elevation)");
    if (params.vertical_exaggeration != 1.0) {
        frame += " - vertical exaggeration x" + fmt(params.vertical_exaggeration);
    }
    out.scene.caption.push_back(frame);
    // Scale bar: a round length near a fifth of the view's width.
    const double target = 0.2 * out.layout.view_w / out.cam.scale;
    const double p10 = std::pow(10.0, std::floor(std::log10(target)));
    double bar = p10;
    for (double k : {1.0, 2.0, 5.0}) {
        if (k * p10 <= target) bar = k * p10;
    }
    out.report.scale_bar = bar;
    out.report.view_width = out.layout.view_w;
    out.report.view_height = out.layout.view_h;
    out.report.pixels_per_unit = out.cam.scale;
    return out;
}

// ---- raster ------------------------------------------------------------------------------

class Raster {
public:
    Raster(int w, int h) : w_(w), h_(h), depth_(static_cast<std::size_t>(w) * h, -1e300) {
        img_.width = w, img_.height = h;
        img_.rgb.resize(static_cast<std::size_t>(w) * h * 3);
        for (std::size_t i = 0; i < img_.rgb.size(); i += 3) {
            img_.rgb[i] = kBackground[0], img_.rgb[i + 1] = kBackground[1],
            img_.rgb[i + 2] = kBackground[2];
        }
    }

    // Fills a triangle (screen x, y, depth per corner) with interpolated colours; with
    // `edges`, pixels within 0.6 px of an edge are darkened. Clipped to [0, clip_w) x [0, clip_h).
    void triangle(const std::array<std::array<double, 3>, 3>& q,
                  const std::array<RGB, 3>& c,
                  bool edges,
                  int clip_w,
                  int clip_h) {
        const double area =
            (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]);
        if (!(std::abs(area) > 0.0)) return;
        const int x0 =
            std::max(0, static_cast<int>(std::floor(std::min({q[0][0], q[1][0], q[2][0]}))));
        const int x1 = std::min(clip_w - 1,
                                static_cast<int>(std::ceil(std::max({q[0][0], q[1][0], q[2][0]}))));
        const int y0 =
            std::max(0, static_cast<int>(std::floor(std::min({q[0][1], q[1][1], q[2][1]}))));
        const int y1 = std::min(clip_h - 1,
                                static_cast<int>(std::ceil(std::max({q[0][1], q[1][1], q[2][1]}))));
        if (x0 > x1 || y0 > y1) return;
        const bool flat = c[0] == c[1] && c[1] == c[2];
        double len[3] = {1.0, 1.0, 1.0};
        for (int i = 0; i < 3 && edges; ++i) {
            const auto& a = q[static_cast<std::size_t>((i + 1) % 3)];
            const auto& b = q[static_cast<std::size_t>((i + 2) % 3)];
            len[i] = std::hypot(b[0] - a[0], b[1] - a[1]);
        }
        const double inv = 1.0 / area;
        for (int y = y0; y <= y1; ++y) {
            const double py = y + 0.5;
            for (int x = x0; x <= x1; ++x) {
                const double px = x + 0.5;
                double w[3];
                for (int i = 0; i < 3; ++i) {
                    const auto& a = q[static_cast<std::size_t>((i + 1) % 3)];
                    const auto& b = q[static_cast<std::size_t>((i + 2) % 3)];
                    w[i] = ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])) * inv;
                }
                if (w[0] < 0.0 || w[1] < 0.0 || w[2] < 0.0) continue;
                const double z = w[0] * q[0][2] + w[1] * q[1][2] + w[2] * q[2][2];
                const std::size_t at = static_cast<std::size_t>(y) * w_ + x;
                if (!(z > depth_[at])) continue;
                depth_[at] = z;
                RGB col = c[0];
                if (!flat) {
                    for (int k = 0; k < 3; ++k) {
                        const auto kk = static_cast<std::size_t>(k);
                        col[kk] = static_cast<std::uint8_t>(
                            std::lround(w[0] * c[0][kk] + w[1] * c[1][kk] + w[2] * c[2][kk]));
                    }
                }
                if (edges) {
                    // Distance to edge i in pixels: w_i * 2 * area / |edge i|.
                    const double a2 = std::abs(area);
                    const double d = std::min({w[0] * a2 / std::max(len[0], 1e-12),
                                               w[1] * a2 / std::max(len[1], 1e-12),
                                               w[2] * a2 / std::max(len[2], 1e-12)});
                    if (d < 0.6) col = scale_color(col, 0.45);
                }
                put(at, col);
            }
        }
    }

    // A line of `width` pixels, drawn where it is not more than `bias` behind the surface.
    void line(const std::array<double, 3>& a,
              const std::array<double, 3>& b,
              const RGB& c,
              double width,
              double bias,
              int clip_w,
              int clip_h) {
        const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
        const int steps = std::max(1, static_cast<int>(std::ceil(len * 2.0)));
        const double r = 0.5 * width;
        const int ri = static_cast<int>(std::ceil(r));
        for (int s = 0; s <= steps; ++s) {
            const double t = static_cast<double>(s) / steps;
            const double x = a[0] + (b[0] - a[0]) * t, y = a[1] + (b[1] - a[1]) * t;
            const double z = a[2] + (b[2] - a[2]) * t;
            for (int dy = -ri; dy <= ri; ++dy) {
                for (int dx = -ri; dx <= ri; ++dx) {
                    const int px = static_cast<int>(std::floor(x)) + dx;
                    const int py = static_cast<int>(std::floor(y)) + dy;
                    if (px < 0 || py < 0 || px >= clip_w || py >= clip_h) continue;
                    const double ex = px + 0.5 - x, ey = py + 0.5 - y;
                    if (ex * ex + ey * ey > r * r + 0.25) continue;
                    const std::size_t at = static_cast<std::size_t>(py) * w_ + px;
                    if (z + bias < depth_[at]) continue;
                    put(at, c);
                }
            }
        }
    }

    void rect(int x0, int y0, int x1, int y1, const RGB& c) {
        for (int y = std::max(0, y0); y < std::min(h_, y1); ++y) {
            for (int x = std::max(0, x0); x < std::min(w_, x1); ++x) {
                put(static_cast<std::size_t>(y) * w_ + x, c);
            }
        }
    }

    Image& image() { return img_; }

private:
    void put(std::size_t at, const RGB& c) {
        img_.rgb[at * 3] = c[0], img_.rgb[at * 3 + 1] = c[1], img_.rgb[at * 3 + 2] = c[2];
    }
    int w_, h_;
    std::vector<double> depth_;
    Image img_;
};

std::array<RGB, 3> lit_colors(const SceneTri& t, const Camera& cam, bool lighting) {
    const Vec3 n = (t.p[1] - t.p[0]) % (t.p[2] - t.p[0]);
    const double f = shade(n, cam, lighting);
    std::array<RGB, 3> c{};
    for (int k = 0; k < 3; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        c[kk] = scale_color(t.c[kk], f);
        if (t.dim) c[kk] = mix(c[kk], kBackground, 0.6);
    }
    return c;
}

std::string arrow_label(const Camera& cam, double& dx, double& dy) {
    // North (+Y) on the screen.
    const Vec3 north(0.0, 1.0, 0.0);
    dx = north | cam.right, dy = -(north | cam.up);
    const double l = std::hypot(dx, dy);
    if (l < 0.15) return "";  // looking (nearly) north or south along a level line: no arrow
    dx /= l, dy /= l;
    return "N";
}

}  // namespace

ViewColor parse_view_color(const std::string& name) {
    static const std::map<std::string, ViewColor> names = {
        {"surface", ViewColor::surface}, {"region", ViewColor::region},
        {"patch", ViewColor::patch},     {"quality", ViewColor::quality},
        {"spacing", ViewColor::spacing}, {"deviation", ViewColor::deviation}};
    const auto it = names.find(name);
    if (it == names.end()) {
        throw InvalidInput("unknown colouring '" + name +
                           "' (surface, region, patch, quality, spacing, deviation)");
    }
    return it->second;
}

std::vector<double> parse_numbers(const std::string& text, const std::string& what) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        std::size_t used = 0;
        double x = 0.0;
        try {
            x = std::stod(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
        if (used == 0 || used != item.size() || !std::isfinite(x)) {
            throw InvalidInput(what + ": '" + item + "' is not a finite number");
        }
        v.push_back(x);
    }
    return v;
}

CutPlane parse_axis_cut(const std::string& text) {
    const auto eq = text.find('=');
    if (eq != 1 || text.size() < 3) {
        throw InvalidInput("--cut: '" + text + "' is not X=VALUE, Y=VALUE or Z=VALUE");
    }
    const char axis = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
    if (axis != 'X' && axis != 'Y' && axis != 'Z') {
        throw InvalidInput("--cut: the axis of '" + text + "' is not X, Y or Z");
    }
    std::string value = text.substr(2);
    const bool percent = !value.empty() && value.back() == '%';
    if (percent) value.pop_back();
    const std::vector<double> v = parse_numbers(value, "--cut");
    if (v.size() != 1) throw InvalidInput("--cut: '" + text + "' needs one value");
    CutPlane c;
    const int k = axis - 'X';
    c.normal = Vec3(0.0, 0.0, 0.0);
    c.normal[k] = 1.0;
    if (percent) {
        if (v[0] < 0.0 || v[0] > 100.0) {
            throw InvalidInput("--cut: '" + text + "': a percentage is in 0..100");
        }
        c.fraction = v[0] / 100.0;
    } else {
        c.point[k] = v[0];
    }
    return c;
}

CutPlane parse_cut_plane(const std::string& text) {
    const std::vector<double> v = parse_numbers(text, "--cut-plane");
    if (v.size() != 6) {
        throw InvalidInput("--cut-plane: '" + text + "' is not PX,PY,PZ,NX,NY,NZ");
    }
    CutPlane c;
    c.point = Vec3(v[0], v[1], v[2]);
    c.normal = Vec3(v[3], v[4], v[5]);
    if (!(c.normal.norm() > 0.0)) throw InvalidInput("--cut-plane: the normal is zero");
    return c;
}

void validate(const ViewParams& p) {
    if (p.width < 64 || p.width > 8192 || p.height < 64 || p.height > 8192) {
        throw InvalidInput("size " + std::to_string(p.width) + "x" + std::to_string(p.height) +
                           ": width and height must be in 64..8192 pixels");
    }
    if (!std::isfinite(p.azimuth) || !std::isfinite(p.elevation) || p.elevation < -90.0 ||
        p.elevation > 90.0) {
        throw InvalidInput("view: the azimuth must be finite and the elevation in -90..90 deg");
    }
    if (!(p.vertical_exaggeration > 0.0) || !std::isfinite(p.vertical_exaggeration) ||
        p.vertical_exaggeration > 1000.0) {
        throw InvalidInput("vertical_exaggeration must be in (0, 1000]");
    }
    if (!(p.spacing >= 0.0) || !std::isfinite(p.spacing)) {
        throw InvalidInput("spacing must be >= 0");
    }
}

Image render_image(const Model& model,
                   const ViewParams& params,
                   const std::vector<std::vector<double>>* deviation,
                   ViewReport* report) {
    Prepared pr = prepare(model, params, deviation);
    const Scene& s = pr.scene;
    const Camera& cam = pr.cam;
    const Layout& lay = pr.layout;
    Raster ras(params.width, params.height);
    for (const SceneTri& t : s.tris) {
        std::array<std::array<double, 3>, 3> q{};
        for (int k = 0; k < 3; ++k)
            q[static_cast<std::size_t>(k)] = cam.project(t.p[static_cast<std::size_t>(k)]);
        ras.triangle(q, lit_colors(t, cam, params.lighting), params.edges && !t.dim, lay.view_w,
                     lay.view_h);
    }
    const double bias = 0.004 * s.box.diagonal();
    for (const SceneLine& l : s.lines) {
        ras.line(cam.project(l.a), cam.project(l.b), l.c, l.width, bias, lay.view_w, lay.view_h);
    }
    // Frame of the view.
    ras.rect(lay.view_w, 0, lay.view_w + 1, lay.view_h, {200, 200, 200});
    ras.rect(0, lay.view_h, params.width, lay.view_h + 1, {200, 200, 200});

    view::Font font(params.font, lay.font_px);
    pr.report.text = font.ok();
    const int fp = lay.font_px;
    const int lx = lay.view_w + fp;  // legend column
    int ly = fp * 2;
    Image& img = ras.image();
    if (s.ramp) {
        font.draw(img, lx, ly, s.field + (s.unit.empty() ? "" : " [" + s.unit + "]"), kInk);
        ly += fp;
        const int bar_h = std::max(40, lay.view_h * 3 / 5), bar_w = std::max(12, fp * 3 / 2);
        for (int y = 0; y < bar_h; ++y) {
            const RGB c = ramp_color(1.0 - static_cast<double>(y) / (bar_h - 1));
            ras.rect(lx, ly + y, lx + bar_w, ly + y + 1, c);
        }
        for (int k = 0; k <= 4; ++k) {
            const int y = ly + (bar_h - 1) * (4 - k) / 4;
            ras.rect(lx + bar_w, y, lx + bar_w + fp / 2, y + 1, kInk);
            font.draw(img, lx + bar_w + fp * 2 / 3, y + fp / 3, fmt(s.lo + (s.hi - s.lo) * k / 4.0),
                      kInk);
        }
    } else {
        const int room = params.width - (lx + fp * 3 / 2) - fp / 2;
        for (const LegendEntry& e : s.legend) {
            ras.rect(lx, ly - fp + 2, lx + fp, ly + 2, e.rgb);
            std::string name = e.name;
            if (font.width(name) > room) {  // shortened, with "..." to say so
                while (name.size() > 1 && font.width(name + "...") > room) {
                    name.pop_back();
                    while (!name.empty() &&
                           (static_cast<unsigned char>(name.back()) & 0xC0) == 0x80) {
                        name.pop_back();  // never cut a UTF-8 sequence
                    }
                }
                name += "...";
            }
            font.draw(img, lx + fp * 3 / 2, ly, name, kInk);
            ly += fp * 3 / 2;
        }
        if (s.legend_more > 0) {
            font.draw(img, lx, ly, "... and " + std::to_string(s.legend_more) + " more", kInk);
        }
    }
    // Scale bar and north arrow in the view's lower left corner.
    const int bx = fp, by = lay.view_h - fp;
    const int bar_px = static_cast<int>(std::lround(pr.report.scale_bar * cam.scale));
    ras.rect(bx, by - 2, bx + bar_px, by + 1, kInk);
    ras.rect(bx, by - fp / 2, bx + 1, by + 1, kInk);
    ras.rect(bx + bar_px - 1, by - fp / 2, bx + bar_px, by + 1, kInk);
    font.draw(img, bx, by - fp / 2 - 3, coord(pr.report.scale_bar) + " " + model.meta.units, kInk);
    double dx = 0.0, dy = 0.0;
    if (!arrow_label(cam, dx, dy).empty()) {
        const double ax = bx + bar_px + 3.0 * fp, ay = by - 1.5 * fp, L = 1.2 * fp;
        ras.line({ax - dx * L, ay - dy * L, 0.0}, {ax + dx * L, ay + dy * L, 0.0}, kInk, 2.0, 1e300,
                 params.width, params.height);
        ras.line({ax + dx * L, ay + dy * L, 0.0},
                 {ax + dx * L * 0.4 - dy * L * 0.4, ay + dy * L * 0.4 + dx * L * 0.4, 0.0}, kInk,
                 2.0, 1e300, params.width, params.height);
        ras.line({ax + dx * L, ay + dy * L, 0.0},
                 {ax + dx * L * 0.4 + dy * L * 0.4, ay + dy * L * 0.4 - dx * L * 0.4, 0.0}, kInk,
                 2.0, 1e300, params.width, params.height);
        font.draw(img, static_cast<int>(ax + dx * L * 1.6) - fp / 3,
                  static_cast<int>(ay + dy * L * 1.6) + fp / 3, "N", kInk);
    }
    // Caption under the view.
    for (std::size_t i = 0; i < s.caption.size(); ++i) {
        font.draw(img, fp / 2, lay.view_h + fp + static_cast<int>(i) * fp * 5 / 4, s.caption[i],
                  kInk);
    }
    if (report) *report = pr.report;
    return std::move(img);
}

std::string render_svg(const Model& model,
                       const ViewParams& params,
                       const std::vector<std::vector<double>>* deviation,
                       ViewReport* report) {
    Prepared pr = prepare(model, params, deviation);
    const Scene& s = pr.scene;
    if (s.tris.size() > kSvgMaxTriangles) {
        throw InvalidInput("SVG is for small models: " + std::to_string(s.tris.size()) +
                           " triangles to draw (at most " + std::to_string(kSvgMaxTriangles) +
                           "); write a PNG instead");
    }
    const Camera& cam = pr.cam;
    const Layout& lay = pr.layout;
    const int fp = lay.font_px;
    const auto hex = [](const RGB& c) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
        return std::string(buf);
    };
    const auto esc = [](const std::string& t) {
        std::string o;
        for (char ch : t) {
            switch (ch) {
                case '<':
                    o += "&lt;";
                    break;
                case '>':
                    o += "&gt;";
                    break;
                case '&':
                    o += "&amp;";
                    break;
                case '"':
                    o += "&quot;";
                    break;
                default:
                    o += ch;
            }
        }
        return o;
    };
    std::ostringstream o;
    o.precision(6);
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << params.width << "\" height=\""
      << params.height << "\" viewBox=\"0 0 " << params.width << ' ' << params.height
      << "\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"" << fp << "\">\n";
    o << "<rect width=\"100%\" height=\"100%\" fill=\"" << hex(kBackground) << "\"/>\n";
    o << "<clipPath id=\"view\"><rect width=\"" << lay.view_w << "\" height=\"" << lay.view_h
      << "\"/></clipPath>\n<g clip-path=\"url(#view)\" stroke-linejoin=\"round\">\n";
    // Back to front by the depth of the centroid (painter's algorithm), ties by scene order.
    std::vector<std::size_t> order(s.tris.size());
    std::vector<double> depth(s.tris.size());
    for (std::size_t i = 0; i < s.tris.size(); ++i) {
        order[i] = i;
        depth[i] = ((s.tris[i].p[0] + s.tris[i].p[1] + s.tris[i].p[2]) / 3.0) | cam.eye;
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return depth[a] < depth[b]; });
    for (std::size_t i : order) {
        const SceneTri& t = s.tris[i];
        const auto c = lit_colors(t, cam, params.lighting);
        RGB avg{};
        for (int k = 0; k < 3; ++k) {
            const auto kk = static_cast<std::size_t>(k);
            avg[kk] = static_cast<std::uint8_t>((c[0][kk] + c[1][kk] + c[2][kk] + 1) / 3);
        }
        o << "<polygon points=\"";
        for (int k = 0; k < 3; ++k) {
            const auto q = cam.project(t.p[static_cast<std::size_t>(k)]);
            o << (k ? " " : "") << q[0] << ',' << q[1];
        }
        const RGB stroke = params.edges && !t.dim ? scale_color(avg, 0.45) : avg;
        o << "\" fill=\"" << hex(avg) << "\" stroke=\"" << hex(stroke) << "\" stroke-width=\""
          << (params.edges ? 0.8 : 0.5) << "\"/>\n";
    }
    for (const SceneLine& l : s.lines) {
        const auto a = cam.project(l.a), b = cam.project(l.b);
        o << "<line x1=\"" << a[0] << "\" y1=\"" << a[1] << "\" x2=\"" << b[0] << "\" y2=\"" << b[1]
          << "\" stroke=\"" << hex(l.c) << "\" stroke-width=\"" << l.width
          << "\" stroke-linecap=\"round\"/>\n";
    }
    o << "</g>\n";
    const int lx = lay.view_w + fp;
    int ly = fp * 2;
    if (s.ramp) {
        o << "<text x=\"" << lx << "\" y=\"" << ly << "\">"
          << esc(s.field + (s.unit.empty() ? "" : " [" + s.unit + "]")) << "</text>\n";
        ly += fp;
        const int bar_h = std::max(40, lay.view_h * 3 / 5), bar_w = std::max(12, fp * 3 / 2);
        o << "<defs><linearGradient id=\"ramp\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">";
        for (int k = 0; k <= 8; ++k) {
            o << "<stop offset=\"" << k / 8.0 << "\" stop-color=\"" << hex(ramp_color(k / 8.0))
              << "\"/>";
        }
        o << "</linearGradient></defs>\n<rect x=\"" << lx << "\" y=\"" << ly << "\" width=\""
          << bar_w << "\" height=\"" << bar_h << "\" fill=\"url(#ramp)\"/>\n";
        for (int k = 0; k <= 4; ++k) {
            const int y = ly + (bar_h - 1) * (4 - k) / 4;
            o << "<text x=\"" << lx + bar_w + fp * 2 / 3 << "\" y=\"" << y + fp / 3 << "\">"
              << fmt(s.lo + (s.hi - s.lo) * k / 4.0) << "</text>\n";
        }
    } else {
        for (const LegendEntry& e : s.legend) {
            o << "<rect x=\"" << lx << "\" y=\"" << ly - fp + 2 << "\" width=\"" << fp
              << "\" height=\"" << fp << "\" fill=\"" << hex(e.rgb) << "\"/><text x=\""
              << lx + fp * 3 / 2 << "\" y=\"" << ly << "\">" << esc(e.name) << "</text>\n";
            ly += fp * 3 / 2;
        }
        if (s.legend_more > 0) {
            o << "<text x=\"" << lx << "\" y=\"" << ly << "\">... and " << s.legend_more
              << " more</text>\n";
        }
    }
    const int bx = fp, by = lay.view_h - fp;
    const double bar_px = pr.report.scale_bar * cam.scale;
    o << "<path d=\"M" << bx << ' ' << by - fp / 2 << " V" << by << " H" << bx + bar_px << " V"
      << by - fp / 2 << "\" fill=\"none\" stroke=\"" << hex(kInk) << "\" stroke-width=\"2\"/>\n";
    o << "<text x=\"" << bx << "\" y=\"" << by - fp / 2 - 3 << "\">" << coord(pr.report.scale_bar)
      << ' ' << esc(model.meta.units) << "</text>\n";
    for (std::size_t i = 0; i < s.caption.size(); ++i) {
        o << "<text x=\"" << fp / 2 << "\" y=\""
          << lay.view_h + fp + static_cast<int>(i) * fp * 5 / 4 << "\">" << esc(s.caption[i])
          << "</text>\n";
    }
    o << "</svg>\n";
    pr.report.text = true;
    if (report) *report = pr.report;
    return o.str();
}

}  // namespace geomesh
