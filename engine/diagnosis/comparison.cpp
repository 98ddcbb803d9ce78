#include "diagnosis/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "analysis/data_error.hpp"
#include "analysis/estimated_spread.hpp"
#include "analysis/fit.hpp"
#include "diagnosis/options.hpp"

namespace granary::diagnosis {

using namespace silo;
using analysis::Curve;
using analysis::MeasuredCase;
using analysis::MeasuredDataset;
using analysis::MeasuredSeries;
using analysis::Quantity;

std::vector<SiloCase> unique_cases(const std::vector<SiloCase>& cases) {
    std::vector<SiloCase> out;
    std::set<std::string> seen;
    for (const SiloCase& c : cases)
        if (seen.insert(c.name).second) out.push_back(c);
    return out;
}

const MeasuredCase* measured_mixture(const MeasuredDataset& measured, const SiloCase& c, double tol) {
    if (c.species.size() < 2 || c.diameter_ratio <= 1.0) return nullptr;   // measured mixtures are binary
    try {
        return analysis::match_case(measured, c.diameter_ratio, c.fines_fraction, tol);
    } catch (const analysis::DataError& e) {
        throw DiagnosisError("measured", "case " + c.name + ": " + e.what());
    }
}

const CaseComparison* find_case(const ModelComparison* mc, const std::string& name) {
    if (!mc) return nullptr;
    for (const CaseComparison& c : mc->cases)
        if (c.case_name == name) return &c;
    return nullptr;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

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
    analysis::ReplicateStats flow, poro;
};

void finish_curve(CurveComparison& cv, int runs, double z, double robust_k, bool scored) {
    const double f = cv.evidence_fraction;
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
        const double c = analysis::spread_mean_inflation(cv.spread_dof[i]);
        cv.measured_noise[i] = cv.measured_err.empty() ? std::sqrt(c) * one_sample : cv.measured_err[i];
        cv.sigma[i] = std::sqrt(c * s * s / std::max(runs, 1) + cv.measured_noise[i] * cv.measured_noise[i]);
        var += f * 2.0 * analysis::spread_variance_factor(cv.spread_dof[i]);
        cv.residual[i] = cv.simulated_mean[i] - cv.measured[i];
        if (!std::isfinite(cv.sigma[i]) || !(cv.sigma[i] > 0) || !std::isfinite(cv.residual[i])) {
            finite = false;
            continue;
        }
        sum_sigma2 += cv.sigma[i] * cv.sigma[i];
        chi += f * analysis::robust_square(cv.residual[i] / cv.sigma[i], robust_k);
    }
    try {
        cv.error = analysis::curve_error(Curve{cv.x, cv.simulated_mean}, Curve{cv.x, cv.measured});
    } catch (const analysis::DataError&) {
        cv.error = {kNaN, kNaN, n};
    }
    cv.noise_rmse = finite && n ? std::sqrt(sum_sigma2 / n) : kNaN;
    cv.chi_square = finite && scored ? chi : kNaN;
    cv.chi_square_threshold = analysis::scaled_chi_square_quantile(f * static_cast<double>(n), var, z);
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
        const analysis::ReplicateStats mo = analysis::replicate_stats(at);
        cv.simulated_mean[i] = mo.mean;
        var[i] = mo.variance;
    }
    return true;
}

// Mass share of the samples each measured x is read from, mean over the runs: a run's value at x
// interpolates its samples k-1 and k around x (x_{k-1} < x <= x_k) with weight t on k, so its
// share there is (1 - t) d_{k-1} + t d_k, d_k = x_k - x_{k-1} (x_{-1} = 0); clamped to the
// first or last sample outside them.
std::vector<double> mass_share_at(const std::vector<double>& x, const std::vector<Curve>& curves) {
    std::vector<double> share(x.size(), 0.0);
    for (const Curve& c : curves) {
        const std::size_t m = c.x.size();
        const auto step = [&](std::size_t k) { return c.x[k] - (k ? c.x[k - 1] : 0.0); };
        for (std::size_t i = 0; i < x.size(); ++i) {
            const std::size_t k = static_cast<std::size_t>(std::lower_bound(c.x.begin(), c.x.end(), x[i]) - c.x.begin());
            double d;
            if (k == 0) d = step(0);
            else if (k >= m) d = step(m - 1);
            else {
                const double t = (x[i] - c.x[k - 1]) / (c.x[k] - c.x[k - 1]);
                d = (1.0 - t) * step(k - 1) + t * step(k);
            }
            share[i] += d / static_cast<double>(curves.size());
        }
    }
    return share;
}

