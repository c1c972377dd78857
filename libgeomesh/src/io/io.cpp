#include "geomesh/io/io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "geomesh/core/error.h"

namespace geomesh {

namespace {
struct FormatName {
    Format format;
    const char* name;
};
constexpr FormatName kFormats[] = {{Format::inp, "inp"}, {Format::obj, "obj"}, {Format::off, "off"},
                                   {Format::stl, "stl"}, {Format::ply, "ply"}, {Format::ts, "ts"},
                                   {Format::ml, "ml"},   {Format::vtu, "vtu"}, {Format::msh, "msh"}};
}  // namespace

std::string_view to_string(Format format) {
    for (const auto& f : kFormats) {
        if (f.format == format) {
            return f.name;
        }
    }
    return "?";
}

Format parse_format(std::string_view name) {
    std::string n(name);
    for (char& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (n == "abaqus") n = "inp";
    if (n == "gocad" || n == "tsurf") n = "ts";
    for (const auto& f : kFormats) {
        if (n == f.name) {
            return f.format;
        }
    }
    throw InvalidInput("unknown format '" + std::string(name) +
                       "' (known: inp, obj, off, stl, ply, ts, ml, vtu, msh)");
}

Format format_from_path(std::string_view path) {
    const std::string ext = std::filesystem::path(std::string(path)).extension().string();
    if (ext.size() < 2) {
        throw InvalidInput("cannot tell the format of '" + std::string(path) +
                           "' from its name: give --format");
    }
    try {
        return parse_format(ext.substr(1));
    } catch (const InvalidInput&) {
        throw InvalidInput("unknown file extension '" + ext + "' of '" + std::string(path) +
                           "' (known: .inp .obj .off .stl .ply .ts .ml .vtu .msh)");
    }
}

bool can_read(Format f) { return f != Format::vtu && f != Format::msh; }
bool can_write(Format) { return true; }

Model read_model(std::istream& in, Format format, const std::string& source,
                 const ReadOptions& options, ReadReport* report) {
    RawModel raw;
    switch (format) {
        case Format::inp: raw = parse_inp(in, source); break;
        case Format::obj: raw = parse_obj(in, source); break;
        case Format::off: raw = parse_off(in, source); break;
        case Format::stl: raw = parse_stl(in, source); break;
        case Format::ply: raw = parse_ply(in, source); break;
        case Format::ts:
        case Format::ml: raw = parse_gocad(in, source); break;
        case Format::vtu:
        case Format::msh:
            throw InvalidInput("geomesh writes ." + std::string(to_string(format)) +
                               " but does not read it; use .inp, .obj or .ts");
    }
    if (raw.meta.name.empty()) {
        raw.meta.name = std::filesystem::path(source).stem().string();
    }
    ReadReport rep;
    rep.format = format;
    Model model = assemble(std::move(raw), options.assemble, &rep.repairs);
    if (report) {
        *report = std::move(rep);
    }
    return model;
}

Model read_model(const std::string& path, const ReadOptions& options, ReadReport* report) {
    if (path == "-") {
        if (!options.format) {
            throw InvalidInput("reading stdin needs --format");
        }
        return read_model(std::cin, *options.format, "<stdin>", options, report);
    }
    const Format format = options.format ? *options.format : format_from_path(path);
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
        throw IoError("cannot read '" + path + "': is a directory");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw IoError("cannot open '" + path + "': " + std::strerror(errno));
    }
    return read_model(in, format, path, options, report);
}

void write_model(const Model& model, std::ostream& out, Format format, const WriteOptions& options) {
    switch (format) {
        case Format::inp: write_inp(model, out); break;
        case Format::obj: write_obj(model, out); break;
        case Format::off: write_off(model, out); break;
        case Format::stl: write_stl(model, out, options.binary); break;
        case Format::ply: write_ply(model, out, options.binary); break;
        case Format::ts: write_ts(model, out); break;
        case Format::ml: write_ml(model, out); break;
        case Format::vtu: write_vtu(model, out); break;
        case Format::msh: write_msh(model, out); break;
    }
}

void write_model(const Model& model, const std::string& path, const WriteOptions& options) {
    if (path == "-") {
        if (!options.format) {
            throw InvalidInput("writing stdout needs --format");
        }
        write_model(model, std::cout, *options.format, options);
        std::cout.flush();
        if (!std::cout) {
            throw IoError("cannot write to stdout");
        }
        return;
    }
    const Format format = options.format ? *options.format : format_from_path(path);
    // Write next to the target, then rename: no partial output is ever visible.
    const std::filesystem::path target(path);
    std::string tmpl = (target.has_parent_path() ? target.parent_path().string() + "/" : std::string()) +
                       "." + target.filename().string() + ".tmp.XXXXXX";
    std::vector<char> name(tmpl.begin(), tmpl.end());
    name.push_back('\0');
    const int fd = ::mkstemp(name.data());
    if (fd < 0) {
        throw IoError("cannot write '" + path + "': " + std::strerror(errno));
    }
    ::close(fd);
    const std::string tmp(name.data());
    try {
        {
            std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
            if (!out) {
                throw IoError("cannot write '" + path + "': " + std::strerror(errno));
            }
            write_model(model, out, format, options);
            out.flush();
            if (!out) {
                throw IoError("cannot write '" + path + "': write failed (disk full?)");
            }
        }
        ::chmod(tmp.c_str(), 0644);
        if (std::rename(tmp.c_str(), path.c_str()) != 0) {
            throw IoError("cannot write '" + path + "': " + std::strerror(errno));
        }
    } catch (...) {
        std::remove(tmp.c_str());
        throw;
    }
}

}  // namespace geomesh
