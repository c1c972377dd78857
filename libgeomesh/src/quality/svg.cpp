// Histograms as self-contained SVG figures in the style of the paper's Figs. 7, 13 and 17: the
// share of values per bin in percent, with the band of acceptable values shaded. Numbers are
// written with std::to_chars, so the text is independent of the locale and deterministic.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <system_error>
#include <utility>

#include "geomesh/quality.h"
#include "io/format_util.h"

namespace geomesh {

namespace {

// Figure geometry [px].
constexpr double kWidth = 640.0;
constexpr double kHeight = 400.0;
constexpr double kLeft = 70.0;
constexpr double kRight = 20.0;
constexpr double kTop = 50.0;
constexpr double kBottom = 60.0;
constexpr double kPlotW = kWidth - kLeft - kRight;
constexpr double kPlotH = kHeight - kTop - kBottom;
constexpr int kXTicks = 5;

std::string fixed(double v, int precision) {
    if (!std::isfinite(v)) {
        return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    }
    if (v == 0.0) {
        v = 0.0;  // no "-0.0"
    }
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, precision);
    if (res.ec != std::errc()) {
        return "?";
    }
    return std::string(buf, res.ptr);
}

// Tick labels: four significant digits, no trailing zeros.
std::string general(double v) {
    if (!std::isfinite(v)) {
        return fixed(v, 0);
    }
    if (std::abs(v) < 1e-12) {
        return "0";
    }
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 4);
    if (res.ec != std::errc()) {
        return "?";
    }
    return std::string(buf, res.ptr);
}

std::string escape(const std::string& text) { return detail::xml_escape(text); }

// The top of the percentage axis and its tick step: the smallest "nice" step that covers the
// highest bar in at most six steps.
std::pair<double, double> percent_axis(double max_percent) {
    static constexpr double kSteps[] = {0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 25.0};
    for (const double step : kSteps) {
        const double n = std::max(1.0, std::ceil(max_percent / step - 1e-9));
        if (n <= 6.0) {
            return {n * step, step};
        }
    }
    return {100.0, 20.0};
}

std::string text(
    double x, double y, const std::string& content, const char* anchor, const char* extra = "") {
    return "<text x=\"" + fixed(x, 1) + "\" y=\"" + fixed(y, 1) + "\" text-anchor=\"" + anchor +
           "\"" + extra + ">" + escape(content) + "</text>\n";
}

}  // namespace

