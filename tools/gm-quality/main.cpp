// gm-quality: the paper's quality figures (sec. 6) of a model as a JSON report on stdout, and
// optionally the histograms as SVG figures.

#include <chrono>
#include <cmath>
#include <filesystem>

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/intersect.h"
#include "geomesh/quality.h"
#include "geomesh/remesh.h"
#include "geomesh/tet.h"

using namespace geomesh;
using namespace geomesh::tools;

int main(int argc, char** argv) {
    CLI::App app{"gm-quality: quality report of a mesh (JSON on stdout)", "gm-quality"};
    CommonOptions common;
    std::vector<std::string> inputs;
    std::string format, svg_dir, reference, output = "-";
    double spacing = 0.0;
    bool self = true, strict = false;
    app.add_option("input", inputs, "input files ('-' = stdin); several are merged into one model")
        ->required();
    app.add_option("-o,--output", output, "the JSON report ('-' = stdout, the default)")
        ->capture_default_str();
    app.add_option("--format", format, "format of '-'");
    app.add_option("--spacing", spacing,
                   "requested spacing H: normalise edge lengths by it; 0 = none")
        ->capture_default_str();
    app.add_option("--svg", svg_dir, "write histogram SVG figures into this directory");
    app.add_option("--reference", reference,
                   "model to compare with: Hausdorff distance overall and per surface (by name)");
    int density = 4;
    app.add_option("--sample-density", density,
                   "with --reference: each face and edge sampled on a grid of step median edge / "
                   "this (0 = nodes and face centroids only)")
        ->capture_default_str();
    double bound_tol = 0.01;
    app.add_option("--bound-tolerance", bound_tol,
                   "with --reference and a density: faces refined until the largest distance is "
                   "bounded within this share of it (hausdorff_upper; 0 = sampled only)")
        ->capture_default_str();
    add_switch(app, "self-intersections", self, "search for self-intersecting triangle pairs");
    add_switch(app, "strict", strict, "refuse defective input instead of repairing it");
    add_common_options(app, common);
    common.validate = [&]() {
        QualityParams p;
        p.spacing = spacing;
        validate(p);
        if (density < 0 || density > 64) throw InvalidInput("sample_density must be in 0..64");
        if (!(bound_tol >= 0.0 && bound_tol <= 1.0))
            throw InvalidInput("bound_tolerance must be in 0..1");
    };
    if (int rc = parse(app, common, argc, argv); rc >= 0) {
        return rc;
    }
    return run_tool(
        "gm-quality",
        [&]() {
            QualityParams params;
            params.spacing = spacing;
            params.self_intersections = self;
            check_params(common);
            nlohmann::json repairs;
            const auto t0 = std::chrono::steady_clock::now();
            Model model = read_input(inputs, format, strict, common, &repairs);
            const auto t1 = std::chrono::steady_clock::now();
            const QualityReport report = measure_quality(model, params);
            log_detail(common,
                       "gm-quality: " + std::to_string(model.surfaces.size()) + " surfaces, " +
                           std::to_string(model.face_count()) + " triangles, " +
                           std::to_string(model.volume.tets.size()) + " tets; read in " +
                           std::to_string(std::chrono::duration<double>(t1 - t0).count()) +
                           " s, measured in " +
                           std::to_string(
                               std::chrono::duration<double>(std::chrono::steady_clock::now() - t1)
                                   .count()) +
                           " s");
            nlohmann::json j = to_json(report);
            if (!model.volume.empty()) {
                j["volume"] = to_json(measure_volume(model));  // tets: dihedral angles, regions
            } else if (!model.regions.empty()) {
                // A surface model's regions: id, name and the volume their sides enclose.
                nlohmann::json list = nlohmann::json::array();
                for (const RegionMeasure& m : measure_regions(model)) {
                    list.push_back(
                        {{"id", m.id},
                         {"name", m.name},
                         {"universe", m.universe},
                         {"volume", m.universe ? nlohmann::json() : nlohmann::json(m.volume)}});
                }
                j["region_list"] = list;
            }
            if (!reference.empty()) {
                const Model ref = read_input({reference}, "", false, common);
                const HausdorffSample h = hausdorff_sample(model, ref, density, bound_tol);
                auto finite = [](double x) {
                    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json();
                };
                j["hausdorff"] = h.distance;
                j["hausdorff_upper"] = finite(h.upper);
                j["hausdorff_at"] = {{"point", {h.at[0], h.at[1], h.at[2]}},
                                     {"surface", h.surface},
                                     {"on", h.from_first ? "input" : "reference"}};
                const std::vector<HausdorffSample> per =
                    hausdorff_by_surface(model, ref, density, bound_tol);
                for (std::size_t i = 0; i < per.size() && i < j["surfaces"].size(); ++i) {
                    const bool none = per[i].distance < 0.0;
                    j["surfaces"][i]["hausdorff"] =
                        none ? nlohmann::json() : nlohmann::json(per[i].distance);
                    j["surfaces"][i]["hausdorff_upper"] =
                        none ? nlohmann::json() : finite(per[i].upper);
                }
                if (spacing > 0.0) j["hausdorff_rel"] = j["hausdorff"].get<double>() / spacing;
            }
            j["inputs"] = inputs;
            j["repairs"] = repairs;
            j["units"] = units_of(model);
            if (!svg_dir.empty()) {
                std::filesystem::create_directories(svg_dir);
                const auto& o = report.overall;
                write_text(histogram_svg(o.edge_length, "Normalised edge length",
                                         report.normalised ? "length / spacing" : "length"),
                           svg_dir + "/edge_length.svg");
                write_text(
                    histogram_svg(o.node_ratio, "Ratio of shortest to longest edge at a node",
                                  "min / max"),
                    svg_dir + "/node_ratio.svg");
                write_text(
                    histogram_svg(o.min_angle_deg, "Minimum angle of each triangle", "degrees"),
                    svg_dir + "/min_angle.svg");
            }
            if (!common.report.empty()) {
                write_json(j, common.report);
            }
            write_text(j.dump(2) + "\n", output);
            return kExitOk;
        },
        &common);
}
