#include "cli.h"

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "geomesh/core/error.h"
#include "geomesh/io/io.h"

namespace geomesh::tools {

void add_common_options(CLI::App& app, CommonOptions& common) {
    app.add_option("--config", common.config, "JSON file of options (keys = long option names)");
    app.add_option("--report", common.report, "write a JSON report to this file");
    app.add_flag("--print-config", common.print_config,
                 "print the effective options as JSON and exit");
    app.add_flag("-q,--quiet", common.quiet, "no progress messages");
    app.add_flag("-v,--verbose", common.verbose, "more progress messages");
    app.set_version_flag("--version", version());
}

CLI::Option* add_switch(CLI::App& app,
                        const std::string& name,
                        bool& value,
                        const std::string& help) {
    const std::string text = help + " (default: " + (value ? "on" : "off") + ")";
    return app.add_flag("--" + name + ",!--no-" + name, value, text)
        ->default_str(value ? "true" : "false");
}

namespace {

std::string option_key(const CLI::Option* opt) {
    std::string name = opt->get_single_name();
    for (char& c : name) {
        if (c == '-') c = '_';
    }
    return name;
}

// Arguments equivalent to the config file, to be parsed before the real ones.
std::vector<std::string> config_args(CLI::App& app,
                                     const std::string& path,
                                     CommonOptions& common) {
    std::ifstream in(path);
    if (!in) {
        throw UsageError("cannot open config '" + path + "': " + std::strerror(errno));
    }
    nlohmann::json j;
    try {
        in >> j;
    } catch (const std::exception& e) {
        throw UsageError("config '" + path + "' is not valid JSON: " + e.what());
    }
    if (!j.is_object()) {
        throw UsageError("config '" + path + "' must be a JSON object");
    }
    if (common.normalize_config) {
        try {
            common.normalize_config(j);
        } catch (const std::exception& e) {
            throw UsageError("config '" + path + "': " + e.what());
        }
    }
    std::vector<std::string> args;
    for (auto it = j.begin(); it != j.end(); ++it) {
        std::string flag = it.key();
        for (char& c : flag) {
            if (c == '_') c = '-';
        }
        if (std::find(common.json_only_keys.begin(), common.json_only_keys.end(), it.key()) !=
            common.json_only_keys.end()) {
            common.json_only[it.key()] = it.value();
            continue;
        }
        const CLI::Option* opt = app.get_option_no_throw("--" + flag);
        if (!opt || flag == "config" || flag == "print-config") {
            throw UsageError("config '" + path + "': unknown key '" + it.key() + "'");
        }
        const auto& v = it.value();
        if (opt->get_expected_max() == 0) {  // a switch
            if (!v.is_boolean()) {
                throw UsageError("config '" + path + "': '" + it.key() + "' must be true or false");
            }
            args.push_back("--" + flag + "=" + (v.get<bool>() ? "true" : "false"));
        } else if (v.is_array()) {
            for (const auto& e : v) {
                args.push_back("--" + flag);
                args.push_back(e.is_string() ? e.get<std::string>() : e.dump());
            }
        } else {
            args.push_back("--" + flag);
            args.push_back(v.is_string() ? v.get<std::string>() : v.dump());
        }
    }
    return args;
}

}  // namespace

void check_params(const CommonOptions& common) {
    if (!common.validate) return;
    try {
        common.validate();
    } catch (const InvalidInput& e) {
        throw UsageError(e.what());
    }
}

namespace {

// The value of an option as JSON of its type (CLI11's type name: FLOAT, INT, UINT, BOOLEAN,
// TEXT; "... " for a list).
nlohmann::json typed(const CLI::Option* opt, const std::vector<std::string>& values) {
    const std::string type = opt->get_type_name();
    auto one = [&](const std::string& v) -> nlohmann::json {
        try {
            if (type.rfind("FLOAT", 0) == 0) return std::stod(v);
            if (type.rfind("INT", 0) == 0) return std::stoll(v);
            if (type.rfind("UINT", 0) == 0) return std::stoull(v);
            if (type.rfind("BOOLEAN", 0) == 0) return v == "true" || v == "1" || v == "on";
        } catch (const std::exception&) {
        }
        return v;
    };
    if (opt->get_items_expected_max() > 1) {
        nlohmann::json a = nlohmann::json::array();
        for (const std::string& v : values) a.push_back(one(v));
        return a;
    }
    if (values.empty())
        return type.rfind("TEXT", 0) == 0 ? nlohmann::json("") : nlohmann::json(nullptr);
    return one(values.back());
}

}  // namespace

namespace {
// The tools build big meshes in many large vectors that are freed and allocated again stage after
// stage. glibc serves each large block with its own mmap and unmaps it on free, so every new
// vector page-faults its memory in again: a quarter of the time of reading a 1M-triangle file.
// Keeping freed memory in the heap instead saves that (peak memory changes little: the blocks
// are reused).
void tune_allocator() {
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_TOP_PAD, 64 << 20);
}

// Meshes are big arrays walked in mesh order, not memory order: with 4 KiB pages most of the
// time of building a 2M-triangle mesh goes to TLB misses and page faults. glibc's
// malloc.hugetlb tunable backs the heap with transparent huge pages (where the kernel allows
// them: "madvise" mode, Debian's default), which halves the CPU time of reading it
// (bench/RESULTS.md). Tunables are read only at start-up, so the tool starts itself again once
// with it set; never under valgrind (the new process would run outside it), never when the
// user set the tunable or GEOMESH_NO_HUGEPAGES, and it just goes on if exec fails.
void use_huge_pages(char** argv) {
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;
    if (std::getenv("GEOMESH_NO_HUGEPAGES")) return;
    // Started once again already: never a second time (a process in secure-execution mode
    // loses GLIBC_TUNABLES at start-up and would otherwise start itself again forever).
    if (std::getenv("GEOMESH_HUGEPAGES_TRIED")) return;
    if (setenv("GEOMESH_HUGEPAGES_TRIED", "1", 1) != 0) return;
    const char* preload = std::getenv("LD_PRELOAD");
    if (preload && std::strstr(preload, "vgpreload")) return;  // valgrind
    const std::string value = tunables && *tunables
                                  ? std::string(tunables) + ":glibc.malloc.hugetlb=1"
                                  : std::string("glibc.malloc.hugetlb=1");
    if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
    execv("/proc/self/exe", argv);
    // Still here: exec failed (no /proc); go on without huge pages.
}
}  // namespace

