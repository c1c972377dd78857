// PNG output of gm-view's images through libpng: encoded into memory (libpng's errors come back
// through setjmp, never as exceptions through C frames), then written atomically.

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <iostream>
#include <ostream>
#include <vector>

#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "geomesh/view.h"

namespace geomesh {

namespace {

struct Sink {
    std::vector<unsigned char>* bytes;
    char message[256];
};

void write_to_buffer(png_structp png, png_bytep data, png_size_t size) {
    auto* sink = static_cast<Sink*>(png_get_io_ptr(png));
    sink->bytes->insert(sink->bytes->end(), data, data + size);
}

void flush_buffer(png_structp) {}

void on_error(png_structp png, png_const_charp message) {
    auto* sink = static_cast<Sink*>(png_get_error_ptr(png));
    std::snprintf(sink->message, sizeof sink->message, "%s", message);
    png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}

// Returns false (and the message in sink) on a libpng error. No C++ object with a destructor
// lives between setjmp and the calls that may longjmp.
bool encode(const Image& image, Sink& sink) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, on_error, on_warning);
    if (!png) return false;
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_set_write_fn(png, &sink, write_to_buffer, flush_buffer);
    png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
                 static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // Pictures are mostly flat colour: the "sub" and "up" filters with a fast zlib level
    // compress them about as well as the defaults in a fraction of the time.
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB | PNG_FILTER_UP);
    png_set_compression_level(png, 3);
    png_write_info(png, info);
    const std::size_t stride = static_cast<std::size_t>(image.width) * 3;
    for (int y = 0; y < image.height; ++y) {
        png_write_row(png, image.rgb.data() + static_cast<std::size_t>(y) * stride);
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

}  // namespace

void write_png(const Image& image, const std::string& path) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgb.size() !=
            static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3) {
        throw Error("write_png: the image is empty or its size does not match its pixels");
    }
    std::vector<unsigned char> bytes;
    bytes.reserve(image.rgb.size() / 8);
    Sink sink{&bytes, {}};
    if (!encode(image, sink)) throw IoError(path + ": PNG encoding failed: " + sink.message);
    if (path == "-") {
        std::cout.write(reinterpret_cast<const char*>(bytes.data()),
                        static_cast<std::streamsize>(bytes.size()));
        std::cout.flush();
        if (!std::cout) throw IoError("cannot write the PNG to stdout");
        return;
    }
    write_file_atomically(path, [&](std::ostream& out) {
        out.write(reinterpret_cast<const char*>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
    });
}

}  // namespace geomesh
