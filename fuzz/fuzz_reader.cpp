// Fuzz targets of every reader (issue 20). One source: built with -DGM_FUZZ_TARGET="inp" (etc.)
// and -fsanitize=fuzzer it is a libFuzzer target (`make fuzz`); built without, it is
// `fuzz_replay TARGET FILE|DIR...`, which runs kept inputs through the same code in the normal
// build (`make test` replays every input that ever failed, tests/fuzz/<target>/).
//
// An input may be refused (IoError or InvalidInput: the clear error a tool turns into exit 3);
// anything else escaping a reader is a bug: a crash, a sanitizer report, std::bad_alloc (a
// header believed before the file was checked), InvariantViolation, std::out_of_range, ...

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "geomesh/core/error.h"
#include "geomesh/intersect.h"
#include "geomesh/io/cube.h"
#include "geomesh/io/io.h"
#include "geomesh/triangulate.h"

namespace {

namespace fs = std::filesystem;

// A scratch folder of this process for the readers that take a path.
const fs::path& scratch() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("gm-fuzz-" + std::to_string(::getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

fs::path write_file(const std::string& name, const std::uint8_t* data, std::size_t size) {
    const fs::path p = scratch() / name;
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return p;
}

// A fixed companion file for the cube headers (the values they point at): 4 KiB of floats.
void write_companion(const std::string& name) {
    const fs::path p = scratch() / name;
    if (fs::exists(p)) return;
    std::vector<float> v(1024);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 1500.0f + static_cast<float>(i % 37) * 50.0f;
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
}

void stream_reader(geomesh::Format format, const std::uint8_t* data, std::size_t size) {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    const geomesh::Model m = geomesh::read_model(in, format, "fuzz");
    (void)m.face_count();
}

void cube(const std::string& file, const std::uint8_t* data, std::size_t size) {
    write_companion("values.raw");
    write_companion("values@@");
    const fs::path p = write_file(file, data, size);
    const geomesh::CubeHeader h = geomesh::read_cube_header(p.string());
    if (h.cells() <= (1u << 20)) {
        for (const geomesh::CubeProperty& prop : h.properties) {
            geomesh::read_cube_values(h, prop.name, nullptr, std::uint64_t(64) << 20);
        }
    }
}

using Target = void (*)(const std::uint8_t*, std::size_t);

const std::map<std::string, Target>& targets() {
    static const std::map<std::string, Target> t = {
        {"inp",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::inp, d, n); }},
        {"obj",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::obj, d, n); }},
        {"off",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::off, d, n); }},
        {"stl",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::stl, d, n); }},
        {"ply",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::ply, d, n); }},
        {"ts",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::ts, d, n); }},
        {"ml",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::ml, d, n); }},
        {"gri",
         [](const std::uint8_t* d, std::size_t n) { stream_reader(geomesh::Format::gri, d, n); }},
        {"polygon",
         [](const std::uint8_t* d, std::size_t n) {
             geomesh::read_polygon(write_file("polygon.pol", d, n).string());
         }},
        {"picks_csv",
         [](const std::uint8_t* d, std::size_t n) {
             geomesh::read_picks(write_file("picks.csv", d, n).string());
         }},
        {"picks_vs",
         [](const std::uint8_t* d, std::size_t n) {
             geomesh::read_picks(write_file("picks.vs", d, n).string());
         }},
        {"picks_irap",
         [](const std::uint8_t* d, std::size_t n) {
             geomesh::read_picks(write_file("picks.poi", d, n).string());
         }},
        {"voxet", [](const std::uint8_t* d, std::size_t n) { cube("cube.vo", d, n); }},
        {"cube_json", [](const std::uint8_t* d, std::size_t n) { cube("cube.json", d, n); }},
        {"segy", [](const std::uint8_t* d, std::size_t n) { cube("cube.sgy", d, n); }},
    };
    return t;
}

int run(const std::string& target, const std::uint8_t* data, std::size_t size) {
    const auto it = targets().find(target);
    if (it == targets().end()) {
        std::fprintf(stderr, "fuzz: unknown target '%s'\n", target.c_str());
        std::abort();
    }
    try {
        it->second(data, size);
    } catch (const geomesh::IoError&) {
    } catch (const geomesh::InvalidInput&) {
    }
    return 0;
}

}  // namespace

#ifdef GM_FUZZ_TARGET
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return run(GM_FUZZ_TARGET, data, size);
}
#else
// fuzz_replay TARGET FILE|DIR...: every file through the target; exit 1 on the first that throws
// what a reader must not (the message names the file).
int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: fuzz_replay TARGET FILE|DIR...\n");
        return 2;
    }
    const std::string target = argv[1];
    std::size_t n = 0;
    for (int i = 2; i < argc; ++i) {
        std::vector<fs::path> files;
        if (fs::is_directory(argv[i])) {
            for (const auto& e : fs::directory_iterator(argv[i])) {
                if (e.is_regular_file()) files.push_back(e.path());
            }
            std::sort(files.begin(), files.end());
        } else {
            files.emplace_back(argv[i]);
        }
        for (const fs::path& f : files) {
            std::ifstream in(f, std::ios::binary);
            const std::string bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
            try {
                run(target, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
            } catch (const std::exception& e) {
                std::fprintf(stderr, "fuzz_replay %s: %s: %s\n", target.c_str(), f.c_str(),
                             e.what());
                return 1;
            }
            ++n;
        }
    }
    std::error_code ec;
    fs::remove_all(scratch(), ec);
    std::printf("fuzz_replay %s: %zu inputs, none failed\n", target.c_str(), n);
    return 0;
}
#endif
