#include "analysis/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "analysis/data_error.hpp"

namespace granary::analysis {

namespace {

constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf"};
constexpr double kMarginLeft = 70, kMarginTop = 40, kNoteHeight = 16, kMarginBottom = 55;
constexpr double kFontPx = 12, kTitleFontPx = 15;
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

Axis make_axis(const std::optional<AxisRange>& fixed, double data_low, double data_high, const char* name,
               const std::vector<TickLabel>& labelled = {}) {
    if (!labelled.empty()) {   // categories: the range holds every tick with half a step to spare
        std::vector<double> at;
        for (const TickLabel& t : labelled) at.push_back(t.at);
        const auto [lo, hi] = std::minmax_element(at.begin(), at.end());
        const double low = fixed ? fixed->min : *lo - 0.5, high = fixed ? fixed->max : *hi + 0.5;
        if (!std::isfinite(low) || !std::isfinite(high) || !(low < high))
            throw DataError("x_ticks", "need finite tick positions");
        return {low, high, at};
    }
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

double top_margin(const Plot& plot) { return kMarginTop + (plot.note.empty() ? 0.0 : kNoteHeight); }

void validate(const Plot& plot) {
    if (plot.legend_width < 0) throw DataError("legend_width", "must not be negative");
    if (plot.width < kMarginLeft + plot.legend_width + 50 || plot.height < top_margin(plot) + kMarginBottom + 50)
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
    return {make_axis(plot.x_range, x_low, x_high, "x_range", plot.x_ticks),
            make_axis(plot.y_range, y_low, y_high, "y_range"), kMarginLeft, top_margin(plot),
            plot.width - kMarginLeft - plot.legend_width, plot.height - top_margin(plot) - kMarginBottom};
}

std::string line(double x1, double y1, double x2, double y2, const std::string& attributes) {
    return "<line x1=\"" + px(x1) + "\" y1=\"" + px(y1) + "\" x2=\"" + px(x2) + "\" y2=\"" + px(y2) + "\" " +
           attributes + "/>\n";
}

// A label's "_{...}" and "^{...}" as tspans shifted off the baseline and back.
std::string rich_text(std::string_view label, double font_px) {
    std::string out;
    double shift = 0.0;   // px below the baseline of the text so far
    for (std::size_t i = 0; i < label.size();) {
        const bool marked = (label[i] == '_' || label[i] == '^') && i + 1 < label.size() && label[i + 1] == '{' &&
                            label.find('}', i + 2) != std::string_view::npos;
        if (!marked) {
            const std::size_t next = std::min(label.find_first_of("_^", i + 1), label.size());
            const std::string_view run = label.substr(i, next - i);
            if (shift != 0.0) {   // back to the baseline; leading spaces between the tspans, where librsvg keeps them
                const std::size_t spaces = std::min(run.find_first_not_of(' '), run.size());
                out += std::string(spaces, ' ') + "<tspan dy=\"" + px(-shift) + "\">" + escape_xml(run.substr(spaces)) +
                       "</tspan>";
            } else {
                out += escape_xml(run);
            }
            shift = 0.0;
            i = next;
            continue;
        }
        const std::size_t close = label.find('}', i + 2);
        const double to = label[i] == '_' ? 0.3 * font_px : -0.4 * font_px;
        out += "<tspan dy=\"" + px(to - shift) + "\" font-size=\"" + px(0.75 * font_px) + "\">" +
               escape_xml(label.substr(i + 2, close - i - 2)) + "</tspan>";
        shift = to;
        i = close + 1;
    }
    return out;
}

std::string text(double x, double y, const std::string& content, const std::string& attributes,
                 double font_px = kFontPx) {
    return "<text x=\"" + px(x) + "\" y=\"" + px(y) + "\" " + attributes + ">" + rich_text(content, font_px) +
           "</text>\n";
}

std::string stroke_of(const PlotSeries& s, const std::string& color) {
    std::string out = "stroke=\"" + color + "\" stroke-width=\"" + px(s.line_width) + "\"";
    if (s.dashed) out += " stroke-dasharray=\"6 4\"";
    return out;
}

std::string marker(double x, double y, const PlotSeries& s, const std::string& color) {
    const std::string paint = s.dashed ? "fill=\"white\" stroke=\"" + color + "\" stroke-width=\"1.5\""
                                       : "fill=\"" + color + "\"";
    return "<circle cx=\"" + px(x) + "\" cy=\"" + px(y) + "\" r=\"" + (s.dashed ? "3.5" : "3") + "\" " + paint +
           "/>\n";
}

bool has_segment(const PlotSeries& s) {
    for (std::size_t i = 1; i < s.x.size(); ++i)
        if (is_drawable(s, i - 1) && is_drawable(s, i)) return true;
    return false;
}

std::string color_of(const Plot& plot, std::size_t index) {
    return plot.series[index].color.empty() ? palette_color(index) : plot.series[index].color;
}

std::string draw_axes(const Plot& plot, const Canvas& c) {
    const double bottom = c.top + c.height, right = c.left + c.width;
    std::string out = "<rect x=\"" + px(c.left) + "\" y=\"" + px(c.top) + "\" width=\"" + px(c.width) +
                      "\" height=\"" + px(c.height) + "\" fill=\"none\" stroke=\"black\"/>\n";
    // Category labels that would not fit side by side are slanted.
    std::size_t longest = 0;
    for (const TickLabel& t : plot.x_ticks) longest = std::max(longest, plain_label(t.text).size());
    const bool slanted = !plot.x_ticks.empty() &&
                         0.6 * kFontPx * static_cast<double>(longest) * static_cast<double>(plot.x_ticks.size()) >
                             0.9 * c.width;
    for (std::size_t i = 0; i < c.x.ticks.size(); ++i) {
        const double at = c.to_px_x(c.x.ticks[i]);
        out += line(at, c.top, at, bottom, "stroke=\"#e0e0e0\"");
        out += line(at, bottom, at, bottom + 5, "stroke=\"black\"");
        if (plot.x_ticks.empty())
            out += text(at, bottom + 18, format("%g", c.x.ticks[i]), "text-anchor=\"middle\"");
        else if (!slanted)
            out += text(at, bottom + 18, plot.x_ticks[i].text, "text-anchor=\"middle\"");
        else
            out += text(at, bottom + 14, plot.x_ticks[i].text,
                        "text-anchor=\"end\" transform=\"rotate(-25 " + px(at) + " " + px(bottom + 14) + ")\"");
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
    out += text(plot.width / 2.0, 24, plot.title, "text-anchor=\"middle\" font-size=\"15\"", kTitleFontPx);
    if (!plot.note.empty()) out += text(plot.width / 2.0, 24 + kNoteHeight, plot.note, "text-anchor=\"middle\" fill=\"#444\"");
    return out;
}

// One polyline per run of drawable points, so a non-finite point breaks the line. A run of one
// point gets a marker when the series draws none of its own.
std::string draw_line(const PlotSeries& s, const Canvas& c, const std::string& color) {
    std::string out, points;
    std::size_t run = 0, last = 0;
    const auto flush = [&] {
        if (run >= 2)
            out += "<polyline fill=\"none\" " + stroke_of(s, color) + " points=\"" + points + "\"/>\n";
        else if (run == 1 && s.style == SeriesStyle::Line)
            out += marker(c.to_px_x(s.x[last]), c.to_px_y(s.y[last]), s, color);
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
        last = i;
    }
    flush();
    return out;
}

std::string draw_series(const PlotSeries& s, const Canvas& c, const std::string& color) {
    std::string out = "<g>\n<title>" + escape_xml(plain_label(s.name)) + "</title>\n";
    for (std::size_t i = 0; i < s.x.size(); ++i)
        if (is_drawable(s, i) && error_at(s, i) > 0.0)
            out += line(c.to_px_x(s.x[i]), c.to_px_y(s.y[i] - error_at(s, i)), c.to_px_x(s.x[i]),
                        c.to_px_y(s.y[i] + error_at(s, i)), "stroke=\"" + color + "\"");
    if (s.style != SeriesStyle::Markers) out += draw_line(s, c, color);
    if (s.style != SeriesStyle::Line)
        for (std::size_t i = 0; i < s.x.size(); ++i)
            if (is_drawable(s, i)) out += marker(c.to_px_x(s.x[i]), c.to_px_y(s.y[i]), s, color);
    return out + "</g>\n";
}

std::string draw_legend(const Plot& plot, const Canvas& c) {
    std::string out;
    const double x = c.left + c.width + 15;
    for (std::size_t i = 0; i < plot.series.size(); ++i) {
        const PlotSeries& s = plot.series[i];
        const std::string color = color_of(plot, i);
        const double y = c.top + 10 + 18.0 * static_cast<double>(i);
        const bool as_line = s.style != SeriesStyle::Markers && (has_segment(s) || s.x.empty());
        if (as_line) out += line(x, y, x + 20, y, stroke_of(s, color));
        if (!as_line) out += marker(x + 10, y, s, color);   // markers only, or single points
        out += text(x + 26, y + 4, s.name, "");
    }
    return out;
}

}  // namespace

std::string palette_color(std::size_t index) { return kPalette[index % std::size(kPalette)]; }

std::string plain_label(std::string_view label) {
    std::string out;
    for (std::size_t i = 0; i < label.size(); ++i) {
        const bool marked = (label[i] == '_' || label[i] == '^') && i + 1 < label.size() && label[i + 1] == '{' &&
                            label.find('}', i + 2) != std::string_view::npos;
        if (!marked) {
            out += label[i];
            continue;
        }
        const std::size_t close = label.find('}', i + 2);
        if (label[i] == '^') out += '^';
        out += label.substr(i + 2, close - i - 2);
        i = close;
    }
    return out;
}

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
    for (std::size_t i = 0; i < plot.series.size(); ++i) svg += draw_series(plot.series[i], c, color_of(plot, i));
    svg += "</g>\n";
    svg += draw_legend(plot, c);
    return svg + "</svg>\n";
}

}  // namespace granary::analysis
