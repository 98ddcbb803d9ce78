#include "catalog/results_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "analysis/svg_plot.hpp"
#include "catalog/csv.hpp"
#include "common/errors.hpp"
#include "catalog/job_lookup.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "catalog/svg_png.hpp"

namespace granary::server {

using nlohmann::json;
namespace plot = granary::analysis;

namespace {

constexpr std::size_t kMaxPlotPoints = 500;   // per discharge line; keeps the SVG small

// ---- statistics and cells ----

std::vector<double> finite_values(const std::vector<RunResults>& runs, double (*of)(const silo::SiloResult&)) {
    std::vector<double> out;
    for (const RunResults& run : runs)
        if (run.result && std::isfinite(of(*run.result))) out.push_back(of(*run.result));
    return out;
}

json stats_json(const std::vector<double>& values) {
    Stats s = stats_of(values);
    if (s.n == 0) return nullptr;
    return {{"mean", s.mean},
            {"spread", s.n >= 2 ? json(s.spread) : json(nullptr)},
            {"min", s.min},
            {"max", s.max},
            {"n", s.n}};
}

std::string mean_cell(const Stats& s) { return s.n ? csv_number(s.mean) : ""; }
std::string sd_cell(const Stats& s) { return s.n >= 2 ? csv_number(s.spread) : ""; }

std::string number_text(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", v);
    return buffer;
}

std::string value_text(const json& v) {
    if (v.is_number()) return number_text(v.get<double>());
    if (v.is_string()) return v.get<std::string>();
    return v.dump();
}

// A result as stored by an older engine gave 0 for what it could not compute; read it as absent.
void absent_as_nan(silo::SiloResult& r, bool one_species) {
    if (!std::isfinite(r.porosity)) r.beverloo_kg_s = NAN;
    if (one_species) r.arteaga_tuzun_limit = NAN;
    if (!r.flow.valid) r.flow.rate_kg_s = r.flow.r_squared = r.flow.window_start_s = r.flow.window_end_s = NAN;
}

// ---- which case a row is ----

// The study's axes beyond DR and fines fraction, and each case's value on them (by case index).
struct AxisTable {
    StudyAxes axes;
    std::vector<std::vector<json>> values;
};

AxisTable axis_table(const std::string& source_text) {
    AxisTable t;
    silo::Study study;
    try {
        study = silo::parse_study_text(source_text);
    } catch (const silo::StudyError&) {
        return t;   // a stored file this engine does not read: the rows still say case, DR and fines fraction
    }
    std::vector<std::size_t> keep;
    for (std::size_t k = 0; k < study.axes.size(); ++k)
        if (study.axes[k].name != "diameter_ratio" && study.axes[k].name != "fines_fraction") {
            keep.push_back(k);
            t.axes.extra.push_back(study.axes[k].name);
        }
    for (const auto& point : study.axis_values) {
        std::vector<json> row;
        for (std::size_t k : keep) row.push_back(point[k]);
        t.values.push_back(std::move(row));
    }
    return t;
}

std::vector<json> values_at(const AxisTable& t, std::int64_t case_index) {
    if (case_index >= 0 && static_cast<std::size_t>(case_index) < t.values.size()) return t.values[case_index];
    return std::vector<json>(t.axes.extra.size(), nullptr);
}

std::string key_header(const StudyAxes& axes) {
    std::string out = "case,replicate,diameter_ratio,fines_fraction";
    for (const auto& name : axes.extra) {
        out += ',';
        out += csv_text(name);
    }
    return out;
}

std::string key_cells(const std::string& case_name, std::optional<int> replicate, double diameter_ratio,
                      double fines_fraction, const std::vector<json>& axis_values) {
    std::string out = csv_text(case_name) + "," + (replicate ? std::to_string(*replicate) : "") + "," +
                      (diameter_ratio > 0 ? csv_number(diameter_ratio) : "") + "," + csv_number(fines_fraction);
    for (const auto& v : axis_values) {
        out += ',';
        out += csv_value(v);
    }
    return out;
}

std::string key_cells(const CaseResults& c, std::optional<int> replicate) {
    return key_cells(c.name, replicate, c.diameter_ratio, c.fines_fraction, c.axis_values);
}

// ---- plots ----

plot::PlotSeries make_series(std::string name, plot::SeriesStyle style) {
    plot::PlotSeries s;
    s.name = std::move(name);
    s.style = style;
    return s;
}

bool drawable(const plot::Plot& p) {
    for (const auto& s : p.series)
        for (std::size_t i = 0; i < s.x.size(); ++i)
            if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) return true;
    return false;
}

// Wide enough for the longest legend entry (about 7 px a character at 12 px).
int legend_width_for(const plot::Plot& p) {
    std::size_t longest = 0;
    for (const auto& s : p.series) longest = std::max(longest, plot::plain_label(s.name).size());
    return static_cast<int>(std::clamp(40.0 + 6.8 * static_cast<double>(longest), 170.0, 360.0));
}

// A study-level axis of the flow-rate plot: a value per case (null: none, e.g. one species' DR).
struct CaseAxis {
    std::string name, label;     // column name; axis title
    std::vector<json> values;    // per case
    bool swept = false, numeric = false;
};

std::string line_label(const CaseAxis& a, const json& v) {
    if (a.name == "diameter_ratio") return v.is_null() ? "one species" : "DR " + value_text(v);
    return a.name + " " + value_text(v);
}

}  // namespace

