#pragma once
// A small, dependency-free SVG plot writer for reports: line and scatter series with optional
// error bars, nice-number ticks, axis labels, title and legend.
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
};

struct AxisRange {
    double min = 0.0, max = 1.0;
};

struct Plot {
    std::string title, x_label, y_label;
    std::vector<PlotSeries> series;
    std::optional<AxisRange> x_range, y_range;   // unset: fit the data, widened to nice ticks
    int width = 640, height = 420;               // px
};

// Non-finite points are skipped (a line breaks there). Throws DataError on mismatched sizes,
// a bad range or a plot too small for its margins.
std::string render_svg(const Plot& plot);

// Ticks at multiples of a 1-2-5 x 10^n step inside [low, high], at most about max_ticks.
std::vector<double> nice_ticks(double low, double high, int max_ticks = 6);

std::string escape_xml(std::string_view text);

}  // namespace granary::analysis
