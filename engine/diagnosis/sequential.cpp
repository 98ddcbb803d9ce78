#include "diagnosis/sequential.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "diagnosis/text_format.hpp"
#include "diagnosis/verdict.hpp"

namespace granary::diagnosis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

CandidateState* state_named(std::vector<CandidateState>& states, const std::string& name) {
    for (CandidateState& s : states)
        if (s.res.name == name) return &s;
    return nullptr;
}
const CandidateState* state_named(const std::vector<CandidateState>& states, const std::string& name) {
    for (const CandidateState& s : states)
        if (s.res.name == name) return &s;
    return nullptr;
}

// The two best explaining candidates, in rank order (report.candidates is ranked).
std::vector<std::string> explaining(const DiagnosisReport& report) {
    std::vector<std::string> names;
    for (const CandidateResult& c : report.candidates)
        if (c.evaluated && c.explains) names.push_back(c.name);
    return names;
}

// One more replicate of some runs, run as one step of the "replicates" stage.
struct Replicator {
    const SequentialContext& ctx;

    std::size_t n_matched() const { return ctx.split.matched.size(); }
    std::size_t n_held() const { return ctx.split.held_out.size(); }
    std::size_t n_train() const { return ctx.split.training.size(); }

    // Runs the baseline needs so that a candidate's replicate r has its pair.
    int baseline_runs_for(std::size_t replicates) const {
        return replicates > ctx.baseline.runs.size()
                   ? static_cast<int>((replicates - ctx.baseline.runs.size()) * n_matched())
                   : 0;
    }

    int cost(const Decision& d, const DiagnosisReport& report) const {
        if (d.name == "baseline_discrepancy") return static_cast<int>(n_matched());
        if (d.name == "held_out_improvement") {
            const CandidateState& s = *state_named(ctx.states, d.subject);
            return static_cast<int>(n_held()) + baseline_runs_for(s.fitted_held_out.size() + 1);
        }
        const std::vector<std::string> two = explaining(report);
        std::size_t most = 0;
        for (std::size_t i = 0; i < 2; ++i) most = std::max(most, state_named(ctx.states, two[i])->fitted_held_out.size());
        return 2 * static_cast<int>(n_train() + n_held()) + baseline_runs_for(most + 1);
    }

    void baseline_replicate(const std::string& why, const std::string& stage = "replicates") {
        const int r = static_cast<int>(ctx.baseline.runs.size());
        ctx.baseline.runs.push_back(ctx.stages.run(as_replicate(ctx.split.matched, r, ctx.opt.seed), stage,
                                                   "baseline replicate " + std::to_string(r + 1) + " (" + why + ")"));
    }
    void pair_baseline(std::size_t replicates, const std::string& why) {
        while (ctx.baseline.runs.size() < replicates) baseline_replicate(why);
    }
    void candidate_replicate(CandidateState& s, ReplicateRuns& runs, const std::vector<SiloCase>& cases, const std::string& why) {
        const int r = static_cast<int>(runs.size());
        runs.push_back(ctx.stages.run(as_replicate(applied(*s.effect, cases, s.res.fitted), r, ctx.opt.seed), "replicates",
                                      s.res.name + " replicate " + std::to_string(r + 1) + " (" + why + ")"));
        s.res.runs += static_cast<int>(cases.size());
    }

    void sharpen(const Decision& d, const DiagnosisReport& report) {
        const std::string why = d.name + " z " + fixed(d.z, 2) + ", threshold " + fixed(d.threshold, 2);
        if (d.name == "baseline_discrepancy") {
            baseline_replicate(why);
            return;
        }
        if (d.name == "held_out_improvement") {
            CandidateState& s = *state_named(ctx.states, d.subject);
            pair_baseline(s.fitted_held_out.size() + 1, why);
            candidate_replicate(s, s.fitted_held_out, ctx.split.held_out, why);
            return;
        }
        const std::vector<std::string> two = explaining(report);
        for (std::size_t i = 0; i < 2; ++i) {
            CandidateState& s = *state_named(ctx.states, two[i]);
            pair_baseline(s.fitted_held_out.size() + 1, why);
            candidate_replicate(s, s.fitted_training, ctx.split.training, why);
            candidate_replicate(s, s.fitted_held_out, ctx.split.held_out, why);
        }
    }
};

}  // namespace

