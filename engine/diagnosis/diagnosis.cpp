#include "diagnosis/diagnosis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <set>
#include <sstream>

#include "analysis/data_error.hpp"
#include "analysis/fit.hpp"
#include "analysis/svg_plot.hpp"

namespace granary::diagnosis {

using namespace silo;

namespace {

using analysis::Curve;
using analysis::MeasuredCase;
using analysis::MeasuredDataset;
using analysis::MeasuredSeries;
using analysis::Quantity;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Wilson-Hilferty: the quantile of chi^2(n) at the standard-normal quantile z.
double chi_square_quantile(double n, double z) {
    if (n <= 0) return 0.0;
    const double a = 2.0 / (9.0 * n);
    const double c = 1.0 - a + z * std::sqrt(a);
    return n * c * c * c;
}

// A fines-ratio point's share of the score: z^2, at most k^2, so that one sample from a heavy tail
// (a trolley sample of a few grains, a clump of fines leaving together) cannot carry a verdict.
double robust_square(double z, double k) { return k > 0 ? std::min(z * z, k * k) : z * z; }

// Corrections for a variance estimated with nu degrees of freedom (see diagnosis.hpp).
double combined_dof(double own, double pooled) {
    if (!(own > 0)) return pooled;
    if (!(pooled > 0)) return own;
    return 4.0 / (1.0 / own + 1.0 / pooled);
}
double mean_inflation(double nu) {   // E[s^2 / s_hat^2] for s_hat^2 ~ s^2 chi^2_nu / nu
    nu = std::isfinite(nu) ? std::max(nu, 3.0) : 1e9;
    return nu / (nu - 2.0);
}
double variance_factor(double nu) {  // Var of a normalised F(1, nu), over 2 (the chi^2_1 variance)
    nu = std::isfinite(nu) ? std::max(nu, 5.0) : 1e9;
    return (nu - 1.0) / (nu - 4.0);
}
double difference_factor(double nu) {
    nu = std::isfinite(nu) ? std::max(nu, 5.0) : 1e9;
    return (nu - 2.0) / (nu - 4.0);
}
// (1 - p) quantile of a sum with mean n and variance `var`: a scaled chi^2 a chi^2_b, a b = n, 2 a^2 b = var.
double scaled_quantile(double n, double var, double z) {
    if (n <= 0) return 0.0;
    if (!(var > 0)) return chi_square_quantile(n, z);
    const double a = var / (2.0 * n), b = 2.0 * n * n / var;
    return a * chi_square_quantile(b, z);
}

std::string fmt(double v, int digits = 3) {
    if (std::isnan(v)) return "n/a";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char b[64];
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    return b;
}
std::string fixed(double v, int decimals) {
    if (!std::isfinite(v)) return fmt(v);
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
    return b;
}
std::string signed_fixed(double v, int decimals) {
    if (!std::isfinite(v)) return fmt(v);
    char b[64];
    std::snprintf(b, sizeof b, "%+.*f", decimals, v);
    return b;
}
std::string percent(double v) { return std::isfinite(v) ? signed_fixed(100.0 * v, 1) + " %" : fmt(v); }

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json nums(const std::vector<double>& v) {
    json a = json::array();
    for (double x : v) a.push_back(num(x));
    return a;
}

std::vector<SiloCase> unique_cases(const std::vector<SiloCase>& cases) {
    std::vector<SiloCase> out;
    std::set<std::string> seen;
    for (const SiloCase& c : cases)
        if (seen.insert(c.name).second) out.push_back(c);
    return out;
}

const MeasuredCase* match(const MeasuredDataset& measured, const SiloCase& c, double tol) {
    if (c.species.size() < 2 || c.diameter_ratio <= 1.0) return nullptr;   // measured mixtures are binary
    try {
        return analysis::match_case(measured, c.diameter_ratio, c.fines_fraction, tol);
    } catch (const analysis::DataError& e) {
        throw std::invalid_argument("case " + c.name + ": " + e.what());
    }
}

// ---- simulated quantities of one run ----

std::optional<Curve> fines_curve(const SiloResult& r) {
    Curve c;
    for (const SegregationSample& s : r.segregation) {
        if (!std::isfinite(s.cumulative_mass_ratio) || !std::isfinite(s.fines_ratio)) continue;
        if (!c.x.empty() && !(s.cumulative_mass_ratio > c.x.back())) continue;
        c.x.push_back(s.cumulative_mass_ratio);
        c.y.push_back(s.fines_ratio);
    }
    if (c.x.empty()) return std::nullopt;
    return c;
}

std::optional<Curve> discharged_curve(const SiloResult& r) {
    Curve c;
    for (const TimeSample& s : r.series) {
        double total = 0.0;
        for (double d : s.discharged_kg) total += d;
        if (!std::isfinite(s.time_s) || !std::isfinite(total)) continue;
        if (!c.x.empty() && !(s.time_s > c.x.back())) continue;
        c.x.push_back(s.time_s);
        c.y.push_back(total);
    }
    if (c.x.empty()) return std::nullopt;
    return c;
}

std::optional<double> flow_of(const SiloResult& r) {
    if (r.jammed || !r.flow.valid || !std::isfinite(r.flow.rate_kg_s) || r.flow.rate_kg_s <= 0) return std::nullopt;
    return r.flow.rate_kg_s;
}
std::optional<double> porosity_of(const SiloResult& r) {
    if (!std::isfinite(r.porosity) || r.porosity <= 0 || r.porosity >= 1) return std::nullopt;
    return r.porosity;
}

struct Moments {
    int n = 0;
    double mean = kNaN, var = kNaN;   // var: sample variance, NaN for n < 2
};
Moments moments(const std::vector<double>& v) {
    Moments m;
    m.n = static_cast<int>(v.size());
    if (v.empty()) return m;
    m.mean = std::accumulate(v.begin(), v.end(), 0.0) / m.n;
    if (m.n >= 2) {
        double s = 0.0;
        for (double x : v) s += (x - m.mean) * (x - m.mean);
        m.var = s / (m.n - 1);
    }
    return m;
}

// ---- measured scalars ----

struct MeasuredScalar {
    bool present = false;
    double value = 0.0;
    int n = 0;
    std::optional<double> err;   // standard error of the mean, from y_err
    double scatter_se = 0.0;     // standard error from the repetitions' own scatter (n >= 2), else 0
    std::string source;
};

MeasuredScalar measured_scalar(const MeasuredCase& m, Quantity q, const SiloCase& c) {
    MeasuredScalar out;
    if (const MeasuredSeries* s = m.find(q); s && !s->y.empty()) {
        out.present = true;
        out.value = analysis::mean(s->y);
        out.n = static_cast<int>(s->y.size());
        if (out.n >= 2) out.scatter_se = analysis::replicate_stats(s->y).std_error;
        if (!s->y_err.empty()) {
            double sum = 0.0;
            for (double e : s->y_err) sum += e * e;
            out.err = std::sqrt(sum) / out.n;
        }
        out.source = std::string(analysis::quantity_name(q)) + " rows";
        return out;
    }
    if (q != Quantity::FlowRate) return out;
    const MeasuredSeries* d = m.find(Quantity::DischargedMass);
    if (!d || d->x.size() < 3) return out;
    try {
        const analysis::FlowRateFit fit = analysis::fit_flow_rate(d->x, d->y, c.run.flow_fit_low, c.run.flow_fit_high);
        if (!fit.valid || !(fit.line.slope > 0)) return out;
        out.present = true;
        out.value = fit.line.slope;
        out.n = 1;
        out.source = "fit of discharged_mass";
    } catch (const analysis::DataError&) {
    }
    return out;
}

// ---- comparison ----

struct CaseWork {
    const SiloCase* c = nullptr;
    const MeasuredCase* m = nullptr;
    std::vector<const SiloResult*> runs;
    CaseComparison cc;
    // raw scalar statistics before pooling
    MeasuredScalar flow_meas, poro_meas;
    Moments flow, poro;
};

const CaseComparison* find_case(const ModelComparison* mc, const std::string& name) {
    if (!mc) return nullptr;
    for (const CaseComparison& c : mc->cases)
        if (c.case_name == name) return &c;
    return nullptr;
}

void finish_curve(CurveComparison& cv, int runs, double z, double robust_k, bool scored) {
    const std::size_t n = cv.x.size();
    cv.sigma.assign(n, kNaN);
    cv.residual.assign(n, kNaN);
    cv.measured_noise.assign(n, kNaN);
    if (cv.spread_dof.size() != n) cv.spread_dof.assign(n, kInf);
    double sum_sigma2 = 0.0, chi = 0.0, var = 0.0;
    bool finite = true;
    for (std::size_t i = 0; i < n; ++i) {
        const double s = cv.replicate_std[i];
        const double one_sample = cv.sample_std.empty() ? s : cv.sample_std[i];
        const double c = mean_inflation(cv.spread_dof[i]);
        cv.measured_noise[i] = cv.measured_err.empty() ? std::sqrt(c) * one_sample : cv.measured_err[i];
        cv.sigma[i] = std::sqrt(c * s * s / std::max(runs, 1) + cv.measured_noise[i] * cv.measured_noise[i]);
        var += 2.0 * variance_factor(cv.spread_dof[i]);
        cv.residual[i] = cv.simulated_mean[i] - cv.measured[i];
        if (!std::isfinite(cv.sigma[i]) || !(cv.sigma[i] > 0) || !std::isfinite(cv.residual[i])) {
            finite = false;
            continue;
        }
        sum_sigma2 += cv.sigma[i] * cv.sigma[i];
        chi += robust_square(cv.residual[i] / cv.sigma[i], robust_k);
    }
    try {
        cv.error = analysis::curve_error(Curve{cv.x, cv.simulated_mean}, Curve{cv.x, cv.measured});
    } catch (const analysis::DataError&) {
        cv.error = {kNaN, kNaN, n};
    }
    cv.noise_rmse = finite && n ? std::sqrt(sum_sigma2 / n) : kNaN;
    cv.chi_square = finite && scored ? chi : kNaN;
    cv.chi_square_threshold = scaled_quantile(static_cast<double>(n), var, z);
    cv.significant = std::isfinite(cv.chi_square) && cv.chi_square > cv.chi_square_threshold;
}

// Simulated mean and spread of a curve at the measured x, over the runs that have the curve
// (returned in `curves`). Returns false when no run has it.
bool simulate_curve(CurveComparison& cv, const std::vector<const SiloResult*>& runs,
                    std::optional<Curve> (*extract)(const SiloResult&), std::vector<Curve>& curves,
                    std::vector<double>& var) {
    std::vector<std::vector<double>> values;
    for (const SiloResult* r : runs)
        if (auto curve = extract(*r)) {
            values.push_back(analysis::interpolate(*curve, cv.x));
            curves.push_back(std::move(*curve));
        }
    if (values.empty()) return false;
    const std::size_t n = cv.x.size();
    cv.simulated_mean.assign(n, 0.0);
    var.assign(n, kNaN);
    for (std::size_t i = 0; i < n; ++i) {
        std::vector<double> at;
        for (const auto& v : values) at.push_back(v[i]);
        const Moments mo = moments(at);
        cv.simulated_mean[i] = mo.mean;
        var[i] = mo.var;
    }
    return true;
}

// Region of M/M0 a point belongs to: 0 early (<= early_end), 1 middle, 2 final (> final_start).
int region_of(double x, const CompareOptions& o) { return x <= o.early_end ? 0 : (x <= o.final_start ? 1 : 2); }

// Leave-one-out scatter of the runs' raw samples. A sample's deviation from the mean of the other
// R - 1 runs' curves has variance s^2 + s_c^2 / (R - 1), with s_c^2 (interpolated curves) between
// s^2 / 2 and s^2: divided by 1 + 0.75 / (R - 1). A deviation counts for the measured point(s)
// nearest in M/M0 (all of them on a tie) and for its region; a point's variance is half its own,
// half its region's (its own alone rests on about R deviations).
std::vector<double> sample_variance(const std::vector<double>& x, const std::vector<Curve>& curves,
                                    const CompareOptions& o, std::vector<double>& dof) {
    const std::size_t n = x.size(), runs = curves.size();
    std::vector<double> sum(n, 0.0), region_sum(3, 0.0);
    std::vector<int> count(n, 0), region_count(3, 0);
    for (std::size_t r = 0; r < runs; ++r)
        for (std::size_t k = 0; k < curves[r].x.size(); ++k) {
            const double at = curves[r].x[k];
            double others = 0.0;
            for (std::size_t q = 0; q < runs; ++q)
                if (q != r) others += analysis::interpolate(curves[q], at);
            const double e = curves[r].y[k] - others / static_cast<double>(runs - 1);
            double nearest = kInf;
            for (std::size_t j = 0; j < n; ++j) nearest = std::min(nearest, std::abs(x[j] - at));
            for (std::size_t j = 0; j < n; ++j)
                if (std::abs(x[j] - at) <= nearest + 1e-6) {
                    sum[j] += e * e;
                    ++count[j];
                }
            region_sum[region_of(at, o)] += e * e;
            ++region_count[region_of(at, o)];
        }
    const double correction = 1.0 + 0.75 / static_cast<double>(runs - 1);
    int all_count = 0;
    double all_sum = 0.0;
    for (int g = 0; g < 3; ++g) {
        all_count += region_count[g];
        all_sum += region_sum[g];
    }
    std::vector<double> v(n);
    dof.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const int g = region_of(x[i], o);
        const bool region_known = region_count[g] >= 2;
        const double region = (region_known ? region_sum[g] / region_count[g] : all_sum / std::max(all_count, 1)) / correction;
        // R deviations at one x (one per run, each against the others' mean) carry R - 1 degrees of freedom.
        const double per = static_cast<double>(runs - 1) / static_cast<double>(runs);
        const double region_dof = per * (region_known ? region_count[g] : all_count);
        v[i] = count[i] ? 0.5 * (sum[i] / count[i] / correction + region) : region;
        dof[i] = count[i] ? combined_dof(per * count[i], region_dof) : region_dof;
    }
    return v;
}

// Variance of the runs' interpolated curves at each measured point, half-way pooled with the
// point's region.
std::vector<double> pooled_curve_variance(const std::vector<double>& x, const std::vector<double>& var,
                                          const CompareOptions& o) {
    std::vector<double> region_sum(3, 0.0), out(x.size());
    std::vector<int> region_count(3, 0);
    double all = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        region_sum[region_of(x[i], o)] += var[i];
        ++region_count[region_of(x[i], o)];
        all += var[i];
    }
    all /= static_cast<double>(std::max<std::size_t>(x.size(), 1));
    for (std::size_t i = 0; i < x.size(); ++i) {
        const int g = region_of(x[i], o);
        const double region = region_count[g] >= 2 ? region_sum[g] / region_count[g] : all;
        out[i] = 0.5 * (var[i] + region);
    }
    return out;
}

