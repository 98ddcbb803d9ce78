#include "analysis/svg_plot.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "analysis/data_error.hpp"

namespace granary::analysis {

namespace {

constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf"};
constexpr double kMarginLeft = 70, kMarginRight = 170, kMarginTop = 40, kMarginBottom = 55;
constexpr int kTargetTicks = 6;

std::string format(const char* pattern, double value) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, pattern, value);
    return buffer;
}
std::string px(double v) { return format("%.2f", v); }

double tick_step(double low, double high, int max_ticks) {
    const double raw = (high - low) / (max_ticks - 1);
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    const double fraction = raw / magnitude;
    const double nice = fraction <= 1.0 ? 1.0 : fraction <= 2.0 ? 2.0 : fraction <= 5.0 ? 5.0 : 10.0;
    return nice * magnitude;
}

std::vector<double> ticks_with_step(double low, double high, double step) {
    const double slack = 1e-9 * step;   // so round-off does not drop the end ticks
    std::vector<double> ticks;
    const double first = std::ceil((low - slack) / step);
    for (int n = 0; n < 100; ++n) {
        double tick = (first + n) * step;
        if (std::abs(tick) < slack) tick = 0.0;                       // no "-0" labels
        if (tick > high + slack || (!ticks.empty() && tick <= ticks.back())) break;  // end, or lost precision
        ticks.push_back(tick);
    }
    return ticks;
}

struct Axis {
    double min, max;
    std::vector<double> ticks;
    double fraction(double v) const { return (v - min) / (max - min); }
};

Axis make_axis(const std::optional<AxisRange>& fixed, double data_low, double data_high, const char* name) {
    if (fixed) {
        if (!std::isfinite(fixed->min) || !std::isfinite(fixed->max) || !(fixed->min < fixed->max))
            throw DataError(name, "range needs finite min < max");
        return {fixed->min, fixed->max, nice_ticks(fixed->min, fixed->max, kTargetTicks)};
    }
    if (!(data_low <= data_high)) data_low = 0.0, data_high = 1.0;   // no finite data at all
    if (data_low == data_high) {
        const double pad = data_low == 0.0 ? 1.0 : 0.5 * std::abs(data_low);
        data_low -= pad;
        data_high += pad;
    }
    const double step = tick_step(data_low, data_high, kTargetTicks);
    const double low = std::floor(data_low / step) * step, high = std::ceil(data_high / step) * step;
    return {low, high, ticks_with_step(low, high, step)};
}

void validate(const Plot& plot) {
    if (plot.width < kMarginLeft + kMarginRight + 50 || plot.height < kMarginTop + kMarginBottom + 50)
        throw DataError("width", "plot too small for its margins");
    for (std::size_t s = 0; s < plot.series.size(); ++s) {
        const PlotSeries& series = plot.series[s];
        const std::string field = "series[" + std::to_string(s) + "]";
        require_same_size(series.y.size(), series.x.size(), field + ".y");
        if (!series.y_err.empty()) require_same_size(series.y_err.size(), series.x.size(), field + ".y_err");
    }
}

double error_at(const PlotSeries& s, std::size_t i) {
    return s.y_err.empty() || !std::isfinite(s.y_err[i]) ? 0.0 : std::abs(s.y_err[i]);
}

bool is_drawable(const PlotSeries& s, std::size_t i) { return std::isfinite(s.x[i]) && std::isfinite(s.y[i]); }

struct Canvas {
    Axis x, y;
    double left, top, width, height;
    double to_px_x(double v) const { return left + x.fraction(v) * width; }
    double to_px_y(double v) const { return top + height - y.fraction(v) * height; }
};

Canvas layout(const Plot& plot) {
    constexpr double inf = std::numeric_limits<double>::infinity();
    double x_low = inf, x_high = -inf, y_low = inf, y_high = -inf;
    for (const PlotSeries& s : plot.series)
        for (std::size_t i = 0; i < s.x.size(); ++i) {
            if (!is_drawable(s, i)) continue;
            x_low = std::min(x_low, s.x[i]);
            x_high = std::max(x_high, s.x[i]);
            y_low = std::min(y_low, s.y[i] - error_at(s, i));
            y_high = std::max(y_high, s.y[i] + error_at(s, i));
        }
    return {make_axis(plot.x_range, x_low, x_high, "x_range"), make_axis(plot.y_range, y_low, y_high, "y_range"),
            kMarginLeft, kMarginTop, plot.width - kMarginLeft - kMarginRight,
            plot.height - kMarginTop - kMarginBottom};
}

std::string line(double x1, double y1, double x2, double y2, const std::string& attributes) {
    return "<line x1=\"" + px(x1) + "\" y1=\"" + px(y1) + "\" x2=\"" + px(x2) + "\" y2=\"" + px(y2) + "\" " +
           attributes + "/>\n";
}

std::string text(double x, double y, const std::string& content, const std::string& attributes) {
    return "<text x=\"" + px(x) + "\" y=\"" + px(y) + "\" " + attributes + ">" + escape_xml(content) + "</text>\n";
}