struct ResultsReport::PlotData {
    plot::Plot plot;
    std::string x_column, y_column, y_err_column;   // names in the plot's CSV
    std::string empty_reason;                      // why nothing is drawn, once the study is finished
};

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

// ---- CaseResults ----

int CaseResults::replicates_done() const {
    return static_cast<int>(std::count_if(runs.begin(), runs.end(), [](const RunResults& r) { return r.result.has_value(); }));
}
int CaseResults::replicates_unfinished() const {
    return static_cast<int>(std::count_if(runs.begin(), runs.end(), [](const RunResults& r) {
        return r.state == "queued" || r.state == "running";
    }));
}
int CaseResults::jammed_replicates() const {
    return static_cast<int>(
        std::count_if(runs.begin(), runs.end(), [](const RunResults& r) { return r.result && r.result->jammed; }));
}
std::vector<double> CaseResults::flow_rate_kg_s() const {
    return finite_values(runs, [](const silo::SiloResult& r) { return r.flow.rate_kg_s; });
}
std::vector<double> CaseResults::beverloo_kg_s() const {
    return finite_values(runs, [](const silo::SiloResult& r) { return r.beverloo_kg_s; });
}
std::vector<double> CaseResults::porosity() const {
    return finite_values(runs, [](const silo::SiloResult& r) { return r.porosity; });
}
std::vector<double> CaseResults::bulk_density_kg_m3() const {
    return finite_values(runs, [](const silo::SiloResult& r) { return r.bulk_density_kg_m3; });
}

std::vector<std::vector<SegregationPoint>> CaseResults::segregation_by_replicate() const {
    std::vector<std::vector<SegregationPoint>> out;
    for (const RunResults& run : runs) {
        if (!run.result || run.result->segregation.empty()) continue;
        std::vector<SegregationPoint> curve;
        for (const auto& s : run.result->segregation) curve.push_back({s.cumulative_mass_ratio, s.fines_ratio, 0.0});
        out.push_back(std::move(curve));
    }
    return out;
}

std::vector<SegregationPoint> CaseResults::mean_segregation() const {
    const auto curves = segregation_by_replicate();
    std::vector<SegregationPoint> mean;
    if (curves.empty()) return mean;
    std::size_t length = curves.front().size();
    for (const auto& curve : curves) length = std::min(length, curve.size());
    for (std::size_t k = 0; k < length; ++k) {
        std::vector<double> x, y;
        for (const auto& curve : curves) {
            x.push_back(curve[k].cumulative_mass_ratio);
            y.push_back(curve[k].fines_ratio);
        }
        Stats sy = stats_of(y);
        mean.push_back({stats_of(x).mean, sy.mean, sy.spread});
    }
    return mean;
}

