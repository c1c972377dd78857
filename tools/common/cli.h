#pragma once
// The common interface of the gm-* tools: CLI11 options that can also come from a JSON config
// (`--config FILE.json`, keys = long option names with '_' or '-'), `--print-config`,
// `--report FILE.json`, `-q`/`-v`, and the mapping of exceptions to exit codes.

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>

#include "exit_codes.h"

namespace geomesh::tools {

/// Thrown for bad parameters (exit code 2).
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct CommonOptions {
    std::vector<std::string> json_only_keys;              ///< structured config keys with no flag
    nlohmann::json json_only = nlohmann::json::object();  ///< their values from --config
    /// When set, --print-config prints this (the tool's typed parameters) instead of the raw
    /// option strings.
    std::function<nlohmann::json()> effective_config;
    /// When set, applied to the config file's object first: structured spellings of keys (a
    /// list, an object) made into the strings their flags take.
    std::function<void(nlohmann::json&)> normalize_config;
    std::string config;
    std::string report;
    bool print_config = false;
    bool quiet = false;
    int verbose = 0;
};

/// Adds --config, --report, --print-config, -q, -v to `app`.
void add_common_options(CLI::App& app, CommonOptions& common);

/// Parses argv with the config file's keys applied first (defaults < config < flags).
/// \returns -1 to go on, or an exit code (after --help, a usage error, or --print-config).
int parse(CLI::App& app, CommonOptions& common, int argc, char** argv);

/// Adds one flag per field of a Params table (`--kebab-case-key`), bound to `p`.
template <class P, class Table>
void add_param_flags(CLI::App& app, P& p, const Table& table) {
    for (const auto& f : table) {
        std::string flag = f.key;
        for (char& c : flag) {
            if (c == '_') c = '-';
        }
        // Booleans take a value too (--check-intersections false), so a default of true can
        // be turned off.
        std::visit(
            [&](auto m) { app.add_option("--" + flag, p.*m, f.help)->capture_default_str(); },
            f.member);
    }
}

/// Runs `body`, mapping exceptions to exit codes and messages on stderr prefixed by the tool.
int run_tool(const std::string& tool, const std::function<int()>& body);

/// Logs to stderr unless quiet.
void log(const CommonOptions& common, const std::string& message);

/// Writes `j` (pretty, deterministic) to `path` atomically; "-" = stdout.
void write_json(const nlohmann::json& j, const std::string& path);

/// Writes text to `path` atomically.
void write_text(const std::string& text, const std::string& path);

/// The version string of the tools.
std::string version();

}  // namespace geomesh::tools