std::string draw_axes(const Plot& plot, const Canvas& c) {
    const double bottom = c.top + c.height, right = c.left + c.width;
    std::string out = "<rect x=\"" + px(c.left) + "\" y=\"" + px(c.top) + "\" width=\"" + px(c.width) +
                      "\" height=\"" + px(c.height) + "\" fill=\"none\" stroke=\"black\"/>\n";
    for (double t : c.x.ticks) {
        const double at = c.to_px_x(t);
        out += line(at, c.top, at, bottom, "stroke=\"#e0e0e0\"");
        out += line(at, bottom, at, bottom + 5, "stroke=\"black\"");
        out += text(at, bottom + 18, format("%g", t), "text-anchor=\"middle\"");
    }
    for (double t : c.y.ticks) {
        const double at = c.to_px_y(t);
        out += line(c.left, at, right, at, "stroke=\"#e0e0e0\"");
        out += line(c.left - 5, at, c.left, at, "stroke=\"black\"");
        out += text(c.left - 8, at + 4, format("%g", t), "text-anchor=\"end\"");
    }
    out += text(c.left + c.width / 2, plot.height - 12.0, plot.x_label, "text-anchor=\"middle\"");
    const double y_mid = c.top + c.height / 2;
    out += text(18, y_mid, plot.y_label,
                "text-anchor=\"middle\" transform=\"rotate(-90 18 " + px(y_mid) + ")\"");
    out += text(plot.width / 2.0, 24, plot.title, "text-anchor=\"middle\" font-size=\"15\"");
    return out;
}

// One polyline per run of drawable points, so a non-finite point breaks the line.
std::string draw_line(const PlotSeries& s, const Canvas& c, const std::string& color) {
    std::string out, points;
    std::size_t run = 0;
    const auto flush = [&] {
        if (run >= 2)
            out += "<polyline fill=\"none\" stroke=\"" + color + "\" stroke-width=\"1.5\" points=\"" + points +
                   "\"/>\n";
        points.clear();
        run = 0;
    };
    for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!is_drawable(s, i)) {
            flush();
            continue;
        }
        if (run++) points += ' ';
        points += px(c.to_px_x(s.x[i])) + ',' + px(c.to_px_y(s.y[i]));
    }
    flush();
    return out;
}

std::string draw_series(const PlotSeries& s, const Canvas& c, const std::string& color) {
    std::string out = "<g>\n<title>" + escape_xml(s.name) + "</title>\n";
    for (std::size_t i = 0; i < s.x.size(); ++i)
        if (is_drawable(s, i) && error_at(s, i) > 0.0)
            out += line(c.to_px_x(s.x[i]), c.to_px_y(s.y[i] - error_at(s, i)), c.to_px_x(s.x[i]),
                        c.to_px_y(s.y[i] + error_at(s, i)), "stroke=\"" + color + "\"");
    if (s.style != SeriesStyle::Markers) out += draw_line(s, c, color);
    if (s.style != SeriesStyle::Line)
        for (std::size_t i = 0; i < s.x.size(); ++i)
            if (is_drawable(s, i))
                out += "<circle cx=\"" + px(c.to_px_x(s.x[i])) + "\" cy=\"" + px(c.to_px_y(s.y[i])) +
                       "\" r=\"3\" fill=\"" + color + "\"/>\n";
    return out + "</g>\n";
}

std::string draw_legend(const Plot& plot, const Canvas& c) {
    std::string out;
    const double x = c.left + c.width + 15;
    for (std::size_t i = 0; i < plot.series.size(); ++i) {
        const std::string color = kPalette[i % std::size(kPalette)];
        const double y = c.top + 10 + 18.0 * static_cast<double>(i);
        if (plot.series[i].style == SeriesStyle::Markers)
            out += "<circle cx=\"" + px(x + 10) + "\" cy=\"" + px(y) + "\" r=\"3\" fill=\"" + color + "\"/>\n";
        else
            out += line(x, y, x + 20, y, "stroke=\"" + color + "\" stroke-width=\"1.5\"");
        out += text(x + 26, y + 4, plot.series[i].name, "");
    }
    return out;
}

}  // namespace

std::vector<double> nice_ticks(double low, double high, int max_ticks) {
    if (!std::isfinite(low) || !std::isfinite(high) || !(low < high)) throw DataError("low", "need finite low < high");
    if (max_ticks < 2) throw DataError("max_ticks", "must be at least 2");
    return ticks_with_step(low, high, tick_step(low, high, max_ticks));
}

std::string escape_xml(std::string_view text) {
    std::string out;
    for (char ch : text) switch (ch) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            default:
                // Control characters other than tab and newline are not allowed in XML 1.0.
                if (static_cast<unsigned char>(ch) >= 0x20 || ch == '\t' || ch == '\n') out += ch;
        }
    return out;
}

std::string render_svg(const Plot& plot) {
    validate(plot);
    const Canvas c = layout(plot);
    const std::string w = std::to_string(plot.width), h = std::to_string(plot.height);
    std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + w + "\" height=\"" + h +
                      "\" viewBox=\"0 0 " + w + " " + h + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    svg += "<defs><clipPath id=\"plot-area\"><rect x=\"" + px(c.left) + "\" y=\"" + px(c.top) + "\" width=\"" +
           px(c.width) + "\" height=\"" + px(c.height) + "\"/></clipPath></defs>\n";
    svg += draw_axes(plot, c);
    svg += "<g clip-path=\"url(#plot-area)\">\n";
    for (std::size_t i = 0; i < plot.series.size(); ++i)
        svg += draw_series(plot.series[i], c, kPalette[i % std::size(kPalette)]);
    svg += "</g>\n";
    svg += draw_legend(plot, c);
    return svg + "</svg>\n";
}

}  // namespace granary::analysis
