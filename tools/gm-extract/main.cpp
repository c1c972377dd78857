// gm-extract: a velocity or label cube (GOCAD Voxet, raw cube with a JSON sidecar) to a
// conforming multi-region stair-case surface model (paper sec. 2), ready for gm-remesh or gm-tet.

#include <fstream>
#include <sstream>

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/extract.h"

using namespace geomesh;
using namespace geomesh::tools;

namespace {

std::vector<double> parse_bounds(const std::string& text) {
    std::vector<double> out;
    std::stringstream ss(text);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
        try {
            std::size_t used = 0;
            out.push_back(std::stod(tok, &used));
            if (used != tok.size()) throw std::invalid_argument(tok);
        } catch (const std::exception&) {
            throw UsageError("--ranges: '" + tok + "' is not a number (V0,V1,...,Vn)");
        }
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "gm-extract: classify the cells of a cube (SEG-Y, GOCAD Voxet .vo, raw cube with a "
        ".json sidecar) by value ranges or labels and write the stair-case surface model between "
        "the "
        "regions (paper sec. 2)",
        "gm-extract"};
    CommonOptions common;
    // In a config, "ranges" may also be the paper's tree of nested sub-ranges.
    common.json_only_keys = {"ranges"};
    std::string input, output, format, ranges, names;
    bool binary = false, strict = false;
    ExtractParams params;
    app.add_option("input", input,
                   "cube: SEG-Y .sgy/.segy, GOCAD Voxet .vo or a raw cube's .json sidecar")
        ->required();
    app.add_option("-o,--output", output, "output model ('-' = stdout)")->required();
    app.add_option("--format", format, "format of '-' (stdout)");
    app.add_option("--property", params.property, "property to classify (default: the only one)");
    CubeHeaderOptions cube_options;
    app.add_option("--z-scale", cube_options.z_scale,
                   "SEG-Y: model units per unit of the sample axis (ms for time, the file's "
                   "depth unit)")
        ->capture_default_str();
    app.add_option("--ranges", ranges, "V0,V1,...,Vn: n strata, stratum i = values in [Vi, Vi+1)");
    app.add_flag("--labels", params.labels, "each distinct integer value is its own region");
    app.add_option("--names", names,
                   "JSON file of region names by label ({\"7\": \"name\"} or a list of "
                   "{\"id\", \"name\"})");
    app.add_option("--min-cells", params.min_cells,
                   "a face-connected piece of fewer cells goes to the neighbour it shares most "
                   "faces with (small features, outside features, holes); 0 = off")
        ->capture_default_str();
    app.add_flag("--binary", binary, "binary STL/PLY output");
    app.add_flag("--strict", strict, "exit 5 when warnings are raised (e.g. NaN cells)");
    add_common_options(app, common);
    if (int rc = parse(app, common, argc, argv); rc >= 0) {
        return rc;
    }
    return run_tool("gm-extract", [&]() {
        try {
            if (!ranges.empty()) {
                params.strata = strata_from_bounds(parse_bounds(ranges));
            } else if (common.json_only.contains("ranges")) {
                params.strata = strata_from_json(common.json_only["ranges"]);
            }
            if (!names.empty()) {
                std::ifstream in(names);
                if (!in) throw UsageError("--names: cannot open " + names);
                nlohmann::json j;
                try {
                    j = nlohmann::json::parse(in);
                } catch (const nlohmann::json::exception& e) {
                    throw UsageError("--names: " + names + " is not valid JSON (" + e.what() + ")");
                }
                params.label_names = label_names_from_json(j);
            }
            validate(params);
            if (output != "-") format_from_path(output);
        } catch (const InvalidInput& e) {
            throw UsageError(e.what());
        }
        const CubeHeader cube = read_cube_header(input, cube_options);
        log(common, "gm-extract: " + input + ": " + std::to_string(cube.dims[0]) + " x " +
                        std::to_string(cube.dims[1]) + " x " + std::to_string(cube.dims[2]) +
                        " cells");
        Model model;
        const ExtractReport r = extract_staircase(cube, params, model);
        for (const std::string& w : r.warnings) log(common, "gm-extract: warning: " + w);
        write_output(model, output, output == "-" ? format : "", binary);
        log(common, "gm-extract: " + std::to_string(r.regions.size()) + " regions, " +
                        std::to_string(r.surfaces) + " surfaces, " + std::to_string(r.triangles) +
                        " triangles -> " + output);
        if (!common.report.empty()) {
            nlohmann::json j = to_json(r);
            j["tool"] = "gm-extract";
            j["version"] = version();
            j["input"] = input;
            j["output"] = output;
            j["model"] = model_summary(model);
            write_json(j, common.report);
        }
        return strict && !r.warnings.empty() ? kExitWarnings : kExitOk;
    });
}