void compare_fines_ratio(CaseWork& w, const CompareOptions& o) {
    const MeasuredSeries* s = w.m->find(Quantity::FinesRatio);
    if (!s || s->x.empty()) return;
    CurveComparison cv;
    cv.x = s->x;
    cv.measured = s->y;
    cv.measured_err = s->y_err;
    std::vector<Curve> curves;
    std::vector<double> var;
    if (!simulate_curve(cv, w.runs, fines_curve, curves, var)) {
        w.cc.notes.push_back("fines_ratio: no run gave segregation samples");
        return;
    }
    const int runs = static_cast<int>(curves.size());
    const CaseComparison* ref = find_case(o.spread_from, w.cc.case_name);
    if (ref && ref->fines_ratio && ref->fines_ratio->x.size() == cv.x.size()) {
        cv.replicate_std = ref->fines_ratio->replicate_std;
        cv.sample_std = ref->fines_ratio->sample_std;
        cv.spread_dof = ref->fines_ratio->spread_dof;
    } else if (runs >= 2) {
        for (double v : pooled_curve_variance(cv.x, var, o)) cv.replicate_std.push_back(std::max(std::sqrt(v), o.min_fines_ratio_std));
        for (double v : sample_variance(cv.x, curves, o, cv.spread_dof))
            cv.sample_std.push_back(std::max(std::sqrt(v), o.min_fines_ratio_std));
    } else {
        cv.replicate_std.assign(cv.x.size(), kNaN);
        w.cc.notes.push_back("fines_ratio: one run, no replicate spread; not scored");
    }
    finish_curve(cv, runs, o.discrepancy_z, o.robust_k, true);
    if (std::isfinite(cv.chi_square)) {
        try {
            w.cc.regions = analysis::residual_by_region(Curve{cv.x, cv.simulated_mean}, Curve{cv.x, cv.measured},
                                                        cv.sigma, o.early_end, o.final_start);
        } catch (const analysis::DataError& e) {
            w.cc.notes.push_back(std::string("regions: ") + e.what());
        }
    }
    w.cc.fines_ratio = std::move(cv);
}

void compare_discharged_mass(CaseWork& w, const CompareOptions& o) {
    const MeasuredSeries* s = w.m->find(Quantity::DischargedMass);
    if (!s || s->x.empty()) return;
    CurveComparison cv;
    cv.x = s->x;
    cv.measured = s->y;
    cv.measured_err = s->y_err;
    std::vector<Curve> curves;
    std::vector<double> var;
    if (!simulate_curve(cv, w.runs, discharged_curve, curves, var)) return;
    const int runs = static_cast<int>(curves.size());
    for (double v : var) cv.replicate_std.push_back(std::isfinite(v) ? std::sqrt(v) : kNaN);
    finish_curve(cv, runs, o.discrepancy_z, o.robust_k, false);
    w.cc.discharged_mass = std::move(cv);
}

