// gm-intersect: makes one conforming, watertight, multi-region surface model from separately
// made horizons, faults and bounding planes (paper sec. 3.1-3.3, Algorithm 1): exact
// intersection curves shared by every surface through them, the domain bounded by a box or an
// extruded polygon, everything outside it removed, and the regions identified and named.

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/intersect.h"

using namespace geomesh;
using namespace geomesh::tools;

int main(int argc, char** argv) {
    CLI::App app{
        "gm-intersect: intersect surfaces into one conforming model bounded by a box or an "
        "extruded polygon, with its regions",
        "gm-intersect"};
    CommonOptions common;
    common.json_only_keys = {"region_names"};
    common.normalize_config = normalize_intersect_json;
    std::vector<std::string> inputs;
    std::string output, format;
    bool strict = false, reorient = false;
    IntersectParams params;
    app.add_option("input", inputs, "input surfaces ('-' = stdin); several files are merged")
        ->required();
    app.add_option("-o,--output", output, "output file ('-' = stdout)")->required();
    app.add_option("--format", format, "format of '-' (stdin and/or stdout)");
    add_switch(app, "strict", strict, "refuse defective input; exit 5 when warnings are raised");
    add_switch(app, "reorient", reorient,
               "accept surfaces whose triangles disagree in orientation (repaired on reading) "
               "instead of refusing them");
    add_param_flags(app, params, intersect_fields());
    add_common_options(app, common);
    common.effective_config = [&]() {
        IntersectParams p = params;
        if (common.json_only.contains("region_names")) {
            intersect_from_json(p, {{"region_names", common.json_only["region_names"]}});
        }
        nlohmann::json j = to_json(p);
        j["reorient"] = reorient;
        return j;
    };
    common.validate = [&]() {
        IntersectParams p = params;
        if (common.json_only.contains("region_names")) {
            intersect_from_json(p, {{"region_names", common.json_only["region_names"]}});
        }
        validate(p);
        make_domain(p);  // a malformed box or polygon is a usage error
    };
    if (int rc = parse(app, common, argc, argv); rc >= 0) {
        return rc;
    }
    return run_tool(
        "gm-intersect",
        [&]() {
            check_params(common);
            if (common.json_only.contains("region_names")) {
                intersect_from_json(params, {{"region_names", common.json_only["region_names"]}});
            }
            const std::string in_fmt = inputs.size() == 1 && inputs[0] == "-" ? format : "";
            const std::string out_fmt = output == "-" ? format : "";
            try {
                if (output != "-") format_from_path(output);
            } catch (const InvalidInput& e) {
                throw UsageError(e.what());
            }
            nlohmann::json repairs;
            Model model = read_input(inputs, in_fmt, strict, common, &repairs);
            if (!reorient && repairs["reoriented_triangles"].get<std::size_t>() > 0) {
                std::string why;
                for (const auto& w : repairs["warnings"]) {
                    const std::string s = w.get<std::string>();
                    if (s.find("reoriented") != std::string::npos) why = s;
                }
                throw InvalidInput(
                    "inconsistent orientation: " + why +
                    " (region sides depend on it; fix the input or pass --reorient)");
            }
            log(common, "gm-intersect: " + std::to_string(model.surfaces.size()) + " surfaces, " +
                            std::to_string(model.face_count()) + " triangles");
            const IntersectReport r = intersect(model, params, [&](const std::string& line) {
                log(common, "gm-intersect: " + line);
            });
            for (const std::string& w : r.warnings) warn(common, "gm-intersect: warning: " + w);
            write_output(model, output, out_fmt);
            std::size_t regions = 0;
            for (const Region& reg : model.regions) regions += reg.is_universe ? 0 : 1;
            log(common, "gm-intersect: " + std::to_string(r.output_triangles) + " triangles, " +
                            std::to_string(r.curves) + " curves, " + std::to_string(regions) +
                            " regions (+ universe), " + std::to_string(r.open_edges) +
                            " open edges, " + std::to_string(r.self_intersecting_pairs) +
                            " self-intersections, in " + std::to_string(r.seconds_total) +
                            " s -> " + output);
            log_detail(common, "gm-intersect: " + std::to_string(r.pairs_overlapping) +
                                   " pairs of surfaces overlapping, " +
                                   std::to_string(r.pairs_intersecting) + " intersecting; " +
                                   std::to_string(r.snapped_vertices) + " vertices snapped; " +
                                   "corefinement " + std::to_string(r.seconds_corefine) +
                                   " s, regions and cleanup " + std::to_string(r.seconds_regions) +
                                   " s");
            if (!common.report.empty()) {
                nlohmann::ordered_json p = to_json(params);
                p["reorient"] = reorient;
                nlohmann::ordered_json j;
                j["tool"] = "gm-intersect";
                j["version"] = version();
                j["inputs"] = inputs;
                j["output"] = output;
                j["params"] = p;
                j["repairs"] = repairs;
                j["units"] = units_of(model);
                const nlohmann::ordered_json body = to_json(r, model);
                for (auto it = body.begin(); it != body.end(); ++it) j[it.key()] = it.value();
                write_json(nlohmann::json(j), common.report);
            }
            const bool warned = !repairs["warnings"].empty() || !r.warnings.empty();
            return strict && warned ? kExitWarnings : kExitOk;
        },
        &common);
}
