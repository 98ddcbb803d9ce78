// The report's SVG plots.
#include <utility>
#include <vector>

#include "analysis/svg_plot.hpp"
#include "diagnosis/report.hpp"

namespace granary::diagnosis {

namespace {

void add_band(std::vector<analysis::PlotSeries>& out, const std::string& name, const std::vector<double>& x,
              const std::vector<double>& y, const std::vector<double>& err, analysis::SeriesStyle style) {
    analysis::PlotSeries s;
    s.name = name;
    s.x = x;
    s.y = y;
    s.y_err = err;
    s.style = style;
    out.push_back(std::move(s));
}

}  // namespace

std::string svg_fines_ratio(const CaseComparison& before, const CaseComparison* after, const std::string& after_label) {
    analysis::Plot plot;
    plot.title = before.case_name + " (" + before.mixture + "): fines ratio";
    plot.x_label = "M / M_{0}";
    plot.y_label = "φ_{F} / φ_{F0}";
    plot.x_range = analysis::AxisRange{0.0, 1.0};
    if (before.fines_ratio) {
        const CurveComparison& f = *before.fines_ratio;
        add_band(plot.series, "measured", f.x, f.measured, f.measured_noise, analysis::SeriesStyle::Markers);
        add_band(plot.series, "baseline (mean, spread of one run)", f.x, f.simulated_mean, f.replicate_std,
                 analysis::SeriesStyle::LineAndMarkers);
    }
    if (after && after->fines_ratio)
        add_band(plot.series, after_label, after->fines_ratio->x, after->fines_ratio->simulated_mean, {},
                 analysis::SeriesStyle::LineAndMarkers);
    return analysis::render_svg(plot);
}

std::string svg_residuals(const CaseComparison& before, const CaseComparison* after, const std::string& after_label) {
    analysis::Plot plot;
    plot.title = before.case_name + " (" + before.mixture + "): residual, simulated - measured";
    plot.x_label = "M / M0";
    plot.y_label = "residual of phi_F / phi_F0 (bars: 2 sigma)";
    plot.x_range = analysis::AxisRange{0.0, 1.0};
    add_band(plot.series, "zero", {0.0, 1.0}, {0.0, 0.0}, {}, analysis::SeriesStyle::Line);
    const auto two_sigma = [](const CurveComparison& f) {
        std::vector<double> e;
        for (double s : f.sigma) e.push_back(2.0 * s);
        return e;
    };
    if (before.fines_ratio)
        add_band(plot.series, "baseline", before.fines_ratio->x, before.fines_ratio->residual, two_sigma(*before.fines_ratio),
                 analysis::SeriesStyle::LineAndMarkers);
    if (after && after->fines_ratio)
        add_band(plot.series, after_label, after->fines_ratio->x, after->fines_ratio->residual, two_sigma(*after->fines_ratio),
                 analysis::SeriesStyle::LineAndMarkers);
    return analysis::render_svg(plot);
}

std::string svg_flow_rate(const ModelComparison& before, const ModelComparison* after, const std::string& after_label) {
    analysis::Plot plot;
    plot.title = "Flow rate, measured vs simulated";
    plot.x_label = "fines mass fraction";
    plot.y_label = "flow rate [kg/s]";
    plot.x_range = analysis::AxisRange{0.0, 1.0};
    std::vector<double> x, meas, meas_err, sim, sim_err, x_after, sim_after;
    for (const CaseComparison& c : before.cases) {
        if (!c.flow_rate.present) continue;
        x.push_back(c.fines_fraction);
        meas.push_back(c.flow_rate.measured);
        meas_err.push_back(c.flow_rate.measured_noise);
        sim.push_back(c.flow_rate.simulated_mean);
        sim_err.push_back(c.flow_rate.replicate_std);
        if (after)
            if (const CaseComparison* a = find_case(after, c.case_name); a && a->flow_rate.present) {
                x_after.push_back(c.fines_fraction);
                sim_after.push_back(a->flow_rate.simulated_mean);
            }
    }
    add_band(plot.series, "measured", x, meas, meas_err, analysis::SeriesStyle::Markers);
    add_band(plot.series, "baseline", x, sim, sim_err, analysis::SeriesStyle::Markers);
    if (after) add_band(plot.series, after_label, x_after, sim_after, {}, analysis::SeriesStyle::Markers);
    return analysis::render_svg(plot);
}

std::map<std::string, std::string> diagnosis_plots(const DiagnosisReport& r) {
    std::map<std::string, std::string> plots;
    const CandidateResult* cause = nullptr;
    if (r.verdict == Verdict::causes_together && r.pair && r.pair->fitted_comparison) cause = &*r.pair;
    if (!cause && !r.causes.empty())
        for (const CandidateResult& c : r.candidates)
            if (c.name == r.causes.front() && c.fitted_comparison) cause = &c;
    const ModelComparison* after = cause ? &*cause->fitted_comparison : nullptr;
    const std::string label = cause ? cause->name + " (fitted)" : "";
    for (const CaseComparison& c : r.baseline.cases) {
        const CaseComparison* a = find_case(after, c.case_name);
        if (c.fines_ratio) {
            plots[c.case_name + "_fines_ratio.svg"] = svg_fines_ratio(c, a, label);
            plots[c.case_name + "_residuals.svg"] = svg_residuals(c, a, label);
        }
    }
    if (r.baseline.flow_rate_cases > 0) plots["flow_rate.svg"] = svg_flow_rate(r.baseline, after, label);
    return plots;
}

}  // namespace granary::diagnosis
