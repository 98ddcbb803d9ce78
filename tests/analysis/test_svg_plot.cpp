#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "analysis/svg_plot.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_field;

namespace {

// Tags balance and nest, and every '&' starts one of the five XML entities.
bool is_well_formed(const std::string& xml) {
    std::vector<std::string> open;
    for (std::size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
        const std::size_t end = xml.find('>', at);
        if (end == std::string::npos) return false;
        const std::string tag = xml.substr(at + 1, end - at - 1);
        const std::string name = tag.substr(tag[0] == '/', tag.find_first_of(" />", 1) - (tag[0] == '/'));
        if (tag[0] == '/') {
            if (open.empty() || open.back() != name) return false;
            open.pop_back();
        } else if (tag.back() != '/') {
            open.push_back(name);
        }
    }
    for (std::size_t at = xml.find('&'); at != std::string::npos; at = xml.find('&', at + 1)) {
        const std::string rest = xml.substr(at, 6);
        if (rest.rfind("&amp;", 0) && rest.rfind("&lt;", 0) && rest.rfind("&gt;", 0) && rest.rfind("&quot;", 0) &&
            rest.rfind("&apos;", 0))
            return false;
    }
    return open.empty() && xml.rfind("<svg", 0) == 0;
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

Plot fines_ratio_plot() {
    Plot plot;
    plot.title = "Mixture A: DR 2.16, 10 % fines";
    plot.x_label = "M/M0";
    plot.y_label = "phi_F/phi_F0";
    plot.series.push_back({"lab", {0.1, 0.5, 0.9}, {1.6, 0.7, 1.5}, {0.1, 0.05, 0.2}, SeriesStyle::Markers});
    plot.series.push_back({"DEM", {0.1, 0.5, 0.9}, {1.2, 0.9, 1.3}, {}, SeriesStyle::Line});
    return plot;
}

}  // namespace

TEST(SvgPlot, OutputIsWellFormedAndNamesEverySeries) {
    const std::string svg = render_svg(fines_ratio_plot());
    EXPECT_TRUE(is_well_formed(svg)) << svg;
    EXPECT_NE(svg.find(">lab<"), std::string::npos);
    EXPECT_NE(svg.find(">DEM<"), std::string::npos);
    EXPECT_NE(svg.find(">M/M0<"), std::string::npos);
    EXPECT_EQ(count(svg, "<polyline"), 1u);
}

TEST(SvgPlot, EscapesXmlInLabels) {
    Plot plot = fines_ratio_plot();
    plot.title = "fines <1.7 mm> & \"coarse\"";
    plot.series[0].name = "lab's";
    const std::string svg = render_svg(plot);
    EXPECT_TRUE(is_well_formed(svg));
    EXPECT_NE(svg.find("fines &lt;1.7 mm&gt; &amp; &quot;coarse&quot;"), std::string::npos);
    EXPECT_NE(svg.find("lab&apos;s"), std::string::npos);
    EXPECT_EQ(escape_xml("a\x01" "b"), "ab");
}

TEST(SvgPlot, SkipsNonFinitePointsAndBreaksLinesThere) {
    Plot plot;
    plot.series.push_back({"gappy", {0, 1, 2, 3, 4}, {0, 1, NAN, 3, INFINITY}, {}, SeriesStyle::LineAndMarkers});
    const std::string svg = render_svg(plot);
    EXPECT_TRUE(is_well_formed(svg));
    EXPECT_EQ(count(svg, "<circle"), 3u);     // finite points 0, 1, 3
    EXPECT_EQ(count(svg, "<polyline"), 1u);   // 0-1; point 3 alone has no segment
    EXPECT_EQ(svg.find("nan"), std::string::npos);
    EXPECT_EQ(svg.find("inf"), std::string::npos);
}

TEST(SvgPlot, DrawsOneErrorBarPerPointWithError) {
    Plot plot = fines_ratio_plot();
    plot.y_range = AxisRange{0.0, 2.0};   // the bars would otherwise widen the axis and add ticks
    const std::size_t with_bars = count(render_svg(plot), "<line");
    plot.series[0].y_err.clear();
    EXPECT_EQ(with_bars - count(render_svg(plot), "<line"), 3u);
}

TEST(SvgPlot, EmptyPlotStillRenders) {
    EXPECT_TRUE(is_well_formed(render_svg(Plot{})));
}

TEST(SvgPlot, RejectsMismatchedSeriesAndBadRanges) {
    Plot plot;
    plot.series.push_back({"bad", {0, 1}, {0}, {}, SeriesStyle::Line});
    EXPECT_EQ(data_error_field([&] { render_svg(plot); }), "series[0].y");
    Plot ranged = fines_ratio_plot();
    ranged.y_range = AxisRange{1.0, 1.0};
    EXPECT_EQ(data_error_field([&] { render_svg(ranged); }), "y_range");
}

namespace {
void expect_ticks(const std::vector<double>& actual, const std::vector<double>& expected) {
    ASSERT_EQ(actual.size(), expected.size());
    for (std::size_t i = 0; i < actual.size(); ++i) EXPECT_NEAR(actual[i], expected[i], 1e-12) << i;
}
}  // namespace

TEST(NiceTicks, UseOneTwoFiveSteps) {
    expect_ticks(nice_ticks(0, 1), {0, 0.2, 0.4, 0.6, 0.8, 1.0});
    expect_ticks(nice_ticks(-3, 47), {0, 10, 20, 30, 40});
    expect_ticks(nice_ticks(0.13, 0.87), {0.2, 0.4, 0.6, 0.8});
    expect_ticks(nice_ticks(-0.5, 0.5), {-0.4, -0.2, 0, 0.2, 0.4});
    EXPECT_EQ(data_error_field([] { nice_ticks(1, 0); }), "low");
}

TEST(NiceTicks, AutoRangeIsWidenedToTicks) {
    Plot plot;
    plot.series.push_back({"s", {0.13, 0.87}, {3, 47}, {}, SeriesStyle::Line});
    const std::string svg = render_svg(plot);
    EXPECT_NE(svg.find(">1<"), std::string::npos) << svg;   // x axis widened to 0 .. 1
    EXPECT_NE(svg.find(">50<"), std::string::npos);
    EXPECT_EQ(svg.find(">-0<"), std::string::npos);
}

TEST(SvgPlot, ALonePointOfALineSeriesGetsAMarker) {
    Plot plot;
    plot.series.push_back({"one point", {0.3}, {0.12}, {}, SeriesStyle::Line});
    const std::string svg = render_svg(plot);
    EXPECT_TRUE(is_well_formed(svg)) << svg;
    EXPECT_EQ(count(svg, "<circle"), 2u);   // the point and its legend entry
    EXPECT_EQ(count(svg, "<polyline"), 0u);
}

TEST(SvgPlot, DashedSeriesShareAColourAndLabelsCarrySubAndSuperscripts) {
    Plot plot;
    plot.y_label = "φ_{F} / φ_{F0}";
    plot.x_label = "ρ [kg m^{-3}]";
    PlotSeries simulated{"DR 2.16", {0.1, 0.3}, {0.11, 0.1}, {}, SeriesStyle::LineAndMarkers};
    PlotSeries beverloo{"Beverloo, DR 2.16", {0.1, 0.3}, {0.12, 0.12}, {}, SeriesStyle::Line};
    simulated.color = beverloo.color = palette_color(3);
    beverloo.dashed = true;
    plot.series = {simulated, beverloo};
    const std::string svg = render_svg(plot);
    EXPECT_TRUE(is_well_formed(svg)) << svg;
    EXPECT_EQ(count(svg, "stroke=\"" + palette_color(3) + "\""), 4u);   // 2 lines and their 2 legend entries
    EXPECT_EQ(count(svg, "stroke-dasharray"), 2u);                            // the line and its legend entry
    EXPECT_NE(svg.find("φ<tspan dy=\"3.60\" font-size=\"9.00\">F</tspan> <tspan dy=\"-3.60\">/ φ</tspan>"),
              std::string::npos)
        << svg;
    EXPECT_NE(svg.find("m<tspan dy=\"-4.80\" font-size=\"9.00\">-3</tspan><tspan dy=\"4.80\">]</tspan>"),
              std::string::npos);
    EXPECT_EQ(plain_label("φ_{F} / φ_{F0}"), "φF / φF0");
    EXPECT_EQ(plain_label("kg m^{-3}, a_b"), "kg m^-3, a_b");
}

TEST(SvgPlot, CategoryTicksReplaceNumbers) {
    Plot plot;
    plot.series.push_back({"simulated", {1, 2}, {0.1, 0.2}, {}, SeriesStyle::Markers});
    plot.x_ticks = {{1, "case_a"}, {2, "case_b"}};
    const std::string svg = render_svg(plot);
    EXPECT_NE(svg.find(">case_a<"), std::string::npos);
    EXPECT_NE(svg.find(">case_b<"), std::string::npos);
    EXPECT_EQ(svg.find(">1.5<"), std::string::npos);
}
