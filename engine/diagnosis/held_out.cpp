#include "diagnosis/held_out.hpp"

#include <cmath>
#include <iterator>
#include <limits>
#include <set>

#include "diagnosis/verdict.hpp"

namespace granary::diagnosis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

std::map<std::string, ScoredPoints> score_held_out(std::vector<CandidateState>& states, const CaseSplit& split,
                                                   const analysis::MeasuredDataset& measured, const Baseline& baseline,
                                                   const DiagnosisOptions& opt, StageRunner& stages) {
    std::vector<CandidateState*> to_hold;
    std::vector<SiloCase> held_cases;
    for (CandidateState& s : states) {
        for (const Evaluation& ev : s.evals) s.res.probes.push_back({ev.params, ev.stage, ev.chi, ev.n_points, static_cast<int>(ev.results.size())});
        const Evaluation& best = s.evals[s.best];
        s.res.fitted = best.params;
        const std::size_t k = s.effect->parameters.size();
        s.res.held_out_baseline = {baseline.held_out.chi_square(), baseline.held_out.residual.size(), 0, baseline.held_out.chi_square()};
        if (!std::isfinite(best.chi)) {
            s.res.evaluated = true;
            s.res.note = "every probe failed to produce the measured quantities";
            s.res.held_out_score = {kInf, baseline.held_out.residual.size(), k, kInf};
            s.res.improvement = -kInf;
            continue;
        }
        if (best.stage == "baseline" || !(best.chi < baseline.training.chi_square())) {
            s.res.evaluated = true;
            s.res.note = "no probe fitted the training cases better than the baseline values";
            s.res.held_out_score = {s.res.held_out_baseline.chi_square, baseline.held_out.residual.size(), k,
                                    s.res.held_out_baseline.chi_square + 2.0 * k};
            s.res.improvement = -2.0 * k;
            continue;
        }
        to_hold.push_back(&s);
        const std::vector<SiloCase> cs = replicate(applied(*s.effect, split.held_out, best.params), opt.fit_replicates, opt.seed);
        held_cases.insert(held_cases.end(), cs.begin(), cs.end());
    }
    stages.runs_planned = stages.runs_done + static_cast<int>(held_cases.size());
    std::vector<SiloResult> held_results =
        stages.run(held_cases, "held_out", "fitted candidates on " + std::to_string(split.held_out.size()) + " held-out cases");
    std::map<std::string, ScoredPoints> all_points;   // every matched case, at the fitted parameters
    std::set<std::string> all_names = split.training_names;
    all_names.insert(split.held_out_names.begin(), split.held_out_names.end());
    std::size_t at = 0;
    for (CandidateState* s : to_hold) {
        const std::size_t n = split.held_out.size() * static_cast<std::size_t>(opt.fit_replicates);
        std::vector<SiloResult> mine(std::make_move_iterator(held_results.begin() + at),
                                     std::make_move_iterator(held_results.begin() + at + n));
        at += n;
        s->res.runs += static_cast<int>(n);
        Evaluation& best = s->evals[s->best];
        const std::size_t k = s->effect->parameters.size();
        const ModelComparison hc = compare_with_measured(split.held_out, mine, measured, baseline.candidate_options);
        const ScoredPoints p = scored_points(hc, *baseline.comparison, split.held_out_names, opt.compare.robust_k);
        s->res.evaluated = true;
        s->res.held_out_score = {p.chi_square(), p.residual.size(), k, p.chi_square() + 2.0 * k};
        s->res.improvement = s->res.held_out_baseline.aic - s->res.held_out_score.aic;
        const Difference d = chi_square_difference(baseline.held_out, p);
        s->res.improvement_noise = d.noise;
        s->res.improvement_z = d.noise > 0 ? d.delta / d.noise : kNaN;
        judge(s->res, p, opt);
        // All cases at the fitted parameters: the training runs of the fitted point + the held-out runs.
        std::vector<SiloResult> all = best.results;
        all.insert(all.end(), mine.begin(), mine.end());
        ModelComparison fc = compare_with_measured(split.matched, all, measured, baseline.candidate_options);
        fc.label = s->res.name;
        all_points[s->res.name] = scored_points(fc, *baseline.comparison, all_names, opt.compare.robust_k);
        for (const CaseComparison& before : baseline.paired.cases) {
            const CaseComparison* after = find_case(&fc, before.case_name);
            if (!after) continue;
            CaseGain g;
            g.case_name = before.case_name;
            g.held_out = split.held_out_names.count(before.case_name) > 0;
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
    return all_points;
}

}  // namespace granary::diagnosis