// 4/(4+DR) as the runs reported it (NaN for one species or before any run is done).
static double limit_of(const CaseResults& c) {
    const Stats s = stats_of(finite_values(c.runs, [](const silo::SiloResult& r) { return r.arteaga_tuzun_limit; }));
    return s.n ? s.mean : NAN;
}

// ---- loading ----

const std::vector<std::string>& ResultsReport::plot_names() {
    static const std::vector<std::string> names{"discharge", "segregation", "flowrate"};
    return names;
}

std::string ResultsReport::plot_content_type(std::string_view format) {
    if (format == "png") return "image/png";
    if (format == "csv") return "text/csv";
    return "image/svg+xml";
}

bool ResultsReport::finished() const {
    for (const auto& c : cases_)
        if (c.replicates_unfinished() > 0) return false;
    return true;
}

ResultsReport ResultsReport::load(Store& store, std::int64_t study_id) {
    return store.read([&] {
        ResultsReport report;
        report.study_id_ = study_id;
        Statement head = store.prepare("SELECT name, source_text FROM studies WHERE id = ?");
        head.bind(study_id);
        if (!head.step()) throw not_found("study_id", "no study " + std::to_string(study_id));
        report.study_name_ = head.text(0);
        const AxisTable table = axis_table(head.text(1));
        report.axes_ = table.axes;

        std::map<std::string, std::size_t> index;   // case name -> position, in study order
        Statement s = store.prepare(
            "SELECT j.id, j.case_index, j.case_name, j.replicate, j.diameter_ratio, j.fines_fraction, j.seed,"
            " j.state, r.result_json FROM jobs j LEFT JOIN results r ON r.job_id = j.id AND j.state = 'done'"
            " WHERE j.study_id = ? AND j.diagnosis_id IS NULL ORDER BY j.case_index");
        s.bind(study_id);
        while (s.step()) {
            std::string name = s.text(2);
            auto [it, inserted] = index.emplace(name, report.cases_.size());
            if (inserted) {
                CaseResults c;
                c.name = name;
                c.diameter_ratio = s.real(4);
                c.fines_fraction = s.real(5);
                c.axis_values = values_at(table, s.integer(1));
                report.cases_.push_back(std::move(c));
            }
            CaseResults& c = report.cases_[it->second];
            RunResults run;
            run.job_id = s.integer(0);
            run.replicate = static_cast<int>(s.integer(3));
            run.seed = static_cast<std::uint64_t>(s.integer(6));
            run.state = s.text(7);
            if (run.state == "done" && !s.is_null(8)) {
                run.result = silo::result_from_json(json::parse(s.text(8)));
                absent_as_nan(*run.result, c.one_species());
            }
            c.runs.push_back(std::move(run));
        }
        for (auto& c : report.cases_)
            std::sort(c.runs.begin(), c.runs.end(), [](const auto& a, const auto& b) { return a.replicate < b.replicate; });
        return report;
    });
}

// ---- tables ----