// Pools the scalar spreads over the cases and fills the ScalarComparison of every case.
void finish_scalars(std::vector<CaseWork>& work, bool flow, const CompareOptions& o) {
    // pooled spread: relative for the flow rate, absolute for the porosity
    double pooled = 0.0;
    int pooled_n = 0, pooled_dof = 0;
    for (const CaseWork& w : work) {
        const Moments& mo = flow ? w.flow : w.poro;
        if (mo.n < 2 || !std::isfinite(mo.var)) continue;
        pooled += flow ? mo.var / (mo.mean * mo.mean) : mo.var;
        ++pooled_n;
        pooled_dof += mo.n - 1;
    }
    if (pooled_n) pooled /= pooled_n;
    for (CaseWork& w : work) {
        const Moments& mo = flow ? w.flow : w.poro;
        const MeasuredScalar& ms = flow ? w.flow_meas : w.poro_meas;
        ScalarComparison& sc = flow ? w.cc.flow_rate : w.cc.porosity;
        const char* what = flow ? "flow_rate" : "porosity";
        if (!ms.present) continue;
        if (mo.n == 0) {
            w.cc.notes.push_back(std::string(what) + ": measured, but no run gave a value");
            continue;
        }
        sc.present = true;
        sc.source = ms.source;
        sc.measured = ms.value;
        sc.measured_repetitions = ms.n;
        sc.simulated_mean = mo.mean;
        sc.simulated_runs = mo.n;
        double s = kNaN;
        const CaseComparison* ref = find_case(o.spread_from, w.cc.case_name);
        const ScalarComparison* rs = ref ? (flow ? &ref->flow_rate : &ref->porosity) : nullptr;
        double dof = kInf;
        if (rs && rs->present && std::isfinite(rs->replicate_std)) {
            s = rs->replicate_std;
            dof = rs->spread_dof;
        } else if (pooled_n) {
            const double pool_var = flow ? pooled * mo.mean * mo.mean : pooled;
            const bool own_known = std::isfinite(mo.var);
            s = std::sqrt(0.5 * ((own_known ? mo.var : pool_var) + pool_var));
            s = std::max(s, flow ? o.min_flow_relative_std * mo.mean : o.min_porosity_std);
            dof = own_known ? combined_dof(mo.n - 1, pooled_dof) : pooled_dof;
        }
        const double c = mean_inflation(dof);
        sc.replicate_std = s;
        sc.spread_dof = dof;
        sc.measured_noise = ms.err ? *ms.err : std::max(std::sqrt(c) * s / std::sqrt(static_cast<double>(ms.n)), ms.scatter_se);
        sc.sigma = std::sqrt(c * s * s / mo.n + sc.measured_noise * sc.measured_noise);
        sc.residual = sc.simulated_mean - sc.measured;
        sc.relative_error = sc.measured != 0 ? sc.residual / sc.measured : kNaN;
        sc.z = std::isfinite(sc.sigma) && sc.sigma > 0 ? sc.residual / sc.sigma : kNaN;
        sc.significant = std::isfinite(sc.z) && std::abs(sc.z) > 2.0;
        if (!std::isfinite(sc.z)) w.cc.notes.push_back(std::string(what) + ": no replicate spread; not scored");
    }
}

bool scored(const CurveComparison& c) { return std::isfinite(c.chi_square); }
bool scored(const ScalarComparison& s) { return s.present && std::isfinite(s.z); }

void summarise(ModelComparison& mc, const CompareOptions& o) {
    double sum_r2 = 0.0, sum_y = 0.0, sum_sigma2 = 0.0;
    std::size_t n_fr = 0;
    double sum_rel2 = 0.0, var = 0.0;
    mc.chi_square = 0.0;
    mc.n_points = 0;
    for (CaseComparison& cc : mc.cases) {
        cc.chi_square = 0.0;
        cc.n_points = 0;
        if (cc.fines_ratio) {
            const CurveComparison& f = *cc.fines_ratio;
            for (std::size_t i = 0; i < f.x.size(); ++i) {
                sum_r2 += f.residual[i] * f.residual[i];
                sum_y += f.measured[i];
                sum_sigma2 += f.sigma[i] * f.sigma[i];
                ++n_fr;
            }
            if (scored(f)) {
                cc.chi_square += f.chi_square;
                cc.n_points += f.x.size();
                for (double nu : f.spread_dof) var += 2.0 * variance_factor(nu);
            }
        }
        for (const ScalarComparison* s : {&cc.flow_rate, &cc.porosity})
            if (scored(*s)) {
                cc.chi_square += s->z * s->z;
                ++cc.n_points;
                var += 2.0 * variance_factor(s->spread_dof);
            }
        if (cc.flow_rate.present && std::isfinite(cc.flow_rate.relative_error)) {
            sum_rel2 += cc.flow_rate.relative_error * cc.flow_rate.relative_error;
            ++mc.flow_rate_cases;
        }
        mc.chi_square += cc.chi_square;
        mc.n_points += cc.n_points;
    }
    mc.fines_ratio_overall.n_points = n_fr;
    mc.fines_ratio_overall.rmse = n_fr ? std::sqrt(sum_r2 / n_fr) : kNaN;
    mc.fines_ratio_overall.nrmse = n_fr && sum_y != 0 ? mc.fines_ratio_overall.rmse / (sum_y / n_fr) : kNaN;
    mc.fines_ratio_noise_rmse = n_fr ? std::sqrt(sum_sigma2 / n_fr) : kNaN;
    mc.flow_rate_rms_relative_error = mc.flow_rate_cases ? std::sqrt(sum_rel2 / mc.flow_rate_cases) : kNaN;
    mc.chi_square_threshold = scaled_quantile(static_cast<double>(mc.n_points), var, o.discrepancy_z);
    mc.discrepancy_significant = mc.n_points > 0 && mc.chi_square > mc.chi_square_threshold;
}

// ---- scored points of one model against a reference's point set ----

struct ScoredPoints {
    std::vector<double> residual, sigma, measured_noise, dof;
    std::vector<char> capped;      // fines-ratio points (robust), not scalars
    double robust_k = 0.0;
    bool complete = true;          // false: the model lacks a point the reference scores
    double term(std::size_t i) const {
        const double z = residual[i] / sigma[i];
        return capped[i] ? robust_square(z, robust_k) : z * z;
    }
    double chi_square() const {
        if (!complete) return kInf;
        double s = 0.0;
        for (std::size_t i = 0; i < residual.size(); ++i) s += term(i);
        return s;
    }
};

ScoredPoints scored_points(const ModelComparison& model, const ModelComparison& reference,
                           const std::set<std::string>& cases, double robust_k) {
    ScoredPoints p;
    p.robust_k = robust_k;
    for (const CaseComparison& ref : reference.cases) {
        if (!cases.count(ref.case_name)) continue;
        const CaseComparison* mine = find_case(&model, ref.case_name);
        if (ref.fines_ratio && scored(*ref.fines_ratio)) {
            const std::size_t n = ref.fines_ratio->x.size();
            if (mine && mine->fines_ratio && scored(*mine->fines_ratio) && mine->fines_ratio->x.size() == n) {
                const CurveComparison& f = *mine->fines_ratio;
                for (std::size_t i = 0; i < n; ++i) {
                    p.residual.push_back(f.residual[i]);
                    p.sigma.push_back(f.sigma[i]);
                    p.measured_noise.push_back(f.measured_noise[i]);
                    p.dof.push_back(f.spread_dof[i]);
                    p.capped.push_back(1);
                }
            } else {
                p.complete = false;
                for (std::size_t i = 0; i < n; ++i) {
                    p.residual.push_back(kNaN);
                    p.sigma.push_back(kNaN);
                    p.measured_noise.push_back(kNaN);
                    p.dof.push_back(kNaN);
                    p.capped.push_back(1);
                }
            }
        }
        const auto scalar = [&](const ScalarComparison& r, const ScalarComparison* m) {
            if (!scored(r)) return;
            p.capped.push_back(0);
            if (m && scored(*m)) {
                p.residual.push_back(m->residual);
                p.sigma.push_back(m->sigma);
                p.measured_noise.push_back(m->measured_noise);
                p.dof.push_back(m->spread_dof);
            } else {
                p.complete = false;
                p.residual.push_back(kNaN);
                p.sigma.push_back(kNaN);
                p.measured_noise.push_back(kNaN);
                p.dof.push_back(kNaN);
            }
        };
        scalar(ref.flow_rate, mine ? &mine->flow_rate : nullptr);
        scalar(ref.porosity, mine ? &mine->porosity : nullptr);
    }
    return p;
}

