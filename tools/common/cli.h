#pragma once
// The common interface of the gm-* tools: CLI11 options that can also come from a JSON config
// (`--config FILE.json`, keys = long option names with '_' or '-'), `--print-config`,
// `--report FILE.json`, `-q`/`-v`, and the mapping of exceptions to exit codes.

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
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
    /// When set, checks the parameters (throws InvalidInput or UsageError): --print-config runs
    /// it before printing, the tool before any work (check_params).
    std::function<void()> validate;
    std::string config;
    std::string report;
    bool print_config = false;
    bool report_written = false;  ///< the tool wrote its own report (a failure keeps it)
    bool quiet = false;
    int verbose = 0;
};

/// Adds --config, --report, --print-config, -q, -v to `app`.
void add_common_options(CLI::App& app, CommonOptions& common);

/// Parses argv with the config file's keys applied first (defaults < config < flags).
/// \returns -1 to go on, or an exit code (after --help, a usage error, or --print-config).
int parse(CLI::App& app, CommonOptions& common, int argc, char** argv);

/// Adds the boolean switch --NAME and its --no-NAME form, bound to `value` (whose value now is
/// the default, shown in the help).
CLI::Option* add_switch(CLI::App& app,
                        const std::string& name,
                        bool& value,
                        const std::string& help);

/// Adds one flag per field of a Params table (`--kebab-case-key`), bound to `p`.
template <class P, class Table>
void add_param_flags(CLI::App& app, P& p, const Table& table) {
    for (const auto& f : table) {
        std::string flag = f.key;
        for (char& c : flag) {
            if (c == '_') c = '-';
        }
        // Booleans are switches with a --no- form (--cleanup, --no-cleanup; --cleanup=VALUE
        // also works); the help shows the default.
        std::visit(
            [&](auto m) {
                if constexpr (std::is_same_v<std::decay_t<decltype(p.*m)>, bool>) {
                    add_switch(app, flag, p.*m, f.help);
                } else {
                    app.add_option("--" + flag, p.*m, f.help)->capture_default_str();
                }
            },
            f.member);
    }
}

/// Runs common.validate (if set), an InvalidInput becoming a UsageError (exit 2).
void check_params(const CommonOptions& common);

/// Runs `body`, mapping exceptions to exit codes and messages on stderr prefixed by the tool.
/// With `common` and its --report, a failed run still writes the report: the tool, the error
/// and the exit code (the output itself is never written).
int run_tool(const std::string& tool,
             const std::function<int()>& body,
             const CommonOptions* common = nullptr);

/// Logs progress to stderr unless quiet.
void log(const CommonOptions& common, const std::string& message);

/// Logs detail to stderr with -v only.
void log_detail(const CommonOptions& common, const std::string& message);

/// A warning, on stderr even when quiet (-q silences progress, never warnings or errors: a run
/// that exits 5 under --strict says why).
void warn(const CommonOptions& common, const std::string& message);

/// Writes `j` (pretty, deterministic) to `path` atomically; "-" = stdout.
void write_json(const nlohmann::json& j, const std::string& path);

/// Writes text to `path` atomically.
void write_text(const std::string& text, const std::string& path);

/// The version string of the tools.
std::string version();

}  // namespace geomesh::tools
