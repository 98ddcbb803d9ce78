#pragma once
// A small, dependency-free SVG plot writer for reports: line and scatter series with optional
// error bars, nice-number ticks (or labelled ticks for a categorical axis), axis labels, title
// and legend. Labels may carry sub- and superscripts: "phi_{F0}", "kg m^{-3}" (braces required).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace granary::analysis {

enum class SeriesStyle { Line, Markers, LineAndMarkers };

struct PlotSeries {
    std::string name;
    std::vector<double> x, y;
    std::vector<double> y_err;          // empty, or a half-width per point (bar from y-err to y+err)
    SeriesStyle style = SeriesStyle::Line;
    std::string color = "";             // CSS colour; empty: the palette's colour for the series' position
    bool dashed = false;                // dashed line, hollow markers (a prediction beside its simulation)
    double line_width = 1.5;            // px
};

// The palette colour render_svg gives the series at this position (so a companion series can share it).
std::string palette_color(std::size_t index);

struct TickLabel {
    double at = 0.0;
    std::string text;
};

struct AxisRange {
    double min = 0.0, max = 1.0;
};

struct Plot {
    std::string title, x_label, y_label;
    std::vector<PlotSeries> series;
    std::optional<AxisRange> x_range, y_range;   // unset: fit the data, widened to nice ticks
    std::vector<TickLabel> x_ticks;              // non-empty: these ticks instead of numbers (categories)
    std::string note;                            // one line under the title
    int width = 640, height = 420;               // px
    int legend_width = 170;                      // px right of the plot area
};

// Non-finite points are skipped (a line breaks there); a point with no drawable neighbour on a
// Line series is drawn as a marker, so a single point is never invisible. Throws DataError on
// mismatched sizes, a bad range or a plot too small for its margins.
std::string render_svg(const Plot& plot);

// Ticks at multiples of a 1-2-5 x 10^n step inside [low, high], at most about max_ticks.
std::vector<double> nice_ticks(double low, double high, int max_ticks = 6);

std::string escape_xml(std::string_view text);

// The label as plain text: "phi_{F0}" -> "phi_F0" (for tooltips and CSV headers).
std::string plain_label(std::string_view label);

}  // namespace granary::analysis