bool is_marginal(const Decision& d, double margin) {
    return std::isfinite(d.z) && std::abs(d.z - d.threshold) < margin;
}

void conclude_from(const std::vector<CandidateState>& states, const std::vector<CandidateResult>& unavailable,
                   const std::map<std::string, ScoredPoints>& all_points, const DiagnosisOptions& opt, DiagnosisReport& report) {
    std::vector<CandidateResult> evaluated;
    for (const CandidateState& s : states) evaluated.push_back(s.res);
    report.candidates = unavailable;
    report.causes.clear();
    report.best_vs_second_z = 0.0;
    conclude(report, std::move(evaluated), all_points, opt);
}

Decision baseline_decision(const DiagnosisReport& report, const CaseSplit& split, const Baseline& baseline,
                           const DiagnosisOptions& opt) {
    const ModelComparison& b = report.baseline;
    Decision base;
    base.name = "baseline_discrepancy";
    base.subject = "baseline";
    base.threshold = opt.compare.discrepancy_z;
    const double n = b.effective_points;
    base.z = b.chi_square_threshold > n ? opt.compare.discrepancy_z * (b.chi_square - n) / (b.chi_square_threshold - n) : kNaN;
    base.replicates = static_cast<int>(baseline.runs.size());
    base.runs_per_replicate = static_cast<int>(split.matched.size());
    return base;
}

std::vector<Decision> current_decisions(const DiagnosisReport& report, const std::vector<CandidateState>& states,
                                        const CaseSplit& split, const Baseline& baseline, const DiagnosisOptions& opt) {
    std::vector<Decision> out;
    const ModelComparison& b = report.baseline;
    const Decision base = baseline_decision(report, split, baseline, opt);
    out.push_back(base);
    // The candidates matter once the baseline is off, or may be.
    if (!b.discrepancy_significant && !is_marginal(base, opt.decision_margin)) return out;

    // Whether each candidate beats noise: the best's always decides the verdict. While no
    // candidate explains the discrepancy, so does another's within the margin of its threshold:
    // one replicate of a single held-out case leaves its z uncertain, and a hidden cause whose
    // first replicate fell short would otherwise be left for "unexplained".
    const bool none_explains = explaining(report).empty();
    for (const CandidateResult& c : report.candidates) {
        const CandidateState* state = state_named(states, c.name);
        if (!state || state->fitted_held_out.empty() || !std::isfinite(c.improvement_z)) continue;
        Decision imp;
        imp.name = "held_out_improvement";
        imp.subject = c.name;
        imp.z = c.improvement_z;
        imp.threshold = opt.improvement_z;
        imp.replicates = static_cast<int>(state->fitted_held_out.size());
        imp.runs_per_replicate = static_cast<int>(split.held_out.size());
        if (&c == &report.candidates.front() || (none_explains && is_marginal(imp, opt.decision_margin))) out.push_back(imp);
    }
    const std::vector<std::string> two = explaining(report);
    if (two.size() >= 2 && std::isfinite(report.best_vs_second_z)) {
        const CandidateState& a = *state_named(states, two[0]);
        const CandidateState& c = *state_named(states, two[1]);
        Decision sep;
        sep.name = "best_vs_second";
        sep.subject = two[0] + " vs " + two[1];
        sep.z = report.best_vs_second_z;
        sep.threshold = opt.distinguish_z;
        sep.replicates = static_cast<int>(std::min(a.fitted_training.size(), c.fitted_training.size()));
        sep.runs_per_replicate = 2 * static_cast<int>(split.matched.size());
        out.push_back(sep);
    }
    return out;
}

int runs_to_clear(const Decision& d, double margin) {
    if (!(d.z > 0) || d.replicates <= 0) return -1;
    const double target = d.threshold + margin;
    if (d.z >= target) return 0;
    const double needed = d.replicates * (target / d.z) * (target / d.z);
    return static_cast<int>(std::ceil(needed - d.replicates - 1e-9)) * d.runs_per_replicate;
}