json ResultsReport::to_json() const {
    json cases = json::array();
    for (const auto& c : cases_) {
        json curve = json::array();
        for (const auto& p : c.mean_segregation())
            curve.push_back({{"cumulative_mass_ratio", p.cumulative_mass_ratio},
                             {"fines_ratio", p.fines_ratio},
                             {"fines_ratio_spread", p.fines_ratio_spread}});
        json job_ids = json::array();
        for (const auto& run : c.runs) job_ids.push_back(run.job_id);
        json axes = json::object();
        for (std::size_t k = 0; k < axes_.extra.size(); ++k) axes[axes_.extra[k]] = c.axis_values[k];
        cases.push_back({{"case", c.name},
                         {"diameter_ratio", c.one_species() ? json(nullptr) : json(c.diameter_ratio)},
                         {"fines_fraction", c.fines_fraction},
                         {"axes", axes},
                         {"replicates", c.replicates()},
                         {"replicates_done", c.replicates_done()},
                         {"job_ids", job_ids},
                         {"flow_rate_kg_s", stats_json(c.flow_rate_kg_s())},
                         {"beverloo_kg_s", stats_json(c.beverloo_kg_s())},
                         {"jammed", c.jammed_replicates() > 0},
                         {"jammed_replicates", c.jammed_replicates()},
                         {"porosity", stats_json(c.porosity())},
                         {"bulk_density_kg_m3", stats_json(c.bulk_density_kg_m3())},
                         {"arteaga_tuzun_limit", std::isfinite(limit_of(c)) ? json(limit_of(c)) : json(nullptr)},
                         {"segregation", curve}});
    }
    return {{"study_id", study_id_}, {"study", study_name_}, {"axes", axes_.extra}, {"cases", cases}};
}

std::string ResultsReport::cases_csv() const {
    std::ostringstream out;
    out << "kind," << key_header(axes_)
        << ",state,replicates,replicates_done,flow_rate_kg_s,flow_rate_sample_sd_kg_s,flow_rate_n,"
           "flow_fit_r_squared,flow_fit_start_s,flow_fit_end_s,beverloo_kg_s,porosity,porosity_sample_sd,porosity_n,"
           "bulk_density_kg_m3,arteaga_tuzun_limit,particles,mass_left_kg,jammed,jammed_replicates,wall_time_s,seed,"
           "job_id\n";
    for (const auto& c : cases_) {
        const std::string limit = csv_number(limit_of(c));
        for (const auto& run : c.runs) {
            out << "run," << key_cells(c, run.replicate) << ',' << run.state << ",,,";
            if (const auto& r = run.result) {
                out << csv_number(r->flow.rate_kg_s) << ",,," << csv_number(r->flow.r_squared) << ','
                    << csv_number(r->flow.window_start_s) << ',' << csv_number(r->flow.window_end_s) << ','
                    << csv_number(r->beverloo_kg_s) << ',' << csv_number(r->porosity) << ",,,"
                    << csv_number(r->bulk_density_kg_m3) << ',' << limit << ',' << r->particle_count << ','
                    << csv_number(r->mass_left_kg) << ',' << (r->jammed ? "true" : "false") << ",,"
                    << csv_number(r->wall_seconds);
            } else {
                out << ",,,,,,,,,,,,,,,,";
            }
            out << ',' << run.seed << ',' << run.job_id << "\n";
        }
        const Stats flow = stats_of(c.flow_rate_kg_s()), por = stats_of(c.porosity());
        auto mean_of = [&](double (*of)(const silo::SiloResult&)) { return mean_cell(stats_of(finite_values(c.runs, of))); };
        const bool any = c.replicates_done() > 0;
        out << "mean," << key_cells(c, std::nullopt) << ",," << c.replicates() << ',' << c.replicates_done() << ','
            << mean_cell(flow) << ',' << sd_cell(flow) << ',' << flow.n << ",,,,"
            << mean_cell(stats_of(c.beverloo_kg_s())) << ',' << mean_cell(por) << ',' << sd_cell(por) << ',' << por.n
            << ',' << mean_cell(stats_of(c.bulk_density_kg_m3())) << ',' << limit << ','
            << mean_of([](const silo::SiloResult& r) { return static_cast<double>(r.particle_count); }) << ','
            << mean_of([](const silo::SiloResult& r) { return r.mass_left_kg; }) << ','
            << (any ? (c.jammed_replicates() > 0 ? "true" : "false") : "") << ',' << c.jammed_replicates() << ','
            << mean_of([](const silo::SiloResult& r) { return r.wall_seconds; }) << ",,\n";
    }
    return out.str();
}