// The chi-square difference a.chi - b.chi, and its standard deviation if both models were
// equally good: per point, r_a^2/s_a^2 and r_b^2/s_b^2 are chi^2_1 variables whose noises share
// the measurement's, correlation rho = m^2 / (s_a s_b), so the difference has variance
// 4 (1 - rho^2).
struct Difference {
    double delta = 0.0, noise = 0.0;
};
Difference chi_square_difference(const ScoredPoints& a, const ScoredPoints& b) {
    Difference d;
    if (!a.complete || !b.complete) {
        d.delta = a.complete ? -kInf : (b.complete ? kInf : kNaN);
        d.noise = kNaN;
        return d;
    }
    double var = 0.0;
    for (std::size_t i = 0; i < a.residual.size(); ++i) {
        d.delta += a.term(i) - b.term(i);
        const double rho = a.measured_noise[i] * a.measured_noise[i] / (a.sigma[i] * b.sigma[i]);
        var += 4.0 * (1.0 - std::min(rho * rho, 1.0)) * difference_factor(std::min(a.dof[i], b.dof[i]));
    }
    d.noise = std::sqrt(var);
    return d;
}

}  // namespace

// ============================================================================ compare_with_measured

ModelComparison compare_with_measured(const std::vector<SiloCase>& cases_in, const std::vector<SiloResult>& results,
                                      const MeasuredDataset& measured, const CompareOptions& o) {
    const std::vector<SiloCase> cases = unique_cases(cases_in);
    std::map<std::string, std::vector<const SiloResult*>> by_name;
    for (const SiloResult& r : results) by_name[r.case_name].push_back(&r);
    for (const auto& [name, rs] : by_name)
        if (std::none_of(cases.begin(), cases.end(), [&](const SiloCase& c) { return c.name == name; }))
            throw std::invalid_argument("result for unknown case " + name);

    ModelComparison mc;
    mc.label = "model";
    std::vector<CaseWork> work;
    for (const SiloCase& c : cases) {
        const MeasuredCase* m = match(measured, c, o.match_tolerance);
        if (!m) {
            mc.unmatched_cases.push_back(c.name);
            continue;
        }
        CaseWork w;
        w.c = &c;
        w.m = m;
        w.runs = by_name[c.name];
        w.cc.case_name = c.name;
        w.cc.mixture = m->mixture;
        w.cc.diameter_ratio = c.diameter_ratio;
        w.cc.fines_fraction = c.fines_fraction;
        w.cc.replicates = static_cast<int>(w.runs.size());
        work.push_back(std::move(w));
    }
    if (work.empty()) throw std::invalid_argument("no case matches a measured mixture (by diameter ratio and fines fraction)");

    for (CaseWork& w : work) {
        if (w.runs.empty()) w.cc.notes.push_back("no results for this case");
        for (const SiloResult* r : w.runs)
            for (const std::string& warning : r->warnings)
                if (warning.rfind("run failed", 0) == 0) w.cc.notes.push_back("replicate " + std::to_string(r->replicate) + ": " + warning);
        compare_fines_ratio(w, o);
        compare_discharged_mass(w, o);
        w.flow_meas = measured_scalar(*w.m, Quantity::FlowRate, *w.c);
        w.poro_meas = measured_scalar(*w.m, Quantity::Porosity, *w.c);
        std::vector<double> flows, poros;
        for (const SiloResult* r : w.runs) {
            if (const auto f = flow_of(*r)) flows.push_back(*f);
            if (const auto p = porosity_of(*r)) poros.push_back(*p);
        }
        w.flow = moments(flows);
        w.poro = moments(poros);
    }
    finish_scalars(work, true, o);
    finish_scalars(work, false, o);
    for (CaseWork& w : work) mc.cases.push_back(std::move(w.cc));
    summarise(mc, o);
    if (mc.n_points == 0) mc.notes.push_back("nothing could be scored (no replicate spread, or no data in common)");
    return mc;
}

// =============================================================================== plots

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

// =============================================================================== JSON / text

namespace {

json curve_json(const CurveComparison& c) {
    return {{"x", nums(c.x)},
            {"measured", nums(c.measured)},
            {"measured_err", nums(c.measured_err)},
            {"simulated_mean", nums(c.simulated_mean)},
            {"replicate_std", nums(c.replicate_std)},
            {"sample_std", nums(c.sample_std)},
            {"measured_noise", nums(c.measured_noise)},
            {"spread_dof", nums(c.spread_dof)},
            {"sigma", nums(c.sigma)},
            {"residual", nums(c.residual)},
            {"rmse", num(c.error.rmse)},
            {"nrmse", num(c.error.nrmse)},
            {"n_points", c.error.n_points},
            {"noise_rmse", num(c.noise_rmse)},
            {"chi_square", num(c.chi_square)},
            {"chi_square_threshold", num(c.chi_square_threshold)},
            {"significant", c.significant}};
}

json region_json(const analysis::RegionResidual& r) {
    return {{"x_low", num(r.x_low)},
            {"x_high", num(r.x_high)},
            {"n_points", r.n_points},
            {"mean_residual", num(r.mean_residual)},
            {"simulated_extreme", num(r.simulated_extreme)},
            {"simulated_extreme_x", num(r.simulated_extreme_x)},
            {"measured_extreme", num(r.measured_extreme)},
            {"measured_extreme_x", num(r.measured_extreme_x)},
            {"noise_threshold", num(r.noise_threshold)},
            {"significant", r.significant}};
}

json scalar_json(const ScalarComparison& s) {
    if (!s.present) return nullptr;
    return {{"source", s.source},
            {"measured", num(s.measured)},
            {"measured_repetitions", s.measured_repetitions},
            {"measured_noise", num(s.measured_noise)},
            {"simulated_mean", num(s.simulated_mean)},
            {"simulated_runs", s.simulated_runs},
            {"replicate_std", num(s.replicate_std)},
            {"spread_dof", num(s.spread_dof)},
            {"sigma", num(s.sigma)},
            {"residual", num(s.residual)},
            {"relative_error", num(s.relative_error)},
            {"z", num(s.z)},
            {"significant", s.significant}};
}

json case_json(const CaseComparison& c) {
    json j = {{"case", c.case_name},
              {"mixture", c.mixture},
              {"diameter_ratio", c.diameter_ratio},
              {"fines_fraction", c.fines_fraction},
              {"replicates", c.replicates},
              {"fines_ratio", c.fines_ratio ? curve_json(*c.fines_ratio) : json(nullptr)},
              {"discharged_mass", c.discharged_mass ? curve_json(*c.discharged_mass) : json(nullptr)},
              {"flow_rate", scalar_json(c.flow_rate)},
              {"porosity", scalar_json(c.porosity)},
              {"chi_square", num(c.chi_square)},
              {"n_points", c.n_points},
              {"notes", c.notes}};
    if (c.regions)
        j["regions"] = {{"early_excess", region_json(c.regions->early_excess)},
                        {"middle_retention", region_json(c.regions->middle_retention)},
                        {"final_rise", region_json(c.regions->final_rise)}};
    else
        j["regions"] = nullptr;
    return j;
}

std::string params_text(const std::vector<ParameterSpec>& specs, const std::vector<double>& values) {
    std::string s;
    for (std::size_t i = 0; i < specs.size() && i < values.size(); ++i) {
        if (i) s += ", ";
        s += specs[i].name + " = " + fmt(values[i], 3);
    }
    return s;
}

json params_json(const std::vector<ParameterSpec>& specs, const std::vector<double>& values) {
    json j = json::object();
    for (std::size_t i = 0; i < specs.size() && i < values.size(); ++i) j[specs[i].name] = num(values[i]);
    return j;
}

json score_json(const analysis::ModelScore& s) {
    return {{"chi_square", num(s.chi_square)}, {"n_points", s.n_points}, {"n_parameters", s.n_parameters}, {"aic", num(s.aic)}};
}

void region_line(std::ostringstream& out, const char* name, const analysis::RegionResidual& r, bool maximum) {
    out << "      " << name << ": ";
    if (r.n_points == 0) {
        out << "no measured points\n";
        return;
    }
    out << "mean residual " << signed_fixed(r.mean_residual, 3) << " (noise threshold " << fixed(r.noise_threshold, 3) << ", "
        << (r.significant ? "SIGNIFICANT" : "within noise") << "); " << (maximum ? "peak" : "minimum") << " measured "
        << fixed(r.measured_extreme, 2) << " at M/M0 " << fixed(r.measured_extreme_x, 2) << ", simulated "
        << fixed(r.simulated_extreme, 2) << " at " << fixed(r.simulated_extreme_x, 2) << "\n";
}

}  // namespace

