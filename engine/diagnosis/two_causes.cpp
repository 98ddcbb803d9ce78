#include "diagnosis/two_causes.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "diagnosis/text_format.hpp"

namespace granary::diagnosis {

namespace {

CandidateState& state_named(std::vector<CandidateState>& states, const std::string& name) {
    for (CandidateState& s : states)
        if (s.res.name == name) return s;
    throw std::logic_error("no candidate state " + name);
}

// The fitted values half-way back to the baseline's, for a nested candidate.
std::optional<std::vector<double>> half_way_back(const CandidateResult& c) {
    if (!c.baseline_parameters) return std::nullopt;
    std::vector<double> v = c.fitted;
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.5 * (v[i] + (*c.baseline_parameters)[i]);
    return v;
}

std::vector<double> joined(const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> v = a;
    v.insert(v.end(), b.begin(), b.end());
    return v;
}

// The points the pair starts from on the training cases (see the header).
std::vector<std::vector<double>> start_points(const CandidateResult& a, const CandidateResult& b) {
    std::vector<std::vector<double>> points{joined(a.fitted, b.fitted)};
    if (const auto ha = half_way_back(a)) points.push_back(joined(*ha, b.fitted));
    return points;
}

// "Baseline chi2 ... (threshold ...). ", the summary's first sentence, and its " Marginal: ..." notes.
std::string baseline_sentence(const std::string& summary) {
    const std::size_t end = summary.find("). ");
    return end == std::string::npos ? std::string() : summary.substr(0, end + 3);
}
std::string marginal_notes(const std::string& summary) {
    const std::size_t at = summary.find(" Marginal: ");
    return at == std::string::npos ? std::string() : summary.substr(at);
}

// The pair's AIC gain over the best candidate alone, over every case, / its noise (NaN without both).
double pair_vs_best(const SequentialContext& ctx, std::vector<CandidateState>& pair, const std::string& best) {
    const std::map<std::string, ScoredPoints> p = score_held_out(pair, ctx.split, ctx.measured, ctx.baseline, ctx.opt);
    const std::map<std::string, ScoredPoints> singles = score_held_out(ctx.states, ctx.split, ctx.measured, ctx.baseline, ctx.opt);
    const CandidateResult& r = pair.front().res;
    if (!p.count(r.name) || !singles.count(best)) return std::numeric_limits<double>::quiet_NaN();
    const Difference d = chi_square_difference(singles.at(best), p.at(r.name));
    const double extra = static_cast<double>(r.parameters.size()) - static_cast<double>(state_named(ctx.states, best).res.parameters.size());
    return d.noise > 0 ? (d.delta - 2.0 * extra) / d.noise : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

void try_two_causes(const SequentialContext& ctx, DiagnosisReport& report) {
    const DiagnosisOptions& opt = ctx.opt;
    if (!opt.two_causes || !report.baseline.discrepancy_significant) return;
    // The best candidate (report.candidates is ranked), if it beats noise, and its partner: of
    // the others, the one whose own fit gained most on the training cases. Not the second best on
    // the held-out cases: there the best's effect, still missing, can hide the other's gain.
    const CandidateResult* first = report.candidates.empty() ? nullptr : &report.candidates.front();
    if (!first || !first->evaluated || !first->significant) return;
    const CandidateState* partner = nullptr;
    double partner_gain = 0.0;
    for (const CandidateState& s : ctx.states) {
        if (s.res.name == first->name || s.best < 0) continue;
        const double gain = ctx.baseline.training.chi_square() - s.evals[s.best].chi;
        if (std::isfinite(gain) && gain > partner_gain) partner = &s, partner_gain = gain;
    }
    if (!partner) return;
    const CandidateResult best = *first;
    const CandidateResult other = partner->res;
    const CandidateEffect effect = combined_effect(*state_named(ctx.states, best.name).effect, *partner->effect);

    const std::vector<std::vector<double>> points = start_points(best, other);
    std::vector<std::size_t> partner_parameters;
    for (std::size_t j = 0; j < other.parameters.size(); ++j) partner_parameters.push_back(best.parameters.size() + j);
    const std::size_t evaluations =
        points.size() + partner_parameters.size() * static_cast<std::size_t>(opt.probes_per_parameter + opt.refine_steps);
    const int cost = static_cast<int>(evaluations * ctx.split.training.size() + ctx.split.held_out.size()) * opt.fit_replicates;
    if (ctx.stages.runs_done + cost > opt.run_budget) {
        report.summary += " Two causes together (" + effect.name + ") not tried: they need " + std::to_string(cost) +
                          " runs, the run budget leaves " + std::to_string(std::max(0, opt.run_budget - ctx.stages.runs_done)) + ".";
        return;
    }
    ctx.stages.runs_planned = ctx.stages.runs_done + cost;
    const int runs_before = ctx.stages.runs_done;

    std::vector<CandidateState> pair(1);
    CandidateState& s = pair.front();
    s.effect = &effect;
    s.res.name = effect.name;
    s.res.title = effect.title;
    s.res.parameters = effect.parameters;
    s.res.baseline_parameters = effect.baseline_values(ctx.split.training.front());
    s.nested = s.res.baseline_parameters.has_value();
    evaluate_points(s, points, "two_causes", ctx.split, ctx.measured, ctx.baseline, opt, ctx.stages);
    fit_parameters(pair, partner_parameters, "two_causes", "two_causes", ctx.split, ctx.measured, ctx.baseline, opt, ctx.stages);
    run_held_out(pair, ctx.split, ctx.baseline, opt, ctx.stages, "two_causes");

    Decision dec;
    dec.name = "pair_vs_best";
    dec.subject = s.res.name + " vs " + best.name;
    dec.threshold = opt.improvement_z;   // a second cause over the first, as a first over the baseline
    dec.runs_per_replicate = 2 * static_cast<int>(ctx.split.matched.size());
    dec.z = pair_vs_best(ctx, pair, best.name);
    const CandidateResult& p = s.res;
    dec.replicates = static_cast<int>(s.fitted_held_out.size());
    dec.marginal = is_marginal(dec, opt.decision_margin);
    dec.runs_added = ctx.stages.runs_done - runs_before;
    dec.runs_to_clear = dec.marginal ? runs_to_clear(dec, opt.decision_margin) : 0;
    report.decisions.push_back(dec);
    report.pair = p;
    report.pair_vs_best_z = dec.z;

    const bool together = p.explains && dec.z >= dec.threshold;
    if (together) {
        report.verdict = Verdict::causes_together;
        report.causes = {best.name, other.name};
        report.summary = baseline_sentence(report.summary) + "Causes together: " + best.title + " (" + best.name + ") and " +
                         other.title + " (" + other.name + "), fitted " + params_text(p.parameters, p.fitted) +
                         "; held-out AIC improvement " + fixed(p.improvement, 1) + " (z " + fixed(p.improvement_z, 1) +
                         "); over every case they beat " + best.name + " alone by z " + fixed(dec.z, 1) + " >= " +
                         fixed(dec.threshold, 2) + "." + marginal_notes(report.summary);
    } else {
        report.summary += " Together (" + p.name + "): " +
                          (p.explains ? "they explain it too" : p.significant ? "significant, partial" : "not significant") +
                          ", over every case z " + fixed(dec.z, 1) + " against " + best.name + " alone (named together from " +
                          fixed(dec.threshold, 2) + " on, and only if they explain it): not named together.";
    }
}

}  // namespace granary::diagnosis