std::string ResultsReport::segregation_csv() const {
    std::ostringstream out;
    out << "kind," << key_header(axes_)
        << ",sample,cumulative_mass_ratio,fines_ratio,fines_ratio_sample_sd,fines_ratio_n,sample_mass_kg,"
           "sample_fines_fraction\n";
    for (const auto& c : cases_) {
        for (const auto& run : c.runs) {
            if (!run.result) continue;
            const auto& curve = run.result->segregation;
            for (std::size_t k = 0; k < curve.size(); ++k)
                out << "run," << key_cells(c, run.replicate) << ',' << k << ','
                    << csv_number(curve[k].cumulative_mass_ratio) << ',' << csv_number(curve[k].fines_ratio) << ",,,"
                    << csv_number(curve[k].mass_kg) << ',' << csv_number(curve[k].fines_fraction) << "\n";
        }
        const auto curves = c.segregation_by_replicate();
        const auto mean = c.mean_segregation();
        for (std::size_t k = 0; k < mean.size(); ++k)
            out << "mean," << key_cells(c, std::nullopt) << ',' << k << ',' << csv_number(mean[k].cumulative_mass_ratio)
                << ',' << csv_number(mean[k].fines_ratio) << ','
                << (curves.size() >= 2 ? csv_number(mean[k].fines_ratio_spread) : "") << ',' << curves.size()
                << ",,\n";
    }
    return out.str();
}

std::string ResultsReport::timeseries_csv(Store& store, std::int64_t job_id) {
    return store.read([&] {
        Statement s = job_row(
            store,
            "SELECT j.state, j.case_index, j.case_name, j.replicate, j.diameter_ratio, j.fines_fraction,"
            " st.source_text, j.diagnosis_id, r.result_json FROM jobs j JOIN studies st ON st.id = j.study_id"
            " LEFT JOIN results r ON r.job_id = j.id AND j.state = 'done' WHERE j.id = ?",
            job_id);
        if (s.is_null(8)) throw not_done_yet(job_id, s.text(0));
        // A diagnosis run is no case of the study's matrix: it has no axis values.
        const AxisTable table = s.is_null(7) ? axis_table(s.text(6)) : AxisTable{};
        const std::string key = key_cells(s.text(2), static_cast<int>(s.integer(3)), s.real(4), s.real(5),
                                          s.is_null(7) ? values_at(table, s.integer(1)) : std::vector<json>{});
        const silo::SiloResult result = silo::result_from_json(json::parse(s.text(8)));

        std::ostringstream out;
        out << key_header(table.axes) << ",time_s,discharged_kg,inside_kg,particles_inside";
        for (const auto& f : result.fill) out << ',' << csv_text("discharged_kg_" + f.name);
        for (const auto& f : result.fill) out << ',' << csv_text("inside_kg_" + f.name);
        out << "\n";
        Statement t = store.prepare(
            "SELECT time_s, discharged_kg, inside_kg, particles_inside FROM time_samples WHERE job_id = ? ORDER BY idx");
        t.bind(job_id);
        while (t.step()) {
            auto per_species = [](const std::string& text) {
                std::vector<double> v;
                for (const auto& x : json::parse(text)) v.push_back(x.is_number() ? x.get<double>() : NAN);
                return v;
            };
            const std::vector<double> discharged = per_species(t.text(1)), inside = per_species(t.text(2));
            double discharged_total = 0.0, inside_total = 0.0;
            for (double v : discharged) discharged_total += v;
            for (double v : inside) inside_total += v;
            out << key << ',' << csv_number(t.opt_real(0).value_or(NAN)) << ',' << csv_number(discharged_total) << ','
                << csv_number(inside_total) << ',' << t.integer(3);
            for (std::size_t i = 0; i < result.fill.size(); ++i)
                out << ',' << (i < discharged.size() ? csv_number(discharged[i]) : "");
            for (std::size_t i = 0; i < result.fill.size(); ++i)
                out << ',' << (i < inside.size() ? csv_number(inside[i]) : "");
            out << "\n";
        }
        return out.str();
    });
}

// ---- plots ----