json to_json(const ModelComparison& mc) {
    json cases = json::array();
    for (const CaseComparison& c : mc.cases) cases.push_back(case_json(c));
    return {{"label", mc.label},
            {"cases", cases},
            {"unmatched_cases", mc.unmatched_cases},
            {"overall",
             {{"fines_ratio_rmse", num(mc.fines_ratio_overall.rmse)},
              {"fines_ratio_nrmse", num(mc.fines_ratio_overall.nrmse)},
              {"fines_ratio_points", mc.fines_ratio_overall.n_points},
              {"fines_ratio_noise_rmse", num(mc.fines_ratio_noise_rmse)},
              {"flow_rate_rms_relative_error", num(mc.flow_rate_rms_relative_error)},
              {"flow_rate_cases", mc.flow_rate_cases},
              {"chi_square", num(mc.chi_square)},
              {"n_points", mc.n_points},
              {"chi_square_threshold", num(mc.chi_square_threshold)},
              {"discrepancy_significant", mc.discrepancy_significant}}},
            {"notes", mc.notes}};
}

std::string to_text(const ModelComparison& mc) {
    std::ostringstream out;
    out << "Model \"" << mc.label << "\" vs measured data\n";
    for (const CaseComparison& c : mc.cases) {
        out << "  case " << c.case_name << " (mixture " << c.mixture << ", DR " << fmt(c.diameter_ratio) << ", fines "
            << fmt(c.fines_fraction) << ", " << c.replicates << " runs)\n";
        if (c.fines_ratio) {
            const CurveComparison& f = *c.fines_ratio;
            out << "    fines ratio: RMSE " << fixed(f.error.rmse, 3) << ", NRMSE " << fixed(f.error.nrmse, 3) << " over "
                << f.error.n_points << " points; noise alone " << fixed(f.noise_rmse, 3) << "; chi2 " << fixed(f.chi_square, 1)
                << " (threshold " << fixed(f.chi_square_threshold, 1) << "): " << (f.significant ? "SIGNIFICANT" : "within noise")
                << "\n";
        }
        if (c.regions) {
            region_line(out, "early excess    ", c.regions->early_excess, true);
            region_line(out, "middle retention", c.regions->middle_retention, false);
            region_line(out, "final rise      ", c.regions->final_rise, true);
        }
        if (c.flow_rate.present)
            out << "    flow rate: simulated " << fmt(c.flow_rate.simulated_mean, 4) << " kg/s, measured "
                << fmt(c.flow_rate.measured, 4) << " (" << c.flow_rate.source << "), error " << percent(c.flow_rate.relative_error)
                << ", z " << signed_fixed(c.flow_rate.z, 1) << ": " << (c.flow_rate.significant ? "SIGNIFICANT" : "within noise")
                << "\n";
        if (c.porosity.present)
            out << "    porosity: simulated " << fixed(c.porosity.simulated_mean, 3) << ", measured " << fixed(c.porosity.measured, 3)
                << ", z " << signed_fixed(c.porosity.z, 1) << "\n";
        if (c.discharged_mass)
            out << "    discharged mass: RMSE " << fmt(c.discharged_mass->error.rmse, 3) << " kg, NRMSE "
                << fixed(c.discharged_mass->error.nrmse, 3) << " (not scored)\n";
        for (const std::string& n : c.notes) out << "    note: " << n << "\n";
    }
    out << "  overall: fines ratio RMSE " << fixed(mc.fines_ratio_overall.rmse, 3) << ", NRMSE "
        << fixed(mc.fines_ratio_overall.nrmse, 3) << " (" << mc.fines_ratio_overall.n_points << " points, noise alone "
        << fixed(mc.fines_ratio_noise_rmse, 3) << "); flow rate rms error " << percent(mc.flow_rate_rms_relative_error)
        << "; chi2 " << fixed(mc.chi_square, 1) << " over " << mc.n_points << " points (threshold "
        << fixed(mc.chi_square_threshold, 1) << "): "
        << (mc.discrepancy_significant ? "SIGNIFICANT DISCREPANCY" : "no significant discrepancy") << "\n";
    if (!mc.unmatched_cases.empty()) {
        out << "  unmatched cases:";
        for (const std::string& n : mc.unmatched_cases) out << " " << n;
        out << "\n";
    }
    for (const std::string& n : mc.notes) out << "  note: " << n << "\n";
    return out.str();
}

// =============================================================================== diagnose

std::string verdict_name(Verdict v) {
    switch (v) {
        case Verdict::no_significant_discrepancy: return "no_significant_discrepancy";
        case Verdict::cause_named: return "cause_named";
        case Verdict::cannot_tell_apart: return "cannot_tell_apart";
        case Verdict::unexplained: return "unexplained";
    }
    return "?";
}

namespace {

using Clock = std::chrono::steady_clock;

struct Driver {
    const DiagnosisOptions& opt;
    const DiagnosisRunner& runner;
    const DiagnosisProgressFn& progress;
    int runs_done = 0, runs_planned = 0;

    std::vector<SiloResult> run(const std::vector<SiloCase>& cases, const std::string& stage, const std::string& message) {
        std::vector<SiloResult> all;
        const std::size_t chunk = opt.max_runs_per_batch > 0 ? static_cast<std::size_t>(opt.max_runs_per_batch) : cases.size();
        for (std::size_t start = 0; start < cases.size(); start += chunk) {
            if (opt.stop_requested && opt.stop_requested->load()) throw DiagnosisCancelled();
            const std::vector<SiloCase> batch(cases.begin() + start, cases.begin() + std::min(cases.size(), start + chunk));
            report(stage, message + " (" + std::to_string(batch.size()) + " runs)");
            std::vector<SiloResult> got = runner(batch);
            if (got.size() != batch.size())
                throw std::runtime_error("diagnosis runner returned " + std::to_string(got.size()) + " results for " +
                                         std::to_string(batch.size()) + " cases");
            for (std::size_t i = 0; i < got.size(); ++i) got[i].case_name = batch[i].name;
            runs_done += static_cast<int>(batch.size());
            for (SiloResult& r : got) all.push_back(std::move(r));
        }
        report(stage, message + ": done");
        return all;
    }
    void report(const std::string& stage, const std::string& message) {
        if (!progress) return;
        DiagnosisProgress p;
        p.stage = stage;
        p.message = message;
        p.runs_done = runs_done;
        p.runs_planned = std::max(runs_planned, runs_done);
        p.fraction = p.runs_planned ? static_cast<double>(runs_done) / p.runs_planned : 0.0;
        progress(p);
    }
};

std::vector<SiloCase> replicate(const std::vector<SiloCase>& cases, int replicates, std::uint64_t seed) {
    std::vector<SiloCase> out;
    for (const SiloCase& c : cases)
        for (int r = 0; r < replicates; ++r) {
            SiloCase x = c;
            x.replicate = r;
            x.run.seed = seed + static_cast<std::uint64_t>(r);
            out.push_back(std::move(x));
        }
    return out;
}

struct Evaluation {                       // one parameter point of one candidate on the training cases
    std::vector<double> params;
    std::string stage;
    std::vector<SiloResult> results;      // empty for the baseline point (its runs are the baseline's)
    double chi = kInf;
    std::size_t n_points = 0;
};

struct CandidateState {
    const CandidateEffect* effect = nullptr;
    CandidateResult res;
    std::vector<Evaluation> evals;
    int best = -1;                        // index into evals
    bool nested = false;
};

std::vector<SiloCase> applied(const CandidateEffect& e, const std::vector<SiloCase>& cases, const std::vector<double>& p) {
    std::vector<SiloCase> out;
    for (const SiloCase& c : cases) out.push_back(e.apply(c, p));
    return out;
}

// Vertex of the parabola through three points, or nullopt when they do not curve upwards.
std::optional<double> parabola_vertex(double x1, double y1, double x2, double y2, double x3, double y3) {
    const double d1 = (y2 - y1) / (x2 - x1), d2 = (y3 - y2) / (x3 - x2);
    const double curvature = (d2 - d1) / (x3 - x1);
    if (!(curvature > 0)) return std::nullopt;
    return 0.5 * (x1 + x2) - d1 / (2.0 * curvature);   // Newton form y1 + d1 (x - x1) + c (x - x1)(x - x2)
}

}  // namespace

