#pragma once
// Reading and writing models from the tools, with the repair report turned into JSON and
// warnings logged.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cli.h"
#include "geomesh/io/io.h"

namespace geomesh::tools {

/// Reads `path` ("-" = stdin, then `format` is required), logs warnings, and returns the model;
/// `repairs` receives the repair counts as JSON.
Model read_input(const std::vector<std::string>& paths,
                 const std::string& format,
                 bool strict,
                 const CommonOptions& common,
                 nlohmann::json* repairs = nullptr);

/// Writes `model` to `path` ("-" = stdout, then `format` is required).
void write_output(const Model& model,
                  const std::string& path,
                  const std::string& format,
                  bool binary = false);

/// Summary counts of a model (surfaces, vertices, triangles, nodes, regions, ...).
nlohmann::json model_summary(const Model& model);

/// The units of a report's figures: the model's length unit and z convention (geomesh converts
/// none), volumes and areas in that unit cubed and squared, angles in degrees.
nlohmann::json units_of(const Model& model);

}  // namespace geomesh::tools
