#pragma once
/// \file view.h
/// Pictures of a model without a GUI (gm-view): an orthographic view from a compass bearing and
/// an elevation, rendered by a z-buffered rasteriser into an RGB image (written as PNG) or as a
/// depth-sorted SVG for small models. Faces are coloured by surface, region, patch, quality,
/// edge length or deviation from a reference, lit, optionally with their edges; the curves of the
/// link layer are drawn on top. A cut plane shows the tetrahedra it crosses, whole, with the
/// surfaces behind it dimmed (the paper's Figs. 6b and 14). A legend (names or a colour bar with
/// units), a scale bar and the model's CRS and z convention go into the picture.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh {

class Model;

enum class ViewColor { surface, region, patch, quality, spacing, deviation };
/// "surface", "region", ...; \throws InvalidInput for an unknown name.
ViewColor parse_view_color(const std::string& name);

/// A plane: a point on it and its normal (not necessarily unit).
struct CutPlane {
    Vec3 point{0.0, 0.0, 0.0};
    Vec3 normal{1.0, 0.0, 0.0};
    /// >= 0: the plane is at this fraction of the model's extent along its (axis) normal,
    /// resolved when drawing ("X=50%"); < 0: `point` as given.
    double fraction = -1.0;
};
/// Parses "A,B,..." into finite numbers; `what` (e.g. "--size") names the option in the
/// message. \throws InvalidInput.
std::vector<double> parse_numbers(const std::string& text, const std::string& what);
/// Parses "X=VALUE", "Y=VALUE", "Z=VALUE" (case-insensitive axis), or "X=P%" for P percent of
/// the model's extent along the axis. \throws InvalidInput.
CutPlane parse_axis_cut(const std::string& text);
/// Parses "PX,PY,PZ,NX,NY,NZ". \throws InvalidInput (six numbers, a non-zero normal).
CutPlane parse_cut_plane(const std::string& text);

struct ViewParams {
    ViewColor color = ViewColor::surface;
    /// Compass bearing the viewer looks toward [deg clockwise from north = +Y], and the view's
    /// elevation above the horizon [deg]: 90 looks straight down (a map, north up).
    double azimuth = 30.0;
    double elevation = 30.0;
    bool view_given = false;  ///< false: with a cut, the view looks along the cut's normal
    std::optional<CutPlane> cut;
    int width = 1600;
    int height = 1200;
    bool edges = false;    ///< draw every triangle's edges
    bool curves = true;    ///< draw the link layer's curves (intersection lines) on top
    bool lighting = true;  ///< false: flat colours (exact palette colours, for tests and maps)
    std::vector<std::string> surfaces;  ///< only these surfaces (names); empty = all
    double vertical_exaggeration = 1.0;
    double spacing = 0.0;  ///< --color spacing: edge length / spacing on a fixed scale; 0 = raw
    std::string title;     ///< first line of the caption; empty = the model's name
    std::string font;      ///< TrueType font; empty = DejaVu Sans where Debian installs it
};
void validate(const ViewParams& params);

/// One legend entry: a name (a surface, a region, a patch) and its colour.
struct LegendEntry {
    std::string name;
    std::array<std::uint8_t, 3> rgb{};
    int id = 0;  ///< surface id, region id or patch id
};

/// What was drawn, for the report.
struct ViewReport {
    std::size_t triangles = 0;        ///< surface triangles drawn (after selection and cut)
    std::size_t tets_cut = 0;         ///< tetrahedra crossed by the cut plane
    std::size_t boundary_faces = 0;   ///< faces of a tet mesh's boundary drawn (no surfaces read)
    std::size_t curve_edges = 0;      ///< link-layer curve edges drawn
    std::vector<LegendEntry> legend;  ///< categorical colourings
    std::string field;                ///< continuous colourings: what the colour bar shows
    std::string field_unit;           ///< its unit ("m", "deg", "" for ratios)
    double field_min = 0.0, field_max = 0.0;  ///< the colour bar's range
    double scale_bar = 0.0;                   ///< length of the scale bar [model units]
    bool text = false;                        ///< a font was found and text was drawn
    std::array<double, 6> box{};              ///< bounding box of what was drawn (display frame)
    int view_width = 0, view_height = 0;      ///< the 3-D view: pixels [0, w) x [0, h) top left
    double pixels_per_unit = 0.0;             ///< the view's scale
};

/// An RGB image, rows top to bottom.
struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;  ///< width * height * 3
};

/// Renders `model` (its surfaces, and with a cut its tetrahedra). `deviation`: per surface, per
/// vertex, the distance to a reference (required for ViewColor::deviation). \throws InvalidInput
/// (unknown surface name, nothing to draw, a cut plane that misses the model, a colouring the
/// model cannot give).
Image render_image(const Model& model,
                   const ViewParams& params,
                   const std::vector<std::vector<double>>* deviation = nullptr,
                   ViewReport* report = nullptr);
/// The same picture as SVG: triangles sorted back to front (painter's algorithm), text as text.
std::string render_svg(const Model& model,
                       const ViewParams& params,
                       const std::vector<std::vector<double>>* deviation = nullptr,
                       ViewReport* report = nullptr);

/// Writes `image` as PNG to `path` atomically ("-" = stdout). \throws IoError.
void write_png(const Image& image, const std::string& path);

/// Distance of every vertex of every surface of `model` to the nearest triangle of `reference`
/// (any surface), by surface and vertex index. Exact closest-point queries (CGAL AABB tree).
std::vector<std::vector<double>> vertex_deviation(const Model& model, const Model& reference);

}  // namespace geomesh
