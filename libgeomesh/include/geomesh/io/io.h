#pragma once
/// \file io.h
/// Reading and writing models in the formats geologists bring: Abaqus .inp (the exchange format
/// between tools), .obj, .off, .stl (ASCII and binary), .ply, GOCAD TSurf .ts and Model3d .ml,
/// VTK .vtu (write), Gmsh .msh 4.1 (write) and Exodus II .exo (write; io/exodus.h). `-` is
/// stdin/stdout; the format then has to be given. Readers fill a RawModel and share assemble() for
/// welding and repair.

#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geomesh/core/assemble.h"
#include "geomesh/core/model.h"

namespace geomesh {

/// `msh` is Gmsh 4.1 (the `.msh` extension); `msh22`, Gmsh 2.2, is asked for by name only.
enum class Format { inp, obj, off, stl, ply, ts, ml, gri, vtu, msh, msh22, exo };

std::string_view to_string(Format format);
/// Parses "inp", "obj", ...; \throws InvalidInput for an unknown name.
Format parse_format(std::string_view name);
/// Format from the file extension; \throws InvalidInput when unknown or absent.
Format format_from_path(std::string_view path);
bool can_read(Format format);
bool can_write(Format format);

struct ReadOptions {
    std::optional<Format> format;  ///< required when reading stdin
    AssembleOptions assemble;
};

struct ReadReport {
    Format format = Format::inp;
    AssembleReport repairs;
};

/// Reads a model from `path` ("-" = stdin). \throws IoError (unreadable, malformed: names the
/// file and line) or InvalidInput (bad geometry under `strict`).
Model read_model(const std::string& path,
                 const ReadOptions& options = {},
                 ReadReport* report = nullptr);
/// Reads several files into one model: their surfaces are welded and linked together where
/// they share points exactly (e.g. faults that abut), then repaired once. A single "-" may be
/// among them.
Model read_models(const std::vector<std::string>& paths,
                  const ReadOptions& options = {},
                  ReadReport* report = nullptr);
/// Parses one file ("-" = stdin) without assembling it.
RawModel parse_file(const std::string& path, const std::optional<Format>& format);
/// Appends `b` to `a` (indices, patches and regions offset).
void append_raw(RawModel& a, RawModel b);
/// Reads from a stream; `source` names it in messages.
Model read_model(std::istream& in,
                 Format format,
                 const std::string& source,
                 const ReadOptions& options = {},
                 ReadReport* report = nullptr);

struct WriteOptions {
    std::optional<Format> format;  ///< required when writing stdout
    bool binary = false;           ///< binary STL / PLY
};

/// Writes `model` to `path` ("-" = stdout). A file is written to a temporary name next to it
/// and renamed only after success, so no partial output is ever left. \throws IoError.
void write_model(const Model& model, const std::string& path, const WriteOptions& options = {});
/// Writes a file through `write` into a temporary file next to `path`, renamed over `path` only
/// when everything succeeded, so that no partial file is ever visible (Make never sees a broken
/// target). \throws IoError; whatever `write` throws leaves no file behind.
void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& write);
/// The same for writers that open the file by name themselves (netCDF for Exodus): `write` is
/// given the temporary file's path, created empty next to `path`.
void write_path_atomically(const std::string& path,
                           const std::function<void(const std::string&)>& write);

/// Writes to a stream.
void write_model(const Model& model,
                 std::ostream& out,
                 Format format,
                 const WriteOptions& options = {});

// Per-format parsers and writers (io/src/<format>.cpp). Parsers throw IoError naming
// `source` and the line.
RawModel parse_inp(std::istream& in, const std::string& source);
RawModel parse_obj(std::istream& in, const std::string& source);
RawModel parse_off(std::istream& in, const std::string& source);
RawModel parse_stl(std::istream& in, const std::string& source);
RawModel parse_ply(std::istream& in, const std::string& source);
RawModel parse_gocad(std::istream& in, const std::string& source);  ///< .ts and .ml
RawModel parse_irap(std::istream& in, const std::string& source);   ///< Irap binary .gri

void write_inp(const Model& model, std::ostream& out);
void write_obj(const Model& model, std::ostream& out);
void write_off(const Model& model, std::ostream& out);
void write_stl(const Model& model, std::ostream& out, bool binary);
void write_ply(const Model& model, std::ostream& out, bool binary);
void write_ts(const Model& model, std::ostream& out);
void write_ml(const Model& model, std::ostream& out);
void write_vtu(const Model& model, std::ostream& out);
void write_msh(const Model& model, std::ostream& out);
void write_msh22(const Model& model, std::ostream& out);

}  // namespace geomesh
