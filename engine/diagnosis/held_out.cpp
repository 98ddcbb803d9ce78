#include "diagnosis/held_out.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>

#include "diagnosis/verdict.hpp"

namespace granary::diagnosis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Whether the fit found a point worth holding out: finite and better than the baseline on training.
bool beats_baseline_on_training(const CandidateState& s, const Baseline& baseline) {
    const Evaluation& best = s.evals[s.best];
    return std::isfinite(best.chi) && best.stage != "baseline" && best.chi < baseline.training.chi_square();
}
}  // namespace

CaseGain case_gain(const CaseComparison& before, const CaseComparison& after, double near_empty_fraction) {
    CaseGain g;
    g.case_name = before.case_name;
    const CurveComparison* fb = before.fines_ratio ? &*before.fines_ratio : nullptr;
    const CurveComparison* fa = after.fines_ratio ? &*after.fines_ratio : nullptr;
    if (fb && fa && fb->x.size() == fa->x.size() && fb->mass_share.size() == fb->x.size() &&
        fa->mass_share.size() == fa->x.size()) {
        g.has_fines_ratio = true;
        std::vector<double> share(fb->x.size());
        for (std::size_t i = 0; i < share.size(); ++i) share[i] = std::min(fb->mass_share[i], fa->mass_share[i]);
        const MassWeightedError eb = mass_weighted_error(*fb, share, near_empty_fraction);
        const MassWeightedError ea = mass_weighted_error(*fa, share, near_empty_fraction);
        g.weighted_rmse_before = eb.rmse;
        g.weighted_rmse_after = ea.rmse;
        g.weighted_points = std::min(eb.n_points, ea.n_points);
        const double cut = near_empty_fraction * eb.median_share;
        for (std::size_t i = 0; i < share.size(); ++i)
            if (share[i] < cut) g.near_empty.push_back({fb->x[i], share[i], fb->measured[i], fb->residual[i], fa->residual[i]});
        g.rmse_before = fb->error.rmse;
        g.nrmse_before = fb->error.nrmse;
        g.rmse_after = fa->error.rmse;
        g.nrmse_after = fa->error.nrmse;
    }
    if (before.flow_rate.present && after.flow_rate.present) {
        g.has_flow_rate = true;
        g.flow_relative_error_before = before.flow_rate.relative_error;
        g.flow_relative_error_after = after.flow_rate.relative_error;
    }
    g.chi_square_before = before.chi_square;
    g.chi_square_after = after.chi_square;
    g.n_points = before.n_points;
    g.misfit_before = before.effective_points > 0 ? before.chi_square / before.effective_points : kNaN;
    g.misfit_after = after.effective_points > 0 ? after.chi_square / after.effective_points : kNaN;
    return g;
}

void run_held_out(std::vector<CandidateState>& states, const CaseSplit& split, const Baseline& baseline,
                  const DiagnosisOptions& opt, StageRunner& stages, const std::string& stage) {
    std::vector<CandidateState*> to_hold;
    std::vector<SiloCase> held_cases;
    for (CandidateState& s : states) {
        for (const Evaluation& ev : s.evals) s.res.probes.push_back({ev.params, ev.stage, ev.chi, ev.n_points, static_cast<int>(ev.results.size())});
        const Evaluation& best = s.evals[s.best];
        s.res.fitted = best.params;
        if (!best.results.empty())
            s.fitted_training = by_replicate(best.results, split.training.size(), static_cast<std::size_t>(opt.fit_replicates));
        if (!beats_baseline_on_training(s, baseline)) continue;
        to_hold.push_back(&s);
        const std::vector<SiloCase> cs = replicate(applied(*s.effect, split.held_out, best.params), opt.fit_replicates, opt.seed);
        held_cases.insert(held_cases.end(), cs.begin(), cs.end());
    }
    stages.runs_planned = stages.runs_done + static_cast<int>(held_cases.size());
    const std::vector<SiloResult> held_results =
        stages.run(held_cases, stage, "fitted candidates on " + std::to_string(split.held_out.size()) + " held-out cases");
    std::size_t at = 0;
    for (CandidateState* s : to_hold) {
        const std::size_t n = split.held_out.size() * static_cast<std::size_t>(opt.fit_replicates);
        const std::vector<SiloResult> mine(held_results.begin() + at, held_results.begin() + at + n);
        at += n;
        s->res.runs += static_cast<int>(n);
        s->fitted_held_out = by_replicate(mine, split.held_out.size(), static_cast<std::size_t>(opt.fit_replicates));
    }
}