int parse(CLI::App& app, CommonOptions& common, int argc, char** argv) {
    use_huge_pages(argv);
    tune_allocator();
    std::vector<std::string> args;
    std::string config;
    bool printing = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--config" && i + 1 < argc) {
            config = argv[i + 1];
        } else if (a.rfind("--config=", 0) == 0) {
            config = a.substr(9);
        }
        printing = printing || a == "--print-config";
    }
    // --print-config needs no input and no output.
    if (printing) {
        for (CLI::Option* opt : app.get_options()) opt->required(false);
    }
    // A flag given on the command line overrides the same key from the config file.
    for (CLI::Option* opt : app.get_options()) {
        if (!opt->get_positional() && opt->get_expected_max() <= 1) {
            opt->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
        }
    }
    try {
        if (!config.empty()) {
            args = config_args(app, config, common);
        }
        for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
        std::reverse(args.begin(), args.end());  // CLI11 takes a reversed vector
        app.parse(args);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return rc == 0 ? kExitOk : kExitUsage;
    } catch (const UsageError& e) {
        std::cerr << app.get_name() << ": " << e.what() << "\n";
        return kExitUsage;
    }
    if (!common.print_config) return -1;
    // The parameters, checked, as JSON of their types; not the files, the format of '-', the
    // report or the verbosity (a config printed for one run serves another).
    try {
        // Alone it prints the defaults; with parameters (flags, a config), it checks them
        // first, as a run would.
        bool given = !config.empty();
        for (const CLI::Option* opt : app.get_options()) {
            const std::string key = option_key(opt);
            if (opt->count() > 0 && key != "print_config" && key != "quiet" && key != "verbose")
                given = true;
        }
        if (given) check_params(common);
        nlohmann::json j = nlohmann::json::object();
        if (common.effective_config) {
            j = common.effective_config();
        } else {
            for (const CLI::Option* opt : app.get_options()) {
                const std::string key = option_key(opt);
                static const char* skip[] = {"help",         "version", "config",
                                             "print_config", "output",  "format",
                                             "report",       "quiet",   "verbose"};
                if (opt->get_positional() || key.empty() ||
                    std::find_if(std::begin(skip), std::end(skip),
                                 [&](const char* k) { return key == k; }) != std::end(skip)) {
                    continue;
                }
                if (opt->get_expected_max() == 0) {
                    j[key] = opt->as<bool>();
                } else if (!opt->results().empty()) {
                    j[key] = typed(opt, opt->results());
                } else if (!opt->get_default_str().empty()) {
                    j[key] = typed(opt, {opt->get_default_str()});
                } else {
                    j[key] = typed(opt, {});
                }
            }
            for (auto it = common.json_only.begin(); it != common.json_only.end(); ++it) {
                j[it.key()] = it.value();
            }
        }
        std::cout << j.dump(2) << "\n";
    } catch (const std::exception& e) {
        std::cerr << app.get_name() << ": " << e.what() << "\n";
        return kExitUsage;
    }
    return kExitOk;
}

int run_tool(const std::string& tool,
             const std::function<int()>& body,
             const CommonOptions* common) {
    auto fail = [&](int code, const std::string& message) {
        std::cerr << tool << ": " << message << "\n";
        if (common && !common->report.empty() && !common->report_written) {
            try {
                write_json({{"tool", tool},
                            {"version", version()},
                            {"error", message},
                            {"exit_code", code}},
                           common->report);
            } catch (const std::exception& e) {
                std::cerr << tool << ": the report could not be written either: " << e.what()
                          << "\n";
            }
        }
        return code;
    };
    try {
        return body();
    } catch (const UsageError& e) {
        return fail(kExitUsage, e.what());
    } catch (const InvariantViolation& e) {
        return fail(kExitInternal, e.what());
    } catch (const AlgorithmFailure& e) {
        return fail(kExitAlgorithm, e.what());
    } catch (const Error& e) {
        return fail(kExitInput, e.what());
    } catch (const std::bad_alloc&) {
        return fail(kExitInternal, "out of memory");
    } catch (const std::exception& e) {
        return fail(kExitInternal, std::string("internal error: ") + e.what());
    }
}

void log(const CommonOptions& common, const std::string& message) {
    if (!common.quiet) {
        std::cerr << message << "\n";
    }
}

void log_detail(const CommonOptions& common, const std::string& message) {
    if (common.verbose > 0 && !common.quiet) std::cerr << message << "\n";
}

void warn(const CommonOptions&, const std::string& message) { std::cerr << message << "\n"; }

void write_text(const std::string& text, const std::string& path) {
    if (path == "-") {
        std::cout << text;
        std::cout.flush();
        return;
    }
    write_file_atomically(path, [&](std::ostream& out) { out << text; });
}

void write_json(const nlohmann::json& j, const std::string& path) {
    write_text(j.dump(2) + "\n", path);
}

std::string version() { return "geomesh 0.1.0"; }

}  // namespace geomesh::tools
