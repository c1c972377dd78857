// gm-remesh: remeshes every surface of a model to the requested spacing (paper sec. 4), keeping
// boundaries, ridges, corners and shared curves, so a conforming model stays conforming.

#include <cmath>
#include <cstdio>

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/quality.h"
#include "geomesh/remesh.h"

using namespace geomesh;
using namespace geomesh::tools;

int main(int argc, char** argv) {
    CLI::App app{
        "gm-remesh: remesh surfaces to a spacing (uniform, per surface, curvature, "
        "sources, background mesh), preserving features and shared curves",
        "gm-remesh"};
    CommonOptions common;
    common.json_only_keys = {"surface_spacing", "sources"};
    std::vector<std::string> inputs;
    std::string output, format;
    bool strict = false;
    RemeshParams params;
    app.add_option("input", inputs, "input files ('-' = stdin); several are merged")->required();
    app.add_option("-o,--output", output, "output file ('-' = stdout)")->required();
    app.add_option("--format", format, "format of '-' (stdin and/or stdout)");
    add_switch(app, "strict", strict, "refuse defective input; exit 5 when warnings are raised");
    add_param_flags(app, params.sizing, sizing_fields());
    add_param_flags(app, params, remesh_fields());
    add_common_options(app, common);
    common.effective_config = [&]() {
        RemeshParams p = params;
        sizing_from_json(p.sizing, common.json_only);
        return nlohmann::json(to_json(p));
    };
    common.validate = [&]() {
        RemeshParams p = params;
        sizing_from_json(p.sizing, common.json_only);
        validate(p);
    };
    if (int rc = parse(app, common, argc, argv); rc >= 0) {
        return rc;
    }
    return run_tool(
        "gm-remesh",
        [&]() {
            check_params(common);
            sizing_from_json(params.sizing, common.json_only);
            const std::string in_fmt = inputs.size() == 1 && inputs[0] == "-" ? format : "";
            const std::string out_fmt = output == "-" ? format : "";
            try {
                if (output != "-") format_from_path(output);
            } catch (const InvalidInput& e) {
                throw UsageError(e.what());
            }
            nlohmann::json repairs;
            Model model = read_input(inputs, in_fmt, strict, common, &repairs);
            log(common, "gm-remesh: " + std::to_string(model.surfaces.size()) + " surfaces, " +
                            std::to_string(model.face_count()) + " triangles");
            const RemeshReport r = remesh(
                model, params, [&](const std::string& line) { log(common, "gm-remesh: " + line); });
            for (const std::string& w : r.warnings) warn(common, "gm-remesh: warning: " + w);
            log_detail(common, "gm-remesh: " + std::to_string(r.splits) + " splits, " +
                                   std::to_string(r.collapses) + " collapses, " +
                                   std::to_string(r.flips) + " flips, " + std::to_string(r.moves) +
                                   " moves; refused: " + std::to_string(r.refused_by_intersection) +
                                   " by the intersection checks, " +
                                   std::to_string(r.refused_by_deviation) +
                                   " by the deviation guard; " + "setup " +
                                   std::to_string(r.seconds_setup) + " s, refine " +
                                   std::to_string(r.seconds_refine) + " s, optimise " +
                                   std::to_string(r.seconds_optimise) + " s");
            // A result with crossings its input did not have would break every later stage: it is
            // refused (the report says where), never written.
            const bool crossed = r.new_crossing_pairs > 0 || r.new_side_conflicts > 0;
            if (!crossed) write_output(model, output, out_fmt);
            if (!crossed) {
                std::string deviation;
                if (std::isfinite(r.deviation_bound)) {
                    char b[160];
                    std::snprintf(b, sizeof b, ", deviation at most %.6g at every point%s",
                                  r.deviation_bound,
                                  r.deviation_left ? " (places beyond the tolerance left: see the "
                                                     "report's deviation)"
                                                   : "");
                    deviation = b;
                }
                log(common, "gm-remesh: " + std::to_string(r.output_triangles) + " triangles in " +
                                std::to_string(r.seconds_total) + " s" + deviation + " -> " +
                                output);
            }
            if (!common.report.empty()) {
                QualityParams qp;
                qp.spacing = params.sizing.spacing;
                nlohmann::json j = {{"tool", "gm-remesh"},
                                    {"version", version()},
                                    {"inputs", inputs},
                                    {"output", output},
                                    {"params", to_json(params)},
                                    {"repairs", repairs},
                                    {"units", units_of(model)},
                                    {"remesh", to_json(r)},
                                    {"quality", to_json(measure_quality(model, qp))}};
                if (crossed) j["error"] = r.warnings.front();
                write_json(j, common.report);
                common.report_written = true;
            }
            if (crossed) {
                throw AlgorithmFailure(
                    (r.new_crossing_pairs > 0
                         ? "the remeshed surfaces would intersect where the input's did not (" +
                               r.new_crossing_examples.front()
                         : "the remeshed surfaces would no longer bound their regions (" +
                               r.new_side_conflict_examples.front()) +
                    "); nothing written. Please report it with the input: gm-remesh checks every "
                    "operation so that this cannot happen");
            }
            return strict && (!repairs["warnings"].empty() || !r.warnings.empty()) ? kExitWarnings
                                                                                   : kExitOk;
        },
        &common);
}
