#include "font.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <filesystem>
#include <vector>

namespace geomesh::view {

namespace {

// UTF-8 to code points; an invalid byte becomes U+FFFD.
std::vector<char32_t> decode(const std::string& s) {
    std::vector<char32_t> out;
    for (std::size_t i = 0; i < s.size();) {
        const auto c = static_cast<unsigned char>(s[i]);
        int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
        if (n < 0 || i + static_cast<std::size_t>(n) >= s.size()) {
            out.push_back(0xFFFD);
            ++i;
            continue;
        }
        char32_t cp = n == 0 ? c : c & (0x3F >> n);
        bool good = true;
        for (int k = 1; k <= n; ++k) {
            const auto d = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
            if ((d >> 6) != 2) good = false;
            cp = (cp << 6) | (d & 0x3F);
        }
        out.push_back(good ? cp : 0xFFFD);
        i += static_cast<std::size_t>(good ? n + 1 : 1);
    }
    return out;
}

}  // namespace

std::string default_font_path() {
    for (const char* p :
         {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf",
          "/usr/share/fonts/dejavu/DejaVuSans.ttf"}) {
        std::error_code ec;
        if (std::filesystem::is_regular_file(p, ec)) return p;
    }
    return {};
}

Font::Font(const std::string& path, int pixels) : pixels_(pixels) {
    const std::string file = path.empty() ? default_font_path() : path;
    if (file.empty()) return;
    FT_Library lib = nullptr;
    if (FT_Init_FreeType(&lib) != 0) return;
    FT_Face face = nullptr;
    if (FT_New_Face(lib, file.c_str(), 0, &face) != 0 ||
        FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(pixels)) != 0) {
        if (face) FT_Done_Face(face);
        FT_Done_FreeType(lib);
        return;
    }
    library_ = lib;
    face_ = face;
    path_ = file;
}

Font::~Font() {
    if (face_) FT_Done_Face(static_cast<FT_Face>(face_));
    if (library_) FT_Done_FreeType(static_cast<FT_Library>(library_));
}

int Font::width(const std::string& text) const {
    if (!face_) return static_cast<int>(text.size()) * pixels_ / 2;
    auto face = static_cast<FT_Face>(face_);
    long w = 0;
    for (char32_t cp : decode(text)) {
        if (FT_Load_Char(face, cp, FT_LOAD_DEFAULT) == 0) w += face->glyph->advance.x;
    }
    return static_cast<int>(w >> 6);
}

void Font::draw(Image& image,
                int x,
                int y,
                const std::string& text,
                const std::array<std::uint8_t, 3>& rgb) const {
    if (!face_) return;
    auto face = static_cast<FT_Face>(face_);
    long pen = static_cast<long>(x) << 6;
    for (char32_t cp : decode(text)) {
        if (FT_Load_Char(face, cp, FT_LOAD_RENDER) != 0) continue;
        const FT_GlyphSlot g = face->glyph;
        const FT_Bitmap& b = g->bitmap;
        const int x0 = static_cast<int>(pen >> 6) + g->bitmap_left;
        const int y0 = y - g->bitmap_top;
        for (unsigned r = 0; r < b.rows; ++r) {
            const int py = y0 + static_cast<int>(r);
            if (py < 0 || py >= image.height) continue;
            for (unsigned c = 0; c < b.width; ++c) {
                const int px = x0 + static_cast<int>(c);
                if (px < 0 || px >= image.width) continue;
                const int a = b.buffer[static_cast<std::ptrdiff_t>(r) * b.pitch + c];
                if (a == 0) continue;
                std::uint8_t* p = &image.rgb[(static_cast<std::size_t>(py) *
                                                  static_cast<std::size_t>(image.width) +
                                              static_cast<std::size_t>(px)) *
                                             3];
                for (int k = 0; k < 3; ++k) {
                    p[k] = static_cast<std::uint8_t>(
                        (rgb[static_cast<std::size_t>(k)] * a + p[k] * (255 - a) + 127) / 255);
                }
            }
        }
        pen += g->advance.x;
    }
}

}  // namespace geomesh::view
