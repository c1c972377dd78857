// gm-triangulate: horizons from seismic picks (CSV/XYZ, GOCAD VSet, Irap points): a 2.5-D
// Delaunay triangulation in each set's best-fit plane whose border follows the data, holes
// bridged unless large, never across the given faults (issue 14).

#include <cmath>

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "geomesh/triangulate.h"

using namespace geomesh;
using namespace geomesh::tools;

int main(int argc, char** argv) {
    CLI::App app{
        "gm-triangulate: horizons from picks (CSV/XYZ text, GOCAD VSet .vs, Irap points): one "
        "surface per file (or per value of --split-by), triangulated in its best-fit plane, "
        "never across --faults",
        "gm-triangulate"};
    CommonOptions common;
    std::vector<std::string> inputs, faults;
    std::string output, format, split_by;
    TriangulateParams params;
    app.add_option("input", inputs, "pick files")->required();
    app.add_option("-o,--output", output, "output model ('-' = stdout)")->required();
    app.add_option("--format", format, "format of '-' (stdout)");
    app.add_option("--faults", faults, "fault surfaces no triangle may cross");
    app.add_option("--max-edge", params.max_edge,
                   "longest edge of a border triangle [model units]; 0 = 3 x the median edge")
        ->capture_default_str();
    app.add_option("--split-by", split_by,
                   "a column: one surface per value (default: Strati when present; '-' = never)");
    app.add_option("--keep-holes", params.keep_holes,
                   "holes in the data larger than this area stay holes; < 0 = all bridged")
        ->capture_default_str();
    add_common_options(app, common);
    common.validate = [&]() {
        if (!(params.max_edge >= 0.0) || !std::isfinite(params.max_edge))
            throw InvalidInput("max_edge must be >= 0 (0 = 3 x the median edge)");
        if (std::isnan(params.keep_holes)) throw InvalidInput("keep_holes must be a number");
    };
    if (int rc = parse(app, common, argc, argv); rc >= 0) return rc;
    return run_tool(
        "gm-triangulate",
        [&]() {
            check_params(common);
            if (output != "-") format_from_path(output);
            Model fault_model;
            if (!faults.empty()) fault_model = read_models(faults);
            Model model;
            nlohmann::json surfaces = nlohmann::json::array();
            for (const std::string& in : inputs) {
                for (const PickSet& set : read_picks(in, split_by)) {
                    if (model.find_surface(set.name) >= 0) {
                        throw InvalidInput(in + ": a second set of picks named '" + set.name + "'");
                    }
                    const TriangulateReport r = triangulate_picks(set, fault_model, params, model);
                    log(common, "gm-triangulate: " + set.name + ": " + std::to_string(r.picks) +
                                    " picks, " + std::to_string(r.triangles) + " triangles (" +
                                    std::to_string(r.removed_fault) + " across a fault removed)");
                    surfaces.push_back(to_json(r));
                }
            }
            model.rebuild_links();
            write_output(model, output, output == "-" ? format : "", false);
            if (!common.report.empty()) {
                nlohmann::json j = {{"tool", "gm-triangulate"},
                                    {"version", version()},
                                    {"inputs", inputs},
                                    {"faults", faults},
                                    {"output", output},
                                    {"surfaces", surfaces},
                                    {"model", model_summary(model)}};
                write_json(j, common.report);
            }
            return kExitOk;
        },
        &common);
}