DiagnosisReport diagnose(const std::vector<SiloCase>& baseline_cases_in, const MeasuredDataset& measured,
                         const DiagnosisOptions& opt, const DiagnosisRunner& runner, const DiagnosisProgressFn& progress) {
    const auto t0 = Clock::now();
    if (opt.baseline_replicates < 2) throw std::invalid_argument("baseline_replicates: at least 2 (the error model is their spread)");
    if (opt.fit_replicates < 1) throw std::invalid_argument("fit_replicates: at least 1");
    if (opt.probes_per_parameter < 1) throw std::invalid_argument("probes_per_parameter: at least 1");
    if (opt.refine_steps < 0) throw std::invalid_argument("refine_steps: must not be negative");
    if (opt.fit_replicates > opt.baseline_replicates)
        throw std::invalid_argument("fit_replicates: at most baseline_replicates (the candidates reuse the baseline's seeds)");
    if (!runner) throw std::invalid_argument("runner: missing");
    const std::vector<CandidateEffect>& registry = opt.registry.empty() ? default_candidates() : opt.registry;

    DiagnosisReport report;
    report.options = {{"candidates", opt.candidates},
                      {"held_out_cases", opt.held_out_cases},
                      {"baseline_replicates", opt.baseline_replicates},
                      {"fit_replicates", opt.fit_replicates},
                      {"probes_per_parameter", opt.probes_per_parameter},
                      {"refine_steps", opt.refine_steps},
                      {"seed", opt.seed},
                      {"improvement_z", opt.improvement_z},
                      {"distinguish_z", opt.distinguish_z},
                      {"min_explained_fraction", opt.min_explained_fraction},
                      {"discrepancy_z", opt.compare.discrepancy_z},
                      {"early_end", opt.compare.early_end},
                      {"final_start", opt.compare.final_start},
                      {"robust_k", opt.compare.robust_k}};

    // Candidates to consider.
    std::vector<const CandidateEffect*> selected;
    if (opt.candidates.empty()) {
        for (const CandidateEffect& e : registry) selected.push_back(&e);
    } else {
        for (const std::string& n : opt.candidates) {
            const CandidateEffect* e = find_candidate(n, registry);
            if (!e) throw std::invalid_argument("candidates: unknown candidate " + n);
            selected.push_back(e);
        }
    }

    // Cases: matched ones, split into training and held-out.
    std::vector<SiloCase> matched;
    for (const SiloCase& c : unique_cases(baseline_cases_in)) {
        if (match(measured, c, opt.compare.match_tolerance))
            matched.push_back(c);
        else
            report.warnings.push_back("case " + c.name + " matches no measured mixture; left out");
    }
    if (matched.size() < 2)
        throw std::invalid_argument("diagnosis needs at least two cases that match measured mixtures (one to fit, one to hold out)");
    std::vector<SiloCase> train, held;
    if (opt.held_out_cases.empty()) {
        for (std::size_t i = 0; i < matched.size(); ++i) (i % 2 ? held : train).push_back(matched[i]);
    } else {
        for (const std::string& n : opt.held_out_cases)
            if (std::none_of(matched.begin(), matched.end(), [&](const SiloCase& c) { return c.name == n; }))
                throw std::invalid_argument("held_out_cases: " + n + " is not a matched case");
        for (const SiloCase& c : matched)
            (std::find(opt.held_out_cases.begin(), opt.held_out_cases.end(), c.name) != opt.held_out_cases.end() ? held : train)
                .push_back(c);
    }
    if (train.empty() || held.empty()) throw std::invalid_argument("held_out_cases: need at least one training and one held-out case");
    std::set<std::string> train_names, held_names;
    for (const SiloCase& c : train) {
        train_names.insert(c.name);
        report.training_cases.push_back(c.name);
    }
    for (const SiloCase& c : held) {
        held_names.insert(c.name);
        report.held_out_cases.push_back(c.name);
    }

    Driver driver{opt, runner, progress};
    const int Rb = opt.baseline_replicates, Rc = opt.fit_replicates;
    const int n_train = static_cast<int>(train.size()), n_held = static_cast<int>(held.size());

    // Candidate states.
    std::vector<CandidateState> states;
    for (const CandidateEffect* e : selected) {
        CandidateState s;
        s.effect = e;
        s.res.name = e->name;
        s.res.title = e->title;
        s.res.parameters = e->parameters;
        if (!e->available) {
            s.res.note = e->unavailable_reason.empty() ? "not available" : e->unavailable_reason;
            report.candidates.push_back(s.res);
            continue;
        }
        s.res.baseline_parameters = e->baseline_values(train.front());
        s.nested = s.res.baseline_parameters.has_value();
        states.push_back(std::move(s));
    }
    std::size_t max_params = 0;
    for (const CandidateState& s : states) max_params = std::max(max_params, s.effect->parameters.size());
    driver.runs_planned = static_cast<int>(matched.size()) * Rb;
    for (const CandidateState& s : states)
        driver.runs_planned += static_cast<int>(s.effect->parameters.size()) * (opt.probes_per_parameter + opt.refine_steps) * n_train * Rc +
                               n_held * Rc;

    // ---- baseline ----
    const std::vector<SiloResult> base_results = driver.run(replicate(matched, Rb, opt.seed), "baseline",
                                                            "baseline model on " + std::to_string(matched.size()) + " cases");
    report.baseline = compare_with_measured(matched, base_results, measured, opt.compare);
    report.baseline.label = "baseline";
    CompareOptions cand_opt = opt.compare;
    cand_opt.spread_from = &report.baseline;
    // The candidates run with the seeds of the first fit_replicates baseline replicates (common
    // random numbers: with the same seed the fill starts alike), so they are compared with those
    // baseline runs, not with the mean of all of them; the rest only sharpen the spread.
    std::vector<SiloResult> paired_results;
    for (std::size_t i = 0; i < base_results.size(); ++i)
        if (static_cast<int>(i % static_cast<std::size_t>(Rb)) < Rc) paired_results.push_back(base_results[i]);
    ModelComparison paired = compare_with_measured(matched, paired_results, measured, cand_opt);
    paired.label = "baseline (paired seeds)";
    const ScoredPoints base_train = scored_points(paired, report.baseline, train_names, opt.compare.robust_k);
    const ScoredPoints base_held = scored_points(paired, report.baseline, held_names, opt.compare.robust_k);
    if (base_held.residual.empty()) report.warnings.push_back("the held-out cases have nothing to score");

    const auto training_score = [&](Evaluation& ev) {
        const ModelComparison mc = compare_with_measured(train, ev.results, measured, cand_opt);
        const ScoredPoints p = scored_points(mc, report.baseline, train_names, opt.compare.robust_k);
        ev.chi = p.chi_square();
        ev.n_points = p.residual.size();
    };

    for (CandidateState& s : states) {
        if (!s.nested) continue;
        Evaluation ev;
        ev.params = *s.res.baseline_parameters;
        ev.stage = "baseline";
        ev.chi = base_train.chi_square();
        ev.n_points = base_train.residual.size();
        s.evals.push_back(std::move(ev));
        s.best = 0;
    }

    // Runs a set of (candidate, params) evaluations on the training cases in one stage.
    const auto evaluate = [&](std::vector<std::pair<CandidateState*, Evaluation>>& batch, const std::string& stage,
                              const std::string& message) {
        std::vector<SiloCase> cases;
        for (auto& [s, ev] : batch) {
            const std::vector<SiloCase> cs = replicate(applied(*s->effect, train, ev.params), Rc, opt.seed);
            cases.insert(cases.end(), cs.begin(), cs.end());
        }
        if (cases.empty()) return;
        std::vector<SiloResult> results = driver.run(cases, stage, message);
        std::size_t at = 0;
        for (auto& [s, ev] : batch) {
            const std::size_t n = static_cast<std::size_t>(n_train * Rc);
            ev.results.assign(std::make_move_iterator(results.begin() + at), std::make_move_iterator(results.begin() + at + n));
            at += n;
            training_score(ev);
            s->res.runs += static_cast<int>(n);
        }
    };
    const auto adopt = [](CandidateState& s, Evaluation ev) {
        s.evals.push_back(std::move(ev));
        const int i = static_cast<int>(s.evals.size()) - 1;
        if (s.best < 0 || s.evals[i].chi < s.evals[s.best].chi) s.best = i;
    };

    // ---- fit: one pass over the parameters, probes then refinements ----
    for (std::size_t j = 0; j < max_params; ++j) {
        std::vector<std::pair<CandidateState*, Evaluation>> batch;
        for (CandidateState& s : states) {
            if (j >= s.effect->parameters.size()) continue;
            const bool has_current = s.best >= 0;
            std::vector<double> current = has_current ? s.evals[s.best].params : std::vector<double>{};
            if (!has_current)
                for (const ParameterSpec& p : s.effect->parameters) current.push_back(0.5 * (p.min + p.max));
            for (double v : probe_values(s.effect->parameters[j], current[j], has_current, opt.probes_per_parameter)) {
                Evaluation ev;
                ev.params = current;
                ev.params[j] = v;
                ev.stage = "probe";
                batch.push_back({&s, std::move(ev)});
            }
        }
        evaluate(batch, "fit", "probing parameter " + std::to_string(j + 1) + " of the candidates");
        for (auto& [s, ev] : batch) adopt(*s, std::move(ev));

        for (int step = 0; step < opt.refine_steps; ++step) {
            std::vector<std::pair<CandidateState*, Evaluation>> refine;
            for (CandidateState& s : states) {
                if (j >= s.effect->parameters.size() || s.best < 0) continue;
                const std::vector<double>& best = s.evals[s.best].params;
                // points along coordinate j through the current best
                std::vector<std::pair<double, double>> line;
                for (const Evaluation& ev : s.evals) {
                    bool on_line = std::isfinite(ev.chi);
                    for (std::size_t k = 0; k < best.size() && on_line; ++k)
                        if (k != j && std::abs(ev.params[k] - best[k]) > 1e-12) on_line = false;
                    if (on_line) line.push_back({ev.params[j], ev.chi});
                }
                std::sort(line.begin(), line.end());
                if (line.size() < 2) continue;
                std::size_t i = 0;
                for (std::size_t k = 1; k < line.size(); ++k)
                    if (line[k].second < line[i].second) i = k;
                const ParameterSpec& p = s.effect->parameters[j];
                std::optional<double> x;
                if (line.size() >= 3) {
                    const std::size_t mid = std::clamp<std::size_t>(i, 1, line.size() - 2);
                    if (const auto v = parabola_vertex(line[mid - 1].first, line[mid - 1].second, line[mid].first,
                                                       line[mid].second, line[mid + 1].first, line[mid + 1].second))
                        x = std::clamp(*v, std::max(p.min, line[mid - 1].first), std::min(p.max, line[mid + 1].first));
                }
                // No usable parabola, and the best point ends the line: step half-way to the range end beyond it.
                if (!x && i == 0) x = 0.5 * (line[0].first + p.min);
                if (!x && i == line.size() - 1) x = 0.5 * (line[i].first + p.max);
                if (!x) continue;
                bool fresh = true;
                for (const auto& [xv, chi] : line)
                    if (std::abs(xv - *x) < 0.05 * (p.max - p.min)) fresh = false;
                if (!fresh) continue;
                Evaluation ev;
                ev.params = best;
                ev.params[j] = *x;
                ev.stage = "refine";
                refine.push_back({&s, std::move(ev)});
            }
            if (refine.empty()) break;
            evaluate(refine, "refine", "refining parameter " + std::to_string(j + 1));
            for (auto& [s, ev] : refine) adopt(*s, std::move(ev));
        }
    }

    // ---- held-out ----
    std::vector<CandidateState*> to_hold;
    std::vector<SiloCase> held_cases;
    for (CandidateState& s : states) {
        for (const Evaluation& ev : s.evals) s.res.probes.push_back({ev.params, ev.stage, ev.chi, ev.n_points, static_cast<int>(ev.results.size())});
        const Evaluation& best = s.evals[s.best];
        s.res.fitted = best.params;
        const std::size_t k = s.effect->parameters.size();
        s.res.held_out_baseline = {base_held.chi_square(), base_held.residual.size(), 0, base_held.chi_square()};
        if (!std::isfinite(best.chi)) {
            s.res.evaluated = true;
            s.res.note = "every probe failed to produce the measured quantities";
            s.res.held_out_score = {kInf, base_held.residual.size(), k, kInf};
            s.res.improvement = -kInf;
            continue;
        }
        if (best.stage == "baseline" || !(best.chi < base_train.chi_square())) {
            s.res.evaluated = true;
            s.res.note = "no probe fitted the training cases better than the baseline values";
            s.res.held_out_score = {s.res.held_out_baseline.chi_square, base_held.residual.size(), k,
                                    s.res.held_out_baseline.chi_square + 2.0 * k};
            s.res.improvement = -2.0 * k;
            continue;
        }
        to_hold.push_back(&s);
        const std::vector<SiloCase> cs = replicate(applied(*s.effect, held, best.params), Rc, opt.seed);
        held_cases.insert(held_cases.end(), cs.begin(), cs.end());
    }
    driver.runs_planned = driver.runs_done + static_cast<int>(held_cases.size());
    std::vector<SiloResult> held_results =
        driver.run(held_cases, "held_out", "fitted candidates on " + std::to_string(n_held) + " held-out cases");
    std::map<std::string, ScoredPoints> all_points;   // every matched case, at the fitted parameters
    std::set<std::string> all_names = train_names;
    all_names.insert(held_names.begin(), held_names.end());
    std::size_t at = 0;
    for (CandidateState* s : to_hold) {
        const std::size_t n = static_cast<std::size_t>(n_held * Rc);
        std::vector<SiloResult> mine(std::make_move_iterator(held_results.begin() + at),
                                     std::make_move_iterator(held_results.begin() + at + n));
        at += n;
        s->res.runs += static_cast<int>(n);
        Evaluation& best = s->evals[s->best];
        const std::size_t k = s->effect->parameters.size();
        const ModelComparison hc = compare_with_measured(held, mine, measured, cand_opt);
        const ScoredPoints p = scored_points(hc, report.baseline, held_names, opt.compare.robust_k);
        s->res.evaluated = true;
        s->res.held_out_score = {p.chi_square(), p.residual.size(), k, p.chi_square() + 2.0 * k};
        s->res.improvement = s->res.held_out_baseline.aic - s->res.held_out_score.aic;
        const Difference d = chi_square_difference(base_held, p);
        s->res.improvement_noise = d.noise;
        s->res.improvement_z = d.noise > 0 ? d.delta / d.noise : kNaN;
        s->res.significant = s->res.improvement > analysis::kSignificantScoreDrop && std::isfinite(s->res.improvement_z) &&
                             s->res.improvement_z > opt.improvement_z;
        const double n_held_points = static_cast<double>(p.residual.size());
        const double excess = s->res.held_out_baseline.chi_square - n_held_points;
        s->res.explained_fraction = excess > 0 ? (s->res.held_out_baseline.chi_square - s->res.held_out_score.chi_square) / excess : kNaN;
        double held_var = 0.0;
        for (double nu : p.dof) held_var += 2.0 * variance_factor(nu);
        const bool within_noise =
            s->res.held_out_score.chi_square <= scaled_quantile(n_held_points, held_var, opt.compare.discrepancy_z);
        s->res.explains = s->res.significant && (within_noise || (std::isfinite(s->res.explained_fraction) &&
                                                                  s->res.explained_fraction >= opt.min_explained_fraction));
        if (!s->res.significant)
            s->res.note = "no held-out improvement beyond noise";
        else if (s->res.explains)
            s->res.note = within_noise ? "improves the held-out cases beyond noise and leaves a misfit within noise"
                                       : "improves the held-out cases beyond noise and removes most of their excess misfit";
        else
            s->res.note = "improves the held-out cases beyond noise, but removes only " +
                          fixed(100.0 * s->res.explained_fraction, 0) + " % of their excess misfit";
        // All cases at the fitted parameters: the training runs of the fitted point + the held-out runs.
        std::vector<SiloResult> all = best.results;
        all.insert(all.end(), mine.begin(), mine.end());
        ModelComparison fc = compare_with_measured(matched, all, measured, cand_opt);
        fc.label = s->res.name;
        all_points[s->res.name] = scored_points(fc, report.baseline, all_names, opt.compare.robust_k);
        for (const CaseComparison& before : paired.cases) {
            const CaseComparison* after = find_case(&fc, before.case_name);
            if (!after) continue;
            CaseGain g;
            g.case_name = before.case_name;
            g.held_out = held_names.count(before.case_name) > 0;
            if (before.fines_ratio && after->fines_ratio) {
                g.has_fines_ratio = true;
                g.rmse_before = before.fines_ratio->error.rmse;
                g.nrmse_before = before.fines_ratio->error.nrmse;
                g.rmse_after = after->fines_ratio->error.rmse;
                g.nrmse_after = after->fines_ratio->error.nrmse;
            }
            if (before.flow_rate.present && after->flow_rate.present) {
                g.has_flow_rate = true;
                g.flow_relative_error_before = before.flow_rate.relative_error;
                g.flow_relative_error_after = after->flow_rate.relative_error;
            }
            g.chi_square_before = before.chi_square;
            g.chi_square_after = after->chi_square;
            s->res.gains.push_back(g);
        }
        s->res.fitted_comparison = std::move(fc);
    }

    // ---- rank and conclude ----
    std::vector<CandidateResult> ranked;
    for (CandidateState& s : states) ranked.push_back(std::move(s.res));
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const CandidateResult& a, const CandidateResult& b) { return a.improvement > b.improvement; });
    for (std::size_t i = 0; i < ranked.size(); ++i) ranked[i].rank = static_cast<int>(i) + 1;
    std::vector<const CandidateResult*> significant, partial;
    for (const CandidateResult& c : ranked) {
        if (c.explains) significant.push_back(&c);
        else if (c.significant) partial.push_back(&c);
    }

    const ModelComparison& b = report.baseline;
    std::ostringstream why;
    why << "Baseline chi2 " << fixed(b.chi_square, 1) << " over " << b.n_points << " points (threshold "
        << fixed(b.chi_square_threshold, 1) << "). ";
    if (!b.discrepancy_significant) {
        report.verdict = Verdict::no_significant_discrepancy;
        why << "The baseline agrees with the measured data within the replicate noise: no significant discrepancy";
        if (!significant.empty())
            why << " (" << significant.front()->name << " improves the held-out cases, but there is no significant misfit to explain)";
        why << ".";
    } else if (significant.empty()) {
        report.verdict = Verdict::unexplained;
        if (partial.empty())
            why << "The baseline is significantly off, but no candidate improves the held-out cases beyond noise: the "
                   "discrepancy is unexplained by the candidates evaluated.";
        else
            why << "The baseline is significantly off; " << partial.front()->name
                << " improves the held-out cases beyond noise but removes only "
                << fixed(100.0 * partial.front()->explained_fraction, 0)
                << " % of their excess misfit: the discrepancy is unexplained by the candidates evaluated.";
    } else {
        const CandidateResult& first = *significant.front();
        report.causes = {first.name};
        report.verdict = Verdict::cause_named;
        if (significant.size() >= 2) {
            const CandidateResult& second = *significant[1];
            const Difference d = chi_square_difference(all_points[second.name], all_points[first.name]);
            const double gap = d.delta + 2.0 * (static_cast<double>(second.parameters.size()) - static_cast<double>(first.parameters.size()));
            report.best_vs_second_z = d.noise > 0 ? gap / d.noise : kNaN;
            if (!(report.best_vs_second_z >= opt.distinguish_z)) {
                report.verdict = Verdict::cannot_tell_apart;
                report.causes.push_back(second.name);
            }
        }
        why << "Cause: " << first.title << " (" << first.name << "), fitted " << params_text(first.parameters, first.fitted)
            << "; held-out AIC improvement " << fixed(first.improvement, 1) << " (z " << fixed(first.improvement_z, 1) << ").";
        if (report.verdict == Verdict::cannot_tell_apart)
            why << " It cannot be told apart from " << significant[1]->title << " (" << significant[1]->name << ", improvement "
                << fixed(significant[1]->improvement, 1) << "; separation z " << fixed(report.best_vs_second_z, 1) << " < "
                << fixed(opt.distinguish_z, 1) << ").";
    }
    report.summary = why.str();
    for (CandidateResult& c : report.candidates) ranked.push_back(std::move(c));   // the unavailable slots last
    report.candidates = std::move(ranked);
    report.runs = driver.runs_done;
    report.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    driver.runs_planned = driver.runs_done;
    driver.report("done", verdict_name(report.verdict));
    return report;
}

