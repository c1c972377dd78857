#pragma once
// Text for gm-view's legends and captions: FreeType rendering of a TrueType font (DejaVu Sans by
// default) into an RGB image, with the text's width for layout. Without a font, nothing is drawn
// and ok() is false (the caller says so).

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "geomesh/view.h"

namespace geomesh::view {

class Font {
public:
    /// Opens `path` (empty: the default font) at `pixels` height.
    Font(const std::string& path, int pixels);
    ~Font();
    Font(const Font&) = delete;
    Font& operator=(const Font&) = delete;

    bool ok() const { return face_ != nullptr; }
    int pixels() const { return pixels_; }
    /// Width in pixels of `text` (UTF-8).
    int width(const std::string& text) const;
    /// Draws `text` with its baseline at y, starting at x, blended over the image.
    void draw(Image& image,
              int x,
              int y,
              const std::string& text,
              const std::array<std::uint8_t, 3>& rgb) const;
    /// The path actually opened (empty when none).
    const std::string& path() const { return path_; }

private:
    void* library_ = nullptr;  // FT_Library
    void* face_ = nullptr;     // FT_Face
    int pixels_ = 0;
    std::string path_;
};

/// The default font: DejaVu Sans where Debian's fonts-dejavu-core puts it; empty when absent.
std::string default_font_path();

}  // namespace geomesh::view