// Region of M/M0 a point belongs to: 0 early (<= early_end), 1 middle, 2 final (> final_start).
int region_of(double x, const CompareOptions& o) { return x <= o.early_end ? 0 : (x <= o.final_start ? 1 : 2); }

// Each run's raw samples minus the mean of the other runs' curves at the sample's M/M0:
// deviation[r][k] belongs to curves[r].x[k] (2 runs at least).
std::vector<std::vector<double>> leave_one_out_deviations(const std::vector<Curve>& curves) {
    const std::size_t runs = curves.size();
    std::vector<std::vector<double>> out(runs);
    for (std::size_t r = 0; r < runs; ++r)
        for (std::size_t k = 0; k < curves[r].x.size(); ++k) {
            const double at = curves[r].x[k];
            double others = 0.0;
            for (std::size_t q = 0; q < runs; ++q)
                if (q != r) others += analysis::interpolate(curves[q], at);
            out[r].push_back(curves[r].y[k] - others / static_cast<double>(runs - 1));
        }
    return out;
}

// Leave-one-out scatter of the runs' raw samples. A sample's deviation from the mean of the other
// R - 1 runs' curves has variance s^2 + s_c^2 / (R - 1), with s_c^2 (interpolated curves) between
// s^2 / 2 and s^2: divided by 1 + 0.75 / (R - 1). A deviation counts for the measured point(s)
// nearest in M/M0 (all of them on a tie) and for its region; a point's variance is half its own,
// half its region's (its own alone rests on about R deviations).
std::vector<double> sample_variance(const std::vector<double>& x, const std::vector<Curve>& curves,
                                    const std::vector<std::vector<double>>& deviations, const CompareOptions& o,
                                    std::vector<double>& dof) {
    const std::size_t n = x.size(), runs = curves.size();
    std::vector<double> sum(n, 0.0), region_sum(3, 0.0);
    std::vector<int> count(n, 0), region_count(3, 0);
    for (std::size_t r = 0; r < runs; ++r)
        for (std::size_t k = 0; k < curves[r].x.size(); ++k) {
            const double at = curves[r].x[k];
            const double e = deviations[r][k];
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
        dof[i] = count[i] ? analysis::combined_dof(per * count[i], region_dof) : region_dof;
    }
    return v;
}