// =============================================================================== report output

json to_json(const DiagnosisReport& r) {
    json cands = json::array();
    for (const CandidateResult& c : r.candidates) {
        json params = json::array();
        for (const ParameterSpec& p : c.parameters)
            params.push_back({{"name", p.name}, {"unit", p.unit}, {"description", p.description}, {"min", p.min}, {"max", p.max}});
        json probes = json::array();
        for (const FitProbe& p : c.probes)
            probes.push_back({{"parameters", params_json(c.parameters, p.parameters)},
                              {"stage", p.stage},
                              {"training_chi_square", num(p.training_chi_square)},
                              {"n_points", p.n_points},
                              {"runs", p.runs}});
        json gains = json::array();
        for (const CaseGain& g : c.gains)
            gains.push_back({{"case", g.case_name},
                             {"held_out", g.held_out},
                             {"fines_ratio",
                              g.has_fines_ratio ? json{{"rmse_before", num(g.rmse_before)},
                                                       {"nrmse_before", num(g.nrmse_before)},
                                                       {"rmse_after", num(g.rmse_after)},
                                                       {"nrmse_after", num(g.nrmse_after)}}
                                                : json(nullptr)},
                             {"flow_rate_relative_error",
                              g.has_flow_rate ? json{{"before", num(g.flow_relative_error_before)},
                                                     {"after", num(g.flow_relative_error_after)}}
                                              : json(nullptr)},
                             {"chi_square_before", num(g.chi_square_before)},
                             {"chi_square_after", num(g.chi_square_after)}});
        cands.push_back({{"name", c.name},
                         {"title", c.title},
                         {"rank", c.rank},
                         {"evaluated", c.evaluated},
                         {"note", c.note},
                         {"parameters", params},
                         {"baseline_parameters", c.baseline_parameters ? params_json(c.parameters, *c.baseline_parameters) : json(nullptr)},
                         {"fitted", c.evaluated ? params_json(c.parameters, c.fitted) : json(nullptr)},
                         {"probes", probes},
                         {"held_out_baseline", score_json(c.held_out_baseline)},
                         {"held_out", score_json(c.held_out_score)},
                         {"improvement", num(c.improvement)},
                         {"improvement_noise", num(c.improvement_noise)},
                         {"improvement_z", num(c.improvement_z)},
                         {"significant", c.significant},
                         {"explained_fraction", num(c.explained_fraction)},
                         {"explains", c.explains},
                         {"runs", c.runs},
                         {"gains", gains},
                         {"fitted_comparison", c.fitted_comparison ? to_json(*c.fitted_comparison) : json(nullptr)}});
    }
    return {{"verdict", verdict_name(r.verdict)},
            {"causes", r.causes},
            {"summary", r.summary},
            {"training_cases", r.training_cases},
            {"held_out_cases", r.held_out_cases},
            {"baseline", to_json(r.baseline)},
            {"candidates", cands},
            {"best_vs_second_z", num(r.best_vs_second_z)},
            {"runs", r.runs},
            {"wall_seconds", num(r.wall_seconds)},
            {"options", r.options},
            {"warnings", r.warnings}};
}