std::string ResultsReport::plot(Store& store, std::string_view name, std::string_view format) const {
    if (format != "svg" && format != "png" && format != "csv")
        throw bad_request("format", "must be svg, png or csv (got '" + std::string(format.substr(0, 20)) + "')");
    PlotData d = name == "discharge"     ? discharge_plot(store)
                 : name == "segregation" ? segregation_plot()
                 : name == "flowrate"    ? flowrate_plot()
                                         : throw not_found("name", "no plot '" + std::string(name.substr(0, 40)) +
                                                                       "'; plots: discharge, segregation, flowrate");
    // A series with nothing to draw (no Beverloo figure, no curve yet) is neither drawn nor listed.
    std::erase_if(d.plot.series, [](const plot::PlotSeries& s) {
        for (std::size_t i = 0; i < s.x.size(); ++i)
            if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) return false;
        return true;
    });
    if (format == "csv") {
        std::ostringstream out;
        const bool with_error = !d.y_err_column.empty();
        out << "series," << csv_text(d.x_column) << ',' << csv_text(d.y_column)
            << (with_error ? "," + csv_text(d.y_err_column) : "") << "\n";
        for (const auto& s : d.plot.series)
            for (std::size_t i = 0; i < s.x.size(); ++i) {
                std::string x = csv_number(s.x[i]);
                for (const auto& t : d.plot.x_ticks)   // a category axis: the category, not its position
                    if (t.at == s.x[i]) x = csv_text(t.text);
                out << csv_text(plot::plain_label(s.name)) << ',' << x << ',' << csv_number(s.y[i]);
                if (with_error) out << ',' << (s.y_err.empty() ? "" : csv_number(s.y_err[i]));
                out << "\n";
            }
        return out.str();
    }
    plot::Plot& p = d.plot;
    if (!drawable(p)) {
        p.series.clear();
        p.x_ticks.clear();
        p.x_range = plot::AxisRange{0.0, 1.0};
        p.y_range = plot::AxisRange{0.0, 1.0};
        p.title += " (" + (finished() ? d.empty_reason : std::string("no results yet")) + ")";
    }
    p.legend_width = legend_width_for(p);
    p.width = 590 + p.legend_width;
    const std::string svg = plot::render_svg(p);
    return format == "png" ? png_from_svg(svg) : svg;
}

ResultsReport::PlotData ResultsReport::discharge_plot(Store& store) const {
    PlotData d;
    d.plot.title = study_name_ + ": discharged mass";
    d.plot.x_label = "time since the outlet opened [s]";
    d.plot.y_label = "discharged mass [kg]";
    d.x_column = "time_s";
    d.y_column = "discharged_kg";
    d.empty_reason = "no run finished";
    store.read([&] {
        Statement s = store.prepare("SELECT time_s, discharged_kg FROM time_samples WHERE job_id = ? ORDER BY idx");
        for (const auto& c : cases_)
            for (const auto& run : c.runs) {
                if (!run.result) continue;
                plot::PlotSeries line = make_series(
                    c.name + (c.replicates() > 1 ? " r" + std::to_string(run.replicate) : ""), plot::SeriesStyle::Line);
                s.reset();
                s.bind(run.job_id);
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
                d.plot.series.push_back(std::move(line));
            }
    });
    return d;
}

