// gm-convert: converts a model between every format geomesh reads and writes, keeping names,
// surface ids, patches and regions; repairs what real data needs (welding, degenerate and
// duplicate triangles, orientation) and says so, or refuses with --strict.

#include <chrono>

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"

using namespace geomesh;
using namespace geomesh::tools;

int main(int argc, char** argv) {
    CLI::App app{
        "gm-convert: convert a surface model between formats "
        "(inp obj off stl ply ts ml -> inp obj off stl ply ts ml vtu msh msh22 exo)",
        "gm-convert"};
    CommonOptions common;
    std::vector<std::string> inputs;
    std::string output, format, input_format, output_format;
    bool strict = false, binary = false;
    app.add_option("input", inputs, "input files ('-' = stdin); several are merged into one model")
        ->required();
    app.add_option("-o,--output", output, "output file ('-' = stdout)")->required();
    app.add_option("--format", format, "format of '-' (stdin and/or stdout)");
    app.add_option("--input-format", input_format, "input format (overrides the extension)");
    app.add_option("--output-format", output_format, "output format (overrides the extension)");
    add_switch(app, "strict", strict, "refuse defective input instead of repairing it");
    add_switch(app, "binary", binary, "binary STL/PLY output");
    add_common_options(app, common);
    if (int rc = parse(app, common, argc, argv); rc >= 0) {
        return rc;
    }
    return run_tool(
        "gm-convert",
        [&]() {
            const std::string in_fmt = !input_format.empty()
                                           ? input_format
                                           : (inputs.size() == 1 && inputs[0] == "-" ? format : "");
            const std::string out_fmt =
                !output_format.empty() ? output_format : (output == "-" ? format : "");
            // Fail on an unknown output format before reading anything.
            try {
                if (!out_fmt.empty()) {
                    parse_format(out_fmt);
                } else if (output != "-") {
                    format_from_path(output);
                }
                if (!in_fmt.empty()) {
                    parse_format(in_fmt);
                }
            } catch (const InvalidInput& e) {
                throw UsageError(e.what());
            }
            nlohmann::json repairs;
            const auto t0 = std::chrono::steady_clock::now();
            Model model = read_input(inputs, in_fmt, strict, common, &repairs);
            const auto t1 = std::chrono::steady_clock::now();
            write_output(model, output, out_fmt, binary);
            const auto t2 = std::chrono::steady_clock::now();
            log_detail(common, "gm-convert: read in " +
                                   std::to_string(std::chrono::duration<double>(t1 - t0).count()) +
                                   " s, written in " +
                                   std::to_string(std::chrono::duration<double>(t2 - t1).count()) +
                                   " s");
            if (!common.report.empty()) {
                write_json({{"tool", "gm-convert"},
                            {"version", version()},
                            {"inputs", inputs},
                            {"output", output},
                            {"model", model_summary(model)},
                            {"repairs", repairs}},
                           common.report);
            }
            std::string what = std::to_string(model.surfaces.size()) + " surfaces, " +
                               std::to_string(model.face_count()) + " triangles";
            if (!model.volume.empty()) {
                what += ", " + std::to_string(model.volume.tets.size()) + " tets, " +
                        std::to_string(model.regions.size()) + " regions";
            }
            log(common, "gm-convert: " + what + " -> " + output);
            for (const Surface& s : model.surfaces) {
                log_detail(common, "gm-convert: surface '" + s.name + "' (" +
                                       std::string(to_string(s.kind)) +
                                       "): " + std::to_string(s.mesh.n_faces()) + " triangles");
            }
            return kExitOk;
        },
        &common);
}