// Lag-1 autocorrelation of the leave-one-out deviations along each run's samples, each deviation
// standardised by its region's rms (the final samples scatter more): mean of e_k e_{k+1} over the
// neighbouring pairs / mean of e_k^2, pooled over the runs. NaN with fewer than 2 pairs.
double lag1_autocorrelation(const std::vector<Curve>& curves, const std::vector<std::vector<double>>& deviations,
                            const CompareOptions& o) {
    std::vector<double> region_sum(3, 0.0);
    std::vector<int> region_count(3, 0);
    for (std::size_t r = 0; r < curves.size(); ++r)
        for (std::size_t k = 0; k < deviations[r].size(); ++k) {
            region_sum[region_of(curves[r].x[k], o)] += deviations[r][k] * deviations[r][k];
            ++region_count[region_of(curves[r].x[k], o)];
        }
    double lagged = 0.0, square = 0.0;
    int pairs = 0, samples = 0;
    for (std::size_t r = 0; r < curves.size(); ++r) {
        std::vector<double> z;
        for (std::size_t k = 0; k < deviations[r].size(); ++k) {
            const int g = region_of(curves[r].x[k], o);
            const double rms = std::sqrt(region_sum[g] / region_count[g]);
            z.push_back(rms > 0 ? deviations[r][k] / rms : 0.0);
        }
        for (std::size_t k = 0; k < z.size(); ++k) {
            square += z[k] * z[k];
            ++samples;
            if (k + 1 < z.size()) {
                lagged += z[k] * z[k + 1];
                ++pairs;
            }
        }
    }
    if (pairs < 2 || !(square > 0)) return kNaN;
    return (lagged / pairs) / (square / samples);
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
        cv.residual_autocorrelation = ref->fines_ratio->residual_autocorrelation;
    } else if (runs >= 2) {
        for (double v : pooled_curve_variance(cv.x, var, o)) cv.replicate_std.push_back(std::max(std::sqrt(v), o.min_fines_ratio_std));
        const std::vector<std::vector<double>> deviations = leave_one_out_deviations(curves);
        for (double v : sample_variance(cv.x, curves, deviations, o, cv.spread_dof))
            cv.sample_std.push_back(std::max(std::sqrt(v), o.min_fines_ratio_std));
        cv.residual_autocorrelation = lag1_autocorrelation(curves, deviations, o);
    } else {
        cv.replicate_std.assign(cv.x.size(), kNaN);
        w.cc.notes.push_back("fines_ratio: one run, no replicate spread; not scored");
    }
    if (o.count_correlated_samples && std::isfinite(cv.residual_autocorrelation))
        cv.evidence_fraction = evidence_fraction(cv.residual_autocorrelation);
    finish_curve(cv, runs, o.discrepancy_z, o.robust_k, true);
    cv.mass_share = mass_share_at(cv.x, curves);
    cv.weighted = mass_weighted_error(cv, cv.mass_share, o.near_empty_fraction);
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
        const analysis::ReplicateStats& mo = flow ? w.flow : w.poro;
        if (mo.n < 2 || !std::isfinite(mo.variance)) continue;
        pooled += flow ? mo.variance / (mo.mean * mo.mean) : mo.variance;
        ++pooled_n;
        pooled_dof += static_cast<int>(mo.n) - 1;
    }
    if (pooled_n) pooled /= pooled_n;
    for (CaseWork& w : work) {
        const analysis::ReplicateStats& mo = flow ? w.flow : w.poro;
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
        sc.simulated_runs = static_cast<int>(mo.n);
        double s = kNaN;
        const CaseComparison* ref = find_case(o.spread_from, w.cc.case_name);
        const ScalarComparison* rs = ref ? (flow ? &ref->flow_rate : &ref->porosity) : nullptr;
        double dof = kInf;
        if (rs && rs->present && std::isfinite(rs->replicate_std)) {
            s = rs->replicate_std;
            dof = rs->spread_dof;
        } else if (pooled_n) {
            const double pool_var = flow ? pooled * mo.mean * mo.mean : pooled;
            const bool own_known = std::isfinite(mo.variance);
            s = std::sqrt(0.5 * ((own_known ? mo.variance : pool_var) + pool_var));
            s = std::max(s, flow ? o.min_flow_relative_std * mo.mean : o.min_porosity_std);
            dof = own_known ? analysis::combined_dof(static_cast<double>(mo.n) - 1.0, pooled_dof) : pooled_dof;
        }
        const double c = analysis::spread_mean_inflation(dof);
        sc.replicate_std = s;
        sc.spread_dof = dof;
        sc.measured_noise = ms.err ? *ms.err : std::max(std::sqrt(c) * s / std::sqrt(static_cast<double>(ms.n)), ms.scatter_se);
        sc.sigma = std::sqrt(c * s * s / static_cast<double>(mo.n) + sc.measured_noise * sc.measured_noise);
        sc.residual = sc.simulated_mean - sc.measured;
        sc.relative_error = sc.measured != 0 ? sc.residual / sc.measured : kNaN;
        sc.z = std::isfinite(sc.sigma) && sc.sigma > 0 ? sc.residual / sc.sigma : kNaN;
        sc.significant = std::isfinite(sc.z) && std::abs(sc.z) > 2.0;
        if (!std::isfinite(sc.z)) w.cc.notes.push_back(std::string(what) + ": no replicate spread; not scored");
    }
}

