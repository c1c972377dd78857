// gm-view: a picture of a model (any stage: input surfaces, intersected, remeshed, tets) as PNG
// or SVG, without a GUI: coloured by surface, region, patch, quality, edge length or deviation
// from a reference, from any compass bearing and elevation, with the link layer's curves, a
// legend, a scale bar and the model's frame; `--cut` shows the tets a plane crosses.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/view.h"

using namespace geomesh;
using namespace geomesh::tools;

namespace {

// Two numbers A,B of a flag (the list parsed as the cut planes are).
std::vector<double> pair_of(const std::string& text, const std::string& flag) {
    const std::vector<double> v = parse_numbers(text, flag);
    if (v.size() != 2) throw UsageError(flag + ": '" + text + "' is not two numbers A,B");
    return v;
}

std::vector<std::string> names_of(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (!item.empty()) out.push_back(item);
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"gm-view: a picture of a model (PNG, or SVG for small models) without a GUI",
                 "gm-view"};
    CommonOptions common;
    std::vector<std::string> inputs;
    std::string output, format, input_format, color = "surface", view, cut, cut_plane,
                                              size = "1600,1200", surfaces, reference, title, font;
    ViewParams p;
    bool strict = false;
    app.add_option("input", inputs, "input files ('-' = stdin); several are merged into one model")
        ->required();
    app.add_option("-o,--output", output, "the picture: .png or .svg ('-' = stdout, --format)")
        ->required();
    app.add_option("--format", format, "png or svg, for '-' (and the input format of '-')");
    app.add_option("--input-format", input_format, "input format (overrides the extension)");
    app.add_option("--color", color,
                   "surface | region (the region on the viewer's side; tets: theirs) | patch | "
                   "quality (triangles: minimum angle; tets: minimum dihedral) | spacing (mean "
                   "edge length at each node) | deviation (distance to --reference)")
        ->capture_default_str();
    app.add_option("--view", view,
                   "AZIMUTH,ELEVATION in degrees: the compass bearing the viewer looks toward "
                   "(clockwise from north, +Y) and the angle below the horizon it looks down "
                   "(90 = map, north up); default 30,30, with a cut along its normal");
    app.add_option("--cut", cut,
                   "X=VALUE, Y=VALUE or Z=VALUE: the tets this plane crosses, drawn whole, with "
                   "the surfaces behind it dimmed (a surface model: its section)");
    app.add_option("--cut-plane", cut_plane, "PX,PY,PZ,NX,NY,NZ: a cut by any plane");
    app.add_option("--size", size, "W,H of the picture in pixels")->capture_default_str();
    add_switch(app, "edges", p.edges, "draw the edges of every triangle");
    add_switch(app, "curves", p.curves, "draw the curves where surfaces meet (link layer)");
    add_switch(app, "lighting", p.lighting, "shade the faces (off: exact palette colours)");
    app.add_option("--surfaces", surfaces, "NAME,...: draw only these surfaces");
    app.add_option("--vertical-exaggeration", p.vertical_exaggeration,
                   "scale of z about the model's middle")
        ->capture_default_str();
    app.add_option("--spacing", p.spacing,
                   "with --color spacing: colour edge length / H on 0.5..2 (0 = lengths as they "
                   "are, on their own range)")
        ->capture_default_str();
    app.add_option("--reference", reference, "model to measure --color deviation against");
    app.add_option("--title", title, "first caption line (default: the model's name)");
    app.add_option("--font", font, "TrueType font for the text (default: DejaVu Sans)");
    add_switch(app, "strict", strict, "refuse defective input instead of repairing it");
    add_common_options(app, common);
    std::string out_format;
    common.validate = [&]() {
        p.color = parse_view_color(color);
        const std::vector<double> wh = pair_of(size, "--size");
        if (wh[0] != std::floor(wh[0]) || wh[1] != std::floor(wh[1])) {
            throw UsageError("--size: '" + size + "' is not two whole numbers W,H");
        }
        p.width = static_cast<int>(std::clamp(wh[0], -1.0, 1e6));
        p.height = static_cast<int>(std::clamp(wh[1], -1.0, 1e6));
        if (!view.empty()) {
            const std::vector<double> ae = pair_of(view, "--view");
            p.azimuth = ae[0], p.elevation = ae[1], p.view_given = true;
        }
        if (!cut.empty() && !cut_plane.empty()) {
            throw UsageError("--cut and --cut-plane: give one of them");
        }
        if (!cut.empty()) p.cut = parse_axis_cut(cut);
        if (!cut_plane.empty()) p.cut = parse_cut_plane(cut_plane);
        p.surfaces = names_of(surfaces);
        p.title = title;
        p.font = font;
        validate(p);
        if (p.color == ViewColor::deviation && reference.empty()) {
            throw UsageError("--color deviation needs --reference MODEL");
        }
        if (!font.empty() && !std::filesystem::is_regular_file(font)) {
            throw UsageError("--font: no file '" + font + "'");
        }
        if (output.empty()) return;  // --print-config alone
        out_format = output == "-" ? format : std::filesystem::path(output).extension().string();
        if (!out_format.empty() && out_format[0] == '.') out_format.erase(0, 1);
        for (char& c : out_format)
            c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (out_format != "png" && out_format != "svg") {
            throw UsageError("-o " + output + ": the picture must be .png or .svg" +
                             (output == "-" ? " (give --format png|svg)" : ""));
        }
    };
    if (int rc = parse(app, common, argc, argv); rc >= 0) {
        return rc;
    }
    return run_tool(
        "gm-view",
        [&]() {
            check_params(common);
            const std::string in_fmt =
                !input_format.empty()
                    ? input_format
                    : (inputs.size() == 1 && inputs[0] == "-" && format != "png" && format != "svg"
                           ? format
                           : "");
            nlohmann::json repairs;
            const auto t0 = std::chrono::steady_clock::now();
            Model model = read_input(inputs, in_fmt, strict, common, &repairs);
            const auto t1 = std::chrono::steady_clock::now();
            if (!model.regions.empty()) model.assign_face_regions();
            std::vector<std::vector<double>> deviation;
            if (p.color == ViewColor::deviation) {
                const Model ref = read_input({reference}, "", false, common);
                deviation = vertex_deviation(model, ref);
            }
            ViewReport rep;
            const auto* dev = deviation.empty() ? nullptr : &deviation;
            if (out_format == "svg") {
                write_text(render_svg(model, p, dev, &rep), output);
            } else {
                write_png(render_image(model, p, dev, &rep), output);
            }
            const auto seconds = [](auto a, auto b) {
                return std::to_string(std::chrono::duration<double>(b - a).count());
            };
            log_detail(common, "gm-view: read in " + seconds(t0, t1) + " s, drawn and written in " +
                                   seconds(t1, std::chrono::steady_clock::now()) + " s");
            if (!rep.text) {
                warn(common, "gm-view: no font found (" +
                                 (font.empty() ? std::string("install fonts-dejavu-core")
                                               : "--font " + font) +
                                 "): the picture has no text");
            }
            if (!common.report.empty()) {
                nlohmann::json legend = nlohmann::json::array();
                for (const LegendEntry& e : rep.legend) {
                    legend.push_back({{"name", e.name}, {"id", e.id}, {"rgb", e.rgb}});
                }
                nlohmann::json j = {{"tool", "gm-view"},
                                    {"version", version()},
                                    {"inputs", inputs},
                                    {"output", output},
                                    {"format", out_format},
                                    {"size", {p.width, p.height}},
                                    {"color", color},
                                    {"triangles", rep.triangles},
                                    {"tets_cut", rep.tets_cut},
                                    {"boundary_faces", rep.boundary_faces},
                                    {"curve_edges", rep.curve_edges},
                                    {"legend", legend},
                                    {"scale_bar", rep.scale_bar},
                                    {"view_area", {rep.view_width, rep.view_height}},
                                    {"pixels_per_unit", rep.pixels_per_unit},
                                    {"box", rep.box},
                                    {"text", rep.text},
                                    {"model", model_summary(model)},
                                    {"repairs", repairs},
                                    {"units", units_of(model)}};
                if (!rep.field.empty()) {
                    j["field"] = {{"name", rep.field},
                                  {"unit", rep.field_unit},
                                  {"min", rep.field_min},
                                  {"max", rep.field_max}};
                }
                write_json(j, common.report);
            }
            log(common,
                "gm-view: " + std::to_string(rep.triangles) + " triangles" +
                    (p.cut && rep.tets_cut ? ", " + std::to_string(rep.tets_cut) + " tets cut"
                                           : std::string()) +
                    " -> " + output);
            return kExitOk;
        },
        &common);
}