ResultsReport::PlotData ResultsReport::segregation_plot() const {
    PlotData d;
    d.plot.title = study_name_ + ": segregation";
    d.plot.x_label = "M / M_{0}";
    d.plot.y_label = "φ_{F} / φ_{F0}";
    d.plot.x_range = plot::AxisRange{0.0, 1.0};
    d.x_column = "cumulative_mass_ratio";
    d.y_column = "fines_ratio";
    d.y_err_column = "fines_ratio_sample_sd";
    bool any_two_species = false;
    std::map<double, double> limits;   // DR -> 4/(4+DR)
    for (const auto& c : cases_) {
        if (c.one_species()) continue;
        any_two_species = true;
        const double limit = limit_of(c);
        if (std::isfinite(limit)) limits[c.diameter_ratio] = limit;
        // Arteaga and Tüzün: no segregation expected at or above this fines fraction.
        std::string name = c.name + (c.fines_fraction >= limit ? " (φ_{F0} ≥ 4/(4+DR))" : "");
        plot::PlotSeries s = make_series(name, plot::SeriesStyle::LineAndMarkers);
        const bool with_spread = c.segregation_by_replicate().size() >= 2;
        for (const auto& point : c.mean_segregation()) {
            s.x.push_back(point.cumulative_mass_ratio);
            s.y.push_back(point.fines_ratio);
            s.y_err.push_back(with_spread ? point.fines_ratio_spread : NAN);
        }
        d.plot.series.push_back(std::move(s));
    }
    d.empty_reason = any_two_species ? "no run finished" : "one species: no segregation curve";
    if (!limits.empty()) {
        std::string note = "segregation fades above φ_{F0} = 4/(4+DR):";
        for (const auto& [dr, limit] : limits) note += " " + number_text(std::round(limit * 100) / 100) + " at DR " + number_text(dr) + ",";
        note.pop_back();
        d.plot.note = note;
    }
    if (drawable(d.plot)) {
        // From 0: a ratio is never negative, though a spread bar near 0 would widen the axis below it.
        double top = 1.0;
        for (const auto& s : d.plot.series)
            for (std::size_t i = 0; i < s.y.size(); ++i)
                if (std::isfinite(s.y[i])) top = std::max(top, s.y[i] + (std::isfinite(s.y_err[i]) ? s.y_err[i] : 0.0));
        const std::vector<double> ticks = plot::nice_ticks(0.0, top);
        const double step = ticks.size() >= 2 ? ticks[1] - ticks[0] : top;
        d.plot.y_range = plot::AxisRange{0.0, std::ceil(top / step - 1e-9) * step};
        plot::PlotSeries even = make_series("φ_{F} / φ_{F0} = 1", plot::SeriesStyle::Line);
        even.x = {0.0, 1.0};
        even.y = {1.0, 1.0};
        even.color = "#999999";
        even.line_width = 0.8;
        d.plot.series.push_back(std::move(even));
    }
    return d;
}