std::string to_text(const DiagnosisReport& r) {
    std::ostringstream out;
    out << "DIAGNOSIS: ";
    switch (r.verdict) {
        case Verdict::no_significant_discrepancy: out << "no significant discrepancy"; break;
        case Verdict::unexplained: out << "significant discrepancy, not explained by any candidate"; break;
        case Verdict::cause_named: out << "cause: " << r.causes.front(); break;
        case Verdict::cannot_tell_apart: out << "cannot tell apart: " << r.causes[0] << " or " << r.causes[1]; break;
    }
    out << "\n" << r.summary << "\n\n";
    out << "Training cases:";
    for (const std::string& n : r.training_cases) out << " " << n;
    out << "; held-out cases:";
    for (const std::string& n : r.held_out_cases) out << " " << n;
    out << "\n\nWHAT THE BASELINE GETS WRONG\n" << to_text(r.baseline) << "\n";
    out << "CANDIDATES (ranked by held-out improvement = baseline AIC - candidate AIC, AIC = chi2 + 2 k)\n";
    for (const CandidateResult& c : r.candidates) {
        if (!c.evaluated) {
            out << "  -  " << c.name << " (" << c.title << "): not evaluated: " << c.note << "\n";
            continue;
        }
        out << "  " << c.rank << ". " << c.name << " (" << c.title << "): "
            << (c.explains ? "EXPLAINS THE DISCREPANCY" : c.significant ? "significant, partial" : "not significant")
            << "\n     fitted " << params_text(c.parameters, c.fitted);
        if (c.baseline_parameters) out << " (baseline " << params_text(c.parameters, *c.baseline_parameters) << ")";
        out << "\n     held-out chi2 " << fixed(c.held_out_baseline.chi_square, 1) << " -> " << fixed(c.held_out_score.chi_square, 1)
            << " over " << c.held_out_score.n_points << " points, k = " << c.held_out_score.n_parameters << ": improvement "
            << fixed(c.improvement, 1) << ", noise " << fixed(c.improvement_noise, 1) << ", z " << fixed(c.improvement_z, 1)
            << ", explains " << (std::isfinite(c.explained_fraction) ? fixed(100.0 * c.explained_fraction, 0) + " %" : "n/a")
            << " of the excess; " << c.runs << " runs\n     " << c.note << "\n";
        for (const CaseGain& g : c.gains) {
            out << "     " << (g.held_out ? "held-out " : "training ") << g.case_name << ":";
            if (g.has_fines_ratio)
                out << " fines-ratio RMSE " << fixed(g.rmse_before, 3) << " -> " << fixed(g.rmse_after, 3) << ", NRMSE "
                    << fixed(g.nrmse_before, 3) << " -> " << fixed(g.nrmse_after, 3) << ";";
            if (g.has_flow_rate)
                out << " flow-rate error " << percent(g.flow_relative_error_before) << " -> " << percent(g.flow_relative_error_after)
                    << ";";
            out << " chi2 " << fixed(g.chi_square_before, 1) << " -> " << fixed(g.chi_square_after, 1) << "\n";
        }
        out << "     probes (training chi2):";
        for (const FitProbe& p : c.probes) out << " [" << params_text(c.parameters, p.parameters) << ": " << fixed(p.training_chi_square, 1) << "]";
        out << "\n";
    }
    out << "\nRuns: " << r.runs << ", wall " << fixed(r.wall_seconds, 0) << " s\n";
    for (const std::string& w : r.warnings) out << "warning: " << w << "\n";
    return out.str();
}

std::map<std::string, std::string> diagnosis_plots(const DiagnosisReport& r) {
    std::map<std::string, std::string> plots;
    const CandidateResult* cause = nullptr;
    if (!r.causes.empty())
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