std::map<std::string, ScoredPoints> score_held_out(std::vector<CandidateState>& states, const CaseSplit& split,
                                                   const analysis::MeasuredDataset& measured, const Baseline& baseline,
                                                   const DiagnosisOptions& opt) {
    std::map<std::string, ScoredPoints> all_points;   // every matched case, at the fitted parameters
    std::set<std::string> all_names = split.training_names;
    all_names.insert(split.held_out_names.begin(), split.held_out_names.end());
    for (CandidateState& s : states) {
        const Evaluation& best = s.evals[s.best];
        const std::size_t k = s.effect->parameters.size();
        s.res.held_out_baseline = {baseline.held_out.chi_square(), baseline.held_out.residual.size(), 0, baseline.held_out.chi_square()};
        s.res.gains.clear();
        s.res.fitted_comparison.reset();
        if (!std::isfinite(best.chi)) {
            s.res.evaluated = true;
            s.res.note = "every probe failed to produce the measured quantities";
            s.res.held_out_score = {kInf, baseline.held_out.residual.size(), k, kInf};
            s.res.improvement = -kInf;
            continue;
        }
        if (s.fitted_held_out.empty()) {
            s.res.evaluated = true;
            s.res.note = "no probe fitted the training cases better than the baseline values";
            s.res.held_out_score = {s.res.held_out_baseline.chi_square, baseline.held_out.residual.size(), k,
                                    s.res.held_out_baseline.chi_square + 2.0 * k};
            s.res.improvement = -2.0 * k;
            continue;
        }
        // Paired with the baseline runs of the same seeds: the fit's replicates share the
        // baseline's precomputed points; more replicates, the baseline's first as many.
        const std::size_t R = s.fitted_held_out.size();
        const bool fit_pairing = static_cast<int>(R) == opt.fit_replicates;
        const ModelComparison paired = fit_pairing ? ModelComparison{} : paired_baseline(baseline, split, measured, R);
        const ModelComparison& paired_cases = fit_pairing ? baseline.paired : paired;
        const ScoredPoints paired_held =
            fit_pairing ? baseline.held_out : scored_points(paired, *baseline.comparison, split.held_out_names, opt.compare.robust_k);
        s.res.held_out_baseline = {paired_held.chi_square(), paired_held.residual.size(), 0, paired_held.chi_square()};

        const ModelComparison hc =
            compare_with_measured(split.held_out, case_major(s.fitted_held_out, R), measured, baseline.candidate_options);
        const ScoredPoints p = scored_points(hc, *baseline.comparison, split.held_out_names, opt.compare.robust_k);
        s.res.evaluated = true;
        s.res.held_out_score = {p.chi_square(), p.residual.size(), k, p.chi_square() + 2.0 * k};
        s.res.improvement = s.res.held_out_baseline.aic - s.res.held_out_score.aic;
        const Difference d = chi_square_difference(paired_held, p);
        s.res.improvement_noise = d.noise;
        s.res.improvement_z = d.noise > 0 ? d.delta / d.noise : kNaN;
        judge(s.res, p, opt);
        // All cases at the fitted parameters: the training runs of the fitted point + the held-out runs.
        std::vector<SiloResult> all = case_major(s.fitted_training, s.fitted_training.size());
        const std::vector<SiloResult> held = case_major(s.fitted_held_out, R);
        all.insert(all.end(), held.begin(), held.end());
        ModelComparison fc = compare_with_measured(split.matched, all, measured, baseline.candidate_options);
        fc.label = s.res.name;
        all_points[s.res.name] = scored_points(fc, *baseline.comparison, all_names, opt.compare.robust_k);
        for (const CaseComparison& before : paired_cases.cases) {
            const CaseComparison* after = find_case(&fc, before.case_name);
            if (!after) continue;
            CaseGain g = case_gain(before, *after, opt.compare.near_empty_fraction);
            g.held_out = split.held_out_names.count(before.case_name) > 0;
            s.res.gains.push_back(g);
        }
        s.res.fitted_comparison = std::move(fc);
    }
    return all_points;
}

}  // namespace granary::diagnosis
