#include "results_report.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "analysis/svg_plot.hpp"
#include "csv.hpp"
#include "errors.hpp"

namespace granary::server {

using nlohmann::json;
namespace plot = granary::analysis;

namespace {

constexpr std::size_t kMaxPlotPoints = 500;   // per discharge line; keeps the SVG small

json stats_json(const std::vector<double>& values) {
    Stats s = stats_of(values);
    if (s.n == 0) return nullptr;
    return {{"mean", s.mean},
            {"spread", s.n >= 2 ? json(s.spread) : json(nullptr)},
            {"min", s.min},
            {"max", s.max},
            {"n", s.n}};
}

std::string csv_stat(const Stats& s, double Stats::*member) {
    if (s.n == 0 || (member == &Stats::spread && s.n < 2)) return "";
    return csv_number(s.*member);
}

void push_finite(std::vector<double>& to, std::optional<double> v) {
    if (v && std::isfinite(*v)) to.push_back(*v);
}

// An SVG with explicit unit ranges when nothing is drawable yet (the renderer cannot fit empty data).
std::string render(plot::Plot p) {
    bool any = false;
    for (const auto& s : p.series)
        for (std::size_t i = 0; i < s.x.size() && !any; ++i) any = std::isfinite(s.x[i]) && std::isfinite(s.y[i]);
    if (!any) {
        p.series.clear();
        p.x_range = plot::AxisRange{0.0, 1.0};
        p.y_range = plot::AxisRange{0.0, 1.0};
        p.title += " (no results yet)";
    }
    p.width = 760;   // room for the legend
    return plot::render_svg(p);
}

plot::Plot make_plot(std::string title, std::string x_label, std::string y_label) {
    plot::Plot p;
    p.title = std::move(title);
    p.x_label = std::move(x_label);
    p.y_label = std::move(y_label);
    return p;
}

plot::PlotSeries make_series(std::string name, plot::SeriesStyle style) {
    plot::PlotSeries s;
    s.name = std::move(name);
    s.style = style;
    return s;
}

std::string dr_label(double dr) {
    std::ostringstream s;
    s << "DR " << dr;
    return s.str();
}

}  // namespace

Stats stats_of(const std::vector<double>& values) {
    Stats s;
    s.n = static_cast<int>(values.size());
    if (s.n == 0) return s;
    double sum = 0.0;
    for (double v : values) sum += v;
    s.mean = sum / s.n;
    double squares = 0.0;
    for (double v : values) squares += (v - s.mean) * (v - s.mean);
    s.spread = s.n >= 2 ? std::sqrt(squares / (s.n - 1)) : 0.0;
    s.min = *std::min_element(values.begin(), values.end());
    s.max = *std::max_element(values.begin(), values.end());
    return s;
}

std::vector<SegregationPoint> CaseResults::mean_segregation() const {
    std::vector<SegregationPoint> mean;
    if (segregation_by_replicate.empty()) return mean;
    std::size_t length = segregation_by_replicate.front().size();
    for (const auto& curve : segregation_by_replicate) length = std::min(length, curve.size());
    for (std::size_t k = 0; k < length; ++k) {
        std::vector<double> x, y;
        for (const auto& curve : segregation_by_replicate) {
            x.push_back(curve[k].cumulative_mass_ratio);
            y.push_back(curve[k].fines_ratio);
        }
        Stats sy = stats_of(y);
        mean.push_back({stats_of(x).mean, sy.mean, sy.spread});
    }
    return mean;
}

const std::vector<std::string>& ResultsReport::plot_names() {
    static const std::vector<std::string> names{"discharge", "segregation", "flowrate"};
    return names;
}

ResultsReport ResultsReport::load(Store& store, std::int64_t study_id) {
    return store.read([&] {
        ResultsReport report;
        report.study_id_ = study_id;
        Statement head = store.prepare("SELECT name FROM studies WHERE id = ?");
        head.bind(study_id);
        if (!head.step()) throw not_found("study_id", "no study " + std::to_string(study_id));
        report.study_name_ = head.text(0);

        std::map<std::string, std::size_t> index;   // case name -> position, in study order
        Statement s = store.prepare(
            "SELECT j.id, j.case_name, j.diameter_ratio, j.fines_fraction, j.state, r.flow_rate_kg_s, r.flow_valid,"
            " r.beverloo_kg_s, r.jammed, r.porosity, r.bulk_density_kg_m3, r.arteaga_tuzun_limit"
            " FROM jobs j LEFT JOIN results r ON r.job_id = j.id AND j.state = 'done'"
            " WHERE j.study_id = ? AND j.diagnosis_id IS NULL ORDER BY j.case_index");
        s.bind(study_id);
        while (s.step()) {
            std::string name = s.text(1);
            auto [it, inserted] = index.emplace(name, report.cases_.size());
            if (inserted) {
                CaseResults c;
                c.name = name;
                c.diameter_ratio = s.real(2);
                c.fines_fraction = s.real(3);
                report.cases_.push_back(std::move(c));
            }
            CaseResults& c = report.cases_[it->second];
            std::int64_t job_id = s.integer(0);
            c.replicates++;
            c.job_ids.push_back(job_id);
            if (s.text(4) != "done" || s.is_null(6)) continue;
            c.replicates_done++;
            c.done_job_ids.push_back(job_id);
            if (s.integer(6) != 0) push_finite(c.flow_rate_kg_s, s.opt_real(5));
            push_finite(c.beverloo_kg_s, s.opt_real(7));
            if (s.integer(8) != 0) c.jammed_replicates++;
            push_finite(c.porosity, s.opt_real(9));
            push_finite(c.bulk_density_kg_m3, s.opt_real(10));
            push_finite(c.arteaga_tuzun_limit, s.opt_real(11));
        }

        Statement seg = store.prepare(
            "SELECT cumulative_mass_ratio, fines_ratio FROM segregation_samples WHERE job_id = ? ORDER BY idx");
        for (auto& c : report.cases_)
            for (auto job_id : c.done_job_ids) {
                seg.reset();
                seg.bind(job_id);
                std::vector<SegregationPoint> curve;
                while (seg.step()) curve.push_back({seg.opt_real(0).value_or(NAN), seg.opt_real(1).value_or(NAN), 0.0});
                if (!curve.empty()) c.segregation_by_replicate.push_back(std::move(curve));
            }
        return report;
    });
}

json ResultsReport::to_json() const {
    json cases = json::array();
    for (const auto& c : cases_) {
        json curve = json::array();
        for (const auto& p : c.mean_segregation())
            curve.push_back({{"cumulative_mass_ratio", p.cumulative_mass_ratio},
                             {"fines_ratio", p.fines_ratio},
                             {"fines_ratio_spread", p.fines_ratio_spread}});
        Stats limit = stats_of(c.arteaga_tuzun_limit);
        cases.push_back({{"case", c.name},
                         {"diameter_ratio", c.diameter_ratio},
                         {"fines_fraction", c.fines_fraction},
                         {"replicates", c.replicates},
                         {"replicates_done", c.replicates_done},
                         {"job_ids", c.job_ids},
                         {"flow_rate_kg_s", stats_json(c.flow_rate_kg_s)},
                         {"beverloo_kg_s", stats_json(c.beverloo_kg_s)},
                         {"jammed", c.jammed_replicates > 0},
                         {"jammed_replicates", c.jammed_replicates},
                         {"porosity", stats_json(c.porosity)},
                         {"bulk_density_kg_m3", stats_json(c.bulk_density_kg_m3)},
                         {"arteaga_tuzun_limit", limit.n ? json(limit.mean) : json(nullptr)},
                         {"segregation", curve}});
    }
    return {{"study_id", study_id_}, {"study", study_name_}, {"cases", cases}};
}

std::string ResultsReport::cases_csv() const {
    std::ostringstream out;
    out << "case,diameter_ratio,fines_fraction,replicates,replicates_done,flow_rate_kg_s,flow_rate_spread_kg_s,"
           "flow_rate_n,beverloo_kg_s,jammed,jammed_replicates,porosity,porosity_spread,bulk_density_kg_m3,"
           "arteaga_tuzun_limit\n";
    for (const auto& c : cases_) {
        Stats flow = stats_of(c.flow_rate_kg_s), bev = stats_of(c.beverloo_kg_s), por = stats_of(c.porosity),
              rho = stats_of(c.bulk_density_kg_m3), lim = stats_of(c.arteaga_tuzun_limit);
        out << c.name << ',' << csv_number(c.diameter_ratio) << ',' << csv_number(c.fines_fraction) << ','
            << c.replicates << ',' << c.replicates_done << ',' << csv_stat(flow, &Stats::mean) << ','
            << csv_stat(flow, &Stats::spread) << ',' << flow.n << ',' << csv_stat(bev, &Stats::mean) << ','
            << (c.replicates_done ? (c.jammed_replicates > 0 ? "true" : "false") : "") << ','
            << c.jammed_replicates << ',' << csv_stat(por, &Stats::mean) << ',' << csv_stat(por, &Stats::spread)
            << ',' << csv_stat(rho, &Stats::mean) << ',' << csv_stat(lim, &Stats::mean) << "\n";
    }
    return out.str();
}

std::string ResultsReport::segregation_csv() const {
    std::ostringstream out;
    out << "case,diameter_ratio,fines_fraction,sample,cumulative_mass_ratio,fines_ratio,fines_ratio_spread,"
           "replicates\n";
    for (const auto& c : cases_) {
        auto curve = c.mean_segregation();
        for (std::size_t k = 0; k < curve.size(); ++k)
            out << c.name << ',' << csv_number(c.diameter_ratio) << ',' << csv_number(c.fines_fraction) << ',' << k
                << ',' << csv_number(curve[k].cumulative_mass_ratio) << ',' << csv_number(curve[k].fines_ratio)
                << ',' << (c.segregation_by_replicate.size() >= 2 ? csv_number(curve[k].fines_ratio_spread) : "")
                << ',' << c.segregation_by_replicate.size() << "\n";
    }
    return out.str();
}

std::string ResultsReport::plot_svg(Store& store, std::string_view name) const {
    if (name == "discharge") return discharge_svg(store);
    if (name == "segregation") return segregation_svg();
    if (name == "flowrate") return flowrate_svg();
    throw not_found("name", "no plot '" + std::string(name) + "'; plots: discharge, segregation, flowrate");
}

std::string ResultsReport::discharge_svg(Store& store) const {
    plot::Plot p = make_plot(study_name_ + ": discharged mass", "time since the outlet opened [s]",
                             "discharged mass [kg]");
    store.read([&] {
        Statement s = store.prepare("SELECT time_s, discharged_kg FROM time_samples WHERE job_id = ? ORDER BY idx");
        Statement rep = store.prepare("SELECT replicate FROM jobs WHERE id = ?");
        for (const auto& c : cases_)
            for (auto job_id : c.done_job_ids) {
                rep.reset();
                rep.bind(job_id).step();
                plot::PlotSeries line = make_series(
                    c.name + (c.replicates > 1 ? " r" + std::to_string(rep.integer(0)) : ""), plot::SeriesStyle::Line);
                s.reset();
                s.bind(job_id);
                while (s.step()) {
                    double total = 0.0;
                    for (const auto& v : json::parse(s.text(1))) total += v.is_number() ? v.get<double>() : NAN;
                    line.x.push_back(s.opt_real(0).value_or(NAN));
                    line.y.push_back(total);
                }
                if (line.x.size() > kMaxPlotPoints) {   // keep every k-th sample and the last one
                    std::size_t stride = (line.x.size() + kMaxPlotPoints - 1) / kMaxPlotPoints;
                    plot::PlotSeries thin = make_series(line.name, plot::SeriesStyle::Line);
                    for (std::size_t i = 0; i < line.x.size(); i += stride) {
                        thin.x.push_back(line.x[i]);
                        thin.y.push_back(line.y[i]);
                    }
                    thin.x.push_back(line.x.back());
                    thin.y.push_back(line.y.back());
                    line = std::move(thin);
                }
                p.series.push_back(std::move(line));
            }
    });
    return render(std::move(p));
}

std::string ResultsReport::segregation_svg() const {
    plot::Plot p = make_plot(study_name_ + ": segregation", "M / M0", "phi_F / phi_F0");
    for (const auto& c : cases_) {
        plot::PlotSeries s = make_series(c.name, plot::SeriesStyle::LineAndMarkers);
        for (const auto& point : c.mean_segregation()) {
            s.x.push_back(point.cumulative_mass_ratio);
            s.y.push_back(point.fines_ratio);
            s.y_err.push_back(point.fines_ratio_spread);
        }
        if (!s.x.empty()) p.series.push_back(std::move(s));
    }
    if (!p.series.empty()) {
        plot::PlotSeries even = make_series("no segregation", plot::SeriesStyle::Line);
        even.x = {0.0, 1.0};
        even.y = {1.0, 1.0};
        p.series.push_back(std::move(even));
    }
    return render(std::move(p));
}

std::string ResultsReport::flowrate_svg() const {
    plot::Plot p = make_plot(study_name_ + ": flow rate", "fines mass fraction", "flow rate [kg/s]");
    std::set<double> ratios;
    for (const auto& c : cases_) ratios.insert(c.diameter_ratio);
    for (double dr : ratios) {
        plot::PlotSeries measured = make_series(dr_label(dr), plot::SeriesStyle::LineAndMarkers);
        plot::PlotSeries beverloo = make_series("Beverloo, " + dr_label(dr), plot::SeriesStyle::Line);
        std::vector<const CaseResults*> row;
        for (const auto& c : cases_)
            if (c.diameter_ratio == dr) row.push_back(&c);
        std::sort(row.begin(), row.end(), [](auto* a, auto* b) { return a->fines_fraction < b->fines_fraction; });
        for (const auto* c : row) {
            Stats flow = stats_of(c->flow_rate_kg_s), bev = stats_of(c->beverloo_kg_s);
            if (flow.n) {
                measured.x.push_back(c->fines_fraction);
                measured.y.push_back(flow.mean);
                measured.y_err.push_back(flow.spread);
            }
            if (bev.n) {
                beverloo.x.push_back(c->fines_fraction);
                beverloo.y.push_back(bev.mean);
            }
        }
        if (!measured.x.empty()) p.series.push_back(std::move(measured));
        if (!beverloo.x.empty()) p.series.push_back(std::move(beverloo));
    }
    return render(std::move(p));
}

}  // namespace granary::server
