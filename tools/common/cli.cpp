#include "cli.h"

#include <algorithm>
#include <cstdio>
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
        if (opt->get_expected_max() == 0) {  // a flag
            if (!v.is_boolean()) {
                throw UsageError("config '" + path + "': '" + it.key() + "' must be true or false");
            }
            if (v.get<bool>()) args.push_back("--" + flag);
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

int parse(CLI::App& app, CommonOptions& common, int argc, char** argv) {
    std::vector<std::string> args;
    std::string config;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--config" && i + 1 < argc) {
            config = argv[i + 1];
        } else if (a.rfind("--config=", 0) == 0) {
            config = a.substr(9);
        }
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
    if (common.print_config && common.effective_config) {
        try {
            std::cout << common.effective_config().dump(2) << "\n";
        } catch (const std::exception& e) {
            std::cerr << app.get_name() << ": " << e.what() << "\n";
            return kExitUsage;
        }
        return kExitOk;
    }
    if (common.print_config) {
        nlohmann::json j = nlohmann::json::object();
        for (const CLI::Option* opt : app.get_options()) {
            const std::string key = option_key(opt);
            if (opt->get_positional() || key == "help" || key == "version" || key == "config" ||
                key == "print_config" || key.empty()) {
                continue;
            }
            const auto results = opt->results();
            if (opt->get_expected_max() == 0) {
                j[key] = opt->count() > 0;
            } else if (!results.empty()) {
                j[key] = results.back();
            } else {
                j[key] = opt->get_default_str();
            }
        }
        for (auto it = common.json_only.begin(); it != common.json_only.end(); ++it) {
            j[it.key()] = it.value();
        }
        std::cout << j.dump(2) << "\n";
        return kExitOk;
    }
    return -1;
}

int run_tool(const std::string& tool, const std::function<int()>& body) {
    try {
        return body();
    } catch (const UsageError& e) {
        std::cerr << tool << ": " << e.what() << "\n";
        return kExitUsage;
    } catch (const InvariantViolation& e) {
        std::cerr << tool << ": " << e.what() << "\n";
        return kExitInternal;
    } catch (const AlgorithmFailure& e) {
        std::cerr << tool << ": " << e.what() << "\n";
        return kExitAlgorithm;
    } catch (const Error& e) {
        std::cerr << tool << ": " << e.what() << "\n";
        return kExitInput;
    } catch (const std::bad_alloc&) {
        std::cerr << tool << ": out of memory\n";
        return kExitInternal;
    } catch (const std::exception& e) {
        std::cerr << tool << ": internal error: " << e.what() << "\n";
        return kExitInternal;
    }
}

void log(const CommonOptions& common, const std::string& message) {
    if (!common.quiet) {
        std::cerr << message << "\n";
    }
}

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