std::string histogram_svg(const Distribution& d,
                          const std::string& title,
                          const std::string& xlabel) {
    const std::size_t n = d.bins.size();
    const double lo = d.hist_lo;
    const double hi = d.hist_hi > d.hist_lo ? d.hist_hi : d.hist_lo + 1.0;
    auto x_of = [&](double v) { return kLeft + (v - lo) / (hi - lo) * kPlotW; };

    double max_percent = 0.0;
    for (const std::size_t b : d.bins) {
        if (d.count > 0) {
            max_percent = std::max(max_percent, 100.0 * double(b) / double(d.count));
        }
    }
    const auto axis = percent_axis(max_percent);
    const double y_max = axis.first;
    const double y_step = axis.second;
    auto y_of = [&](double percent) { return kTop + kPlotH - percent / y_max * kPlotH; };

    std::string svg;
    svg += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fixed(kWidth, 0) +
           "\" height=\"" + fixed(kHeight, 0) + "\" viewBox=\"0 0 " + fixed(kWidth, 0) + " " +
           fixed(kHeight, 0) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    svg += "<title>" + escape(title) + "</title>\n";
    svg += "<rect x=\"0\" y=\"0\" width=\"" + fixed(kWidth, 0) + "\" height=\"" +
           fixed(kHeight, 0) + "\" fill=\"white\"/>\n";

    // The band of acceptable values, clipped to the histogram range.
    const double band_lo = std::clamp(d.band_lo, lo, hi);
    const double band_hi = std::clamp(d.band_hi, lo, hi);
    if (band_hi > band_lo) {
        svg += "<rect class=\"band\" x=\"" + fixed(x_of(band_lo), 2) + "\" y=\"" + fixed(kTop, 2) +
               "\" width=\"" + fixed(x_of(band_hi) - x_of(band_lo), 2) + "\" height=\"" +
               fixed(kPlotH, 2) + "\" fill=\"#c8e6c9\"/>\n";
    }

    // Grid lines and percentage ticks.
    const int y_ticks = static_cast<int>(std::lround(y_max / y_step));
    const int y_precision = y_step < 1.0 ? 1 : 0;
    for (int i = 0; i <= y_ticks; ++i) {
        const double p = i * y_step;
        const double y = y_of(p);
        svg += "<line x1=\"" + fixed(kLeft, 2) + "\" y1=\"" + fixed(y, 2) + "\" x2=\"" +
               fixed(kLeft + kPlotW, 2) + "\" y2=\"" + fixed(y, 2) +
               "\" stroke=\"#dddddd\" stroke-width=\"1\"/>\n";
        svg += text(kLeft - 6.0, y + 4.0, fixed(p, y_precision), "end");
    }

    // Bars: the share of the values in each bin.
    if (n > 0 && d.count > 0) {
        const double bar_w = kPlotW / double(n);
        for (std::size_t i = 0; i < n; ++i) {
            if (d.bins[i] == 0) {
                continue;
            }
            const double percent = 100.0 * double(d.bins[i]) / double(d.count);
            const double y = y_of(percent);
            svg += "<rect class=\"bar\" x=\"" + fixed(kLeft + double(i) * bar_w, 2) + "\" y=\"" +
                   fixed(y, 2) + "\" width=\"" + fixed(bar_w, 2) + "\" height=\"" +
                   fixed(kTop + kPlotH - y, 2) +
                   "\" fill=\"#4a78b5\" stroke=\"white\" stroke-width=\"0.5\"/>\n";
        }
    }

    // Axes and value ticks.
    svg += "<line x1=\"" + fixed(kLeft, 2) + "\" y1=\"" + fixed(kTop + kPlotH, 2) + "\" x2=\"" +
           fixed(kLeft + kPlotW, 2) + "\" y2=\"" + fixed(kTop + kPlotH, 2) +
           "\" stroke=\"black\"/>\n";
    svg += "<line x1=\"" + fixed(kLeft, 2) + "\" y1=\"" + fixed(kTop, 2) + "\" x2=\"" +
           fixed(kLeft, 2) + "\" y2=\"" + fixed(kTop + kPlotH, 2) + "\" stroke=\"black\"/>\n";
    for (int i = 0; i <= kXTicks; ++i) {
        const double v = lo + (hi - lo) * double(i) / kXTicks;
        const double x = x_of(v);
        svg += "<line x1=\"" + fixed(x, 2) + "\" y1=\"" + fixed(kTop + kPlotH, 2) + "\" x2=\"" +
               fixed(x, 2) + "\" y2=\"" + fixed(kTop + kPlotH + 5.0, 2) + "\" stroke=\"black\"/>\n";
        svg += text(x, kTop + kPlotH + 18.0, general(v), "middle");
    }

    // Labels.
    svg += text(kWidth / 2.0, 22.0, title, "middle", " font-size=\"15\" font-weight=\"bold\"");
    svg += text(kLeft + kPlotW / 2.0, kHeight - 15.0, xlabel, "middle");
    svg += "<text x=\"18\" y=\"" + fixed(kTop + kPlotH / 2.0, 1) +
           "\" text-anchor=\"middle\" transform=\"rotate(-90 18 " + fixed(kTop + kPlotH / 2.0, 1) +
           ")\">share of values [%]</text>\n";
    const std::string band = "band [" + general(d.band_lo) + ", " + general(d.band_hi) + "]";
    svg += text(kLeft + kPlotW - 6.0, kTop + 16.0,
                "in band: " + fixed(100.0 * d.share_in_band(), 1) +
                    "% (n = " + std::to_string(d.count) + ")",
                "end");
    svg += text(kLeft + kPlotW - 6.0, kTop + 32.0, band, "end", " fill=\"#2e7d32\"");
    if (d.count > 0) {
        svg +=
            text(kLeft + kPlotW - 6.0, kTop + 48.0,
                 "min " + general(d.min) + ", mean " + general(d.mean) + ", max " + general(d.max),
                 "end");
    }
    svg += "</svg>\n";
    return svg;
}

}  // namespace geomesh