void summarise(ModelComparison& mc, const CompareOptions& o) {
    double sum_r2 = 0.0, sum_y = 0.0, sum_sigma2 = 0.0, sum_w = 0.0, sum_wr2 = 0.0;
    std::size_t n_fr = 0;
    mc.fines_ratio_weighted_points = mc.fines_ratio_near_empty = 0;
    double sum_rel2 = 0.0, var = 0.0;
    mc.chi_square = 0.0;
    mc.n_points = 0;
    mc.effective_points = 0.0;
    for (CaseComparison& cc : mc.cases) {
        cc.chi_square = 0.0;
        cc.n_points = 0;
        cc.effective_points = 0.0;
        if (cc.fines_ratio) {
            const CurveComparison& f = *cc.fines_ratio;
            for (std::size_t i = 0; i < f.x.size(); ++i) {
                sum_r2 += f.residual[i] * f.residual[i];
                sum_y += f.measured[i];
                sum_sigma2 += f.sigma[i] * f.sigma[i];
                ++n_fr;
            }
            if (std::isfinite(f.weighted.rmse)) {
                sum_w += f.weighted.kept_share;
                sum_wr2 += f.weighted.kept_share * f.weighted.rmse * f.weighted.rmse;
            }
            mc.fines_ratio_weighted_points += f.weighted.n_points;
            mc.fines_ratio_near_empty += f.weighted.near_empty.size();
            if (scored(f)) {
                cc.chi_square += f.chi_square;
                cc.n_points += f.x.size();
                cc.effective_points += f.evidence_fraction * static_cast<double>(f.x.size());
                for (double nu : f.spread_dof) var += f.evidence_fraction * 2.0 * analysis::spread_variance_factor(nu);
            }
        }
        for (const ScalarComparison* s : {&cc.flow_rate, &cc.porosity})
            if (scored(*s)) {
                cc.chi_square += s->z * s->z;
                ++cc.n_points;
                cc.effective_points += 1.0;
                var += 2.0 * analysis::spread_variance_factor(s->spread_dof);
            }
        if (cc.flow_rate.present && std::isfinite(cc.flow_rate.relative_error)) {
            sum_rel2 += cc.flow_rate.relative_error * cc.flow_rate.relative_error;
            ++mc.flow_rate_cases;
        }
        mc.chi_square += cc.chi_square;
        mc.n_points += cc.n_points;
        mc.effective_points += cc.effective_points;
    }
    mc.fines_ratio_overall.n_points = n_fr;
    mc.fines_ratio_overall.rmse = n_fr ? std::sqrt(sum_r2 / n_fr) : kNaN;
    mc.fines_ratio_overall.nrmse = n_fr && sum_y != 0 ? mc.fines_ratio_overall.rmse / (sum_y / n_fr) : kNaN;
    mc.fines_ratio_weighted_rmse = sum_w > 0 ? std::sqrt(sum_wr2 / sum_w) : kNaN;
    mc.fines_ratio_noise_rmse = n_fr ? std::sqrt(sum_sigma2 / n_fr) : kNaN;
    mc.flow_rate_rms_relative_error = mc.flow_rate_cases ? std::sqrt(sum_rel2 / mc.flow_rate_cases) : kNaN;
    mc.chi_square_threshold = analysis::scaled_chi_square_quantile(mc.effective_points, var, o.discrepancy_z);
    mc.discrepancy_significant = mc.n_points > 0 && mc.chi_square > mc.chi_square_threshold;
    mc.misfit = mc.effective_points > 0 ? mc.chi_square / mc.effective_points : kNaN;
}

// Mean and spread of a case's values; n = 0 when no run gave one.
analysis::ReplicateStats replicate_stats_of(const std::vector<double>& values) {
    return values.empty() ? analysis::ReplicateStats{} : analysis::replicate_stats(values);
}

}  // namespace

double evidence_fraction(double rho) {
    const double r = std::clamp(rho, 0.0, 0.9);
    return (1.0 - r) / (1.0 + r);
}

MassWeightedError mass_weighted_error(const CurveComparison& c, const std::vector<double>& share, double near_empty_fraction) {
    if (share.size() != c.x.size() || c.residual.size() != c.x.size())
        throw std::invalid_argument("mass_weighted_error: " + std::to_string(share.size()) + " mass shares for " +
                                    std::to_string(c.x.size()) + " points");
    MassWeightedError e;
    std::vector<double> sorted(share);
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    e.median_share = n == 0 ? kNaN : (n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]));
    const double cut = near_empty_fraction * e.median_share;
    double sum_wr2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(c.residual[i])) continue;
        if (share[i] < cut) {
            e.near_empty.push_back({c.x[i], share[i], c.measured[i], c.simulated_mean[i], c.residual[i]});
            continue;
        }
        sum_wr2 += share[i] * c.residual[i] * c.residual[i];
        e.kept_share += share[i];
        ++e.n_points;
    }
    e.rmse = e.kept_share > 0 ? std::sqrt(sum_wr2 / e.kept_share) : kNaN;
    return e;
}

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
        const MeasuredCase* m = measured_mixture(measured, c, o.match_tolerance);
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
        w.flow = replicate_stats_of(flows);
        w.poro = replicate_stats_of(poros);
    }
    finish_scalars(work, true, o);
    finish_scalars(work, false, o);
    for (CaseWork& w : work) mc.cases.push_back(std::move(w.cc));
    summarise(mc, o);
    if (mc.n_points == 0) mc.notes.push_back("nothing could be scored (no replicate spread, or no data in common)");
    return mc;
}

}  // namespace granary::diagnosis