// x: fines fraction when it is swept, else the first swept numeric axis; a line per value of the
// other swept axes. Without such an axis (or when the axes do not tell the cases apart), a point
// per case.
ResultsReport::PlotData ResultsReport::flowrate_plot() const {
    PlotData d;
    d.plot.title = study_name_ + ": flow rate";
    d.plot.y_label = "flow rate [kg/s]";
    d.y_column = "flow_rate_kg_s";
    d.y_err_column = "flow_rate_sample_sd_kg_s";
    d.empty_reason = "no flow rate: every run jammed or failed";

    std::vector<CaseAxis> axes{{"fines_fraction", "fines mass fraction φ_{F0}", {}},
                               {"diameter_ratio", "diameter ratio DR", {}}};
    for (const auto& name : axes_.extra) axes.push_back({name, name, {}});
    for (const auto& c : cases_) {
        axes[0].values.push_back(c.fines_fraction);
        axes[1].values.push_back(c.one_species() ? json(nullptr) : json(c.diameter_ratio));
        for (std::size_t k = 0; k < axes_.extra.size(); ++k) axes[2 + k].values.push_back(c.axis_values[k]);
    }
    for (auto& a : axes) {
        a.swept = std::any_of(a.values.begin(), a.values.end(), [&](const json& v) { return v != a.values.front(); });
        a.numeric = std::all_of(a.values.begin(), a.values.end(), [](const json& v) { return v.is_number(); });
    }
    const CaseAxis* x_axis = nullptr;
    for (const auto& a : axes)
        if (a.swept && a.numeric) {
            x_axis = &a;
            break;
        }
    std::vector<const CaseAxis*> line_axes;
    for (const auto& a : axes)
        if (a.swept && &a != x_axis) line_axes.push_back(&a);
    auto line_key = [&](std::size_t i) {
        std::vector<json> key;
        for (const auto* a : line_axes) key.push_back(a->values[i]);
        return key;
    };
    // The axes must tell the cases apart, or two cases would share a point.
    bool distinct = x_axis != nullptr;
    for (std::size_t i = 0; distinct && i < cases_.size(); ++i)
        for (std::size_t j = 0; j < i && distinct; ++j)
            distinct = !(line_key(i) == line_key(j) && x_axis->values[i] == x_axis->values[j]);

    const bool any_spread =
        std::any_of(cases_.begin(), cases_.end(), [](const CaseResults& c) { return c.flow_rate_kg_s().size() >= 2; });
    const bool any_flow =
        std::any_of(cases_.begin(), cases_.end(), [](const CaseResults& c) { return !c.flow_rate_kg_s().empty(); });
    if (any_spread) d.plot.note = "bars: sample standard deviation over replicates";
    if (!any_flow && finished()) d.plot.note = d.empty_reason;   // Beverloo alone would hide that

    auto add_point = [](plot::PlotSeries& sim, plot::PlotSeries& bev, double x, const CaseResults& c) {
        const Stats flow = stats_of(c.flow_rate_kg_s()), bev_stats = stats_of(c.beverloo_kg_s());
        sim.x.push_back(x);
        sim.y.push_back(flow.n ? flow.mean : NAN);
        sim.y_err.push_back(flow.n >= 2 ? flow.spread : NAN);
        bev.x.push_back(x);
        bev.y.push_back(bev_stats.n ? bev_stats.mean : NAN);
    };

    if (!distinct) {   // a point per case
        d.plot.x_label = "case";
        d.x_column = "case";
        plot::PlotSeries sim = make_series("simulated", plot::SeriesStyle::Markers);
        plot::PlotSeries bev = make_series("Beverloo", plot::SeriesStyle::Markers);
        bev.dashed = true;
        bev.color = sim.color = plot::palette_color(0);
        for (std::size_t i = 0; i < cases_.size(); ++i) {
            const double x = static_cast<double>(i + 1);
            d.plot.x_ticks.push_back({x, cases_[i].name});
            add_point(sim, bev, x, cases_[i]);
        }
        d.plot.height = 460;   // room for slanted case names
        d.plot.series.push_back(std::move(sim));
        d.plot.series.push_back(std::move(bev));
        return d;
    }

    d.plot.x_label = x_axis->label;
    d.x_column = x_axis->name;
    std::vector<std::vector<json>> keys;   // lines in order of their key
    for (std::size_t i = 0; i < cases_.size(); ++i)
        if (std::find(keys.begin(), keys.end(), line_key(i)) == keys.end()) keys.push_back(line_key(i));
    std::sort(keys.begin(), keys.end());
    for (std::size_t l = 0; l < keys.size(); ++l) {
        std::string label;
        for (std::size_t k = 0; k < line_axes.size(); ++k)
            label += (label.empty() ? "" : ", ") + line_label(*line_axes[k], keys[l][k]);
        plot::PlotSeries sim = make_series(label.empty() ? "simulated" : label, plot::SeriesStyle::LineAndMarkers);
        plot::PlotSeries bev = make_series(label.empty() ? "Beverloo" : "Beverloo, " + label, plot::SeriesStyle::Line);
        bev.dashed = true;
        sim.color = bev.color = plot::palette_color(l);
        std::vector<std::size_t> members;
        for (std::size_t i = 0; i < cases_.size(); ++i)
            if (line_key(i) == keys[l]) members.push_back(i);
        std::sort(members.begin(), members.end(), [&](std::size_t a, std::size_t b) {
            return x_axis->values[a].get<double>() < x_axis->values[b].get<double>();
        });
        for (std::size_t i : members) add_point(sim, bev, x_axis->values[i].get<double>(), cases_[i]);
        d.plot.series.push_back(std::move(sim));
        d.plot.series.push_back(std::move(bev));
    }
    return d;
}

}  // namespace granary::server