bool settle_baseline(const SequentialContext& ctx, int reserved_runs, DiagnosisReport& report) {
    const DiagnosisOptions& opt = ctx.opt;
    Replicator rep{ctx};
    for (;;) {
        const Decision d = baseline_decision(report, ctx.split, ctx.baseline, opt);
        if (report.baseline.discrepancy_significant) return false;   // off already: the candidates decide
        const bool marginal = is_marginal(d, opt.decision_margin);
        const bool too_few = d.replicates < opt.agreement_replicates;
        if (!too_few && !marginal) return true;
        const int cost = d.runs_per_replicate;
        if (!too_few && ctx.stages.runs_done + cost + reserved_runs > opt.run_budget) return false;
        ctx.stages.runs_planned += cost;
        const std::string why = too_few ? "within noise at " + std::to_string(d.replicates) + " of the " +
                                              std::to_string(opt.agreement_replicates) + " replicates agreement needs"
                                        : d.name + " z " + fixed(d.z, 2) + ", threshold " + fixed(d.threshold, 2);
        const int before = ctx.stages.runs_done;
        rep.baseline_replicate(why, "baseline");
        ctx.runs_added[{d.name, d.subject}] += ctx.stages.runs_done - before;
        score_baseline(ctx.baseline, ctx.split, ctx.measured, opt, report);
    }
}

void add_replicates_where_close(const SequentialContext& ctx, DiagnosisReport& report) {
    const DiagnosisOptions& opt = ctx.opt;
    const int fixed_runs = ctx.stages.runs_done;
    RunsAdded& added = ctx.runs_added;
    Replicator rep{ctx};
    std::vector<Decision> decisions;
    for (;;) {
        decisions = current_decisions(report, ctx.states, ctx.split, ctx.baseline, opt);
        const Decision* closest = nullptr;
        for (const Decision& d : decisions)
            if (is_marginal(d, opt.decision_margin) &&
                (!closest || std::abs(d.z - d.threshold) < std::abs(closest->z - closest->threshold)))
                closest = &d;
        if (!closest) {
            report.sequential_stop = "every decision is clear";
            break;
        }
        const int cost = rep.cost(*closest, report);
        if (ctx.stages.runs_done + cost > opt.run_budget) {
            report.sequential_stop = fixed_runs + cost > opt.run_budget && ctx.stages.runs_done == fixed_runs
                                         ? "the fixed stages left too little of the run budget"
                                         : "the run budget is spent";
            break;
        }
        const int before = ctx.stages.runs_done;
        ctx.stages.runs_planned = before + cost;
        const Decision chosen = *closest;
        rep.sharpen(chosen, report);
        added[{chosen.name, chosen.subject}] += ctx.stages.runs_done - before;
        score_baseline(ctx.baseline, ctx.split, ctx.measured, opt, report);
        conclude_from(ctx.states, ctx.unavailable, score_held_out(ctx.states, ctx.split, ctx.measured, ctx.baseline, opt), opt,
                      report);
    }
    std::ostringstream marginal;
    for (Decision& d : decisions) {
        d.marginal = is_marginal(d, opt.decision_margin);
        d.runs_added = added[{d.name, d.subject}];
        d.runs_to_clear = d.marginal ? runs_to_clear(d, opt.decision_margin) : 0;
        if (!d.marginal) continue;
        marginal << " Marginal: " << d.name << " (" << d.subject << ", z " << fixed(d.z, 2) << " against " << fixed(d.threshold, 2)
                 << ", " << d.replicates << " replicates); ";
        if (d.runs_to_clear > 0)
            marginal << "about " << d.runs_to_clear << " more runs would settle it if its signal is real.";
        else
            marginal << "more runs would not settle it.";
    }
    for (const auto& [key, runs] : added)
        if (runs > 0 && std::none_of(decisions.begin(), decisions.end(),
                                     [&](const Decision& d) { return d.name == key.first && d.subject == key.second; })) {
            Decision gone;   // sharpened, then no longer a decision of the verdict (another candidate
            gone.name = key.first;   // became the best, or the baseline test cleared below threshold)
            gone.subject = key.second + " (no longer decides the verdict)";
            gone.z = gone.threshold = kNaN;
            gone.runs_added = runs;
            decisions.push_back(gone);
        }
    report.decisions = decisions;
    if (!marginal.str().empty()) report.summary += marginal.str();
    ctx.stages.runs_planned = ctx.stages.runs_done;
}

}  // namespace granary::diagnosis
