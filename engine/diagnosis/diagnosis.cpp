#include "diagnosis/diagnosis.hpp"

#include <algorithm>
#include <chrono>
#include <string>

#include "diagnosis/fit.hpp"
#include "diagnosis/held_out.hpp"
#include "diagnosis/sequential.hpp"
#include "diagnosis/two_causes.hpp"
#include "diagnosis/verdict.hpp"

namespace granary::diagnosis {

using analysis::MeasuredDataset;

CaseSplit split_cases(const std::vector<SiloCase>& baseline_cases, const MeasuredDataset& measured,
                      const DiagnosisOptions& opt) {
    CaseSplit split;
    for (const SiloCase& c : unique_cases(baseline_cases)) {
        if (measured_mixture(measured, c, opt.compare.match_tolerance))
            split.matched.push_back(c);
        else
            split.warnings.push_back("case " + c.name + " matches no measured mixture; left out");
    }
    if (split.matched.size() < 2)
        throw DiagnosisError("measured", "diagnosis needs at least two cases that match measured mixtures (one to fit, one to hold out)");
    const std::vector<std::string>& held_names = opt.held_out_cases;
    if (held_names.empty()) {
        for (std::size_t i = 0; i < split.matched.size(); ++i) (i % 2 ? split.held_out : split.training).push_back(split.matched[i]);
    } else {
        for (std::size_t i = 0; i < held_names.size(); ++i)
            if (std::none_of(split.matched.begin(), split.matched.end(), [&](const SiloCase& c) { return c.name == held_names[i]; }))
                throw DiagnosisError("/held_out_cases/" + std::to_string(i), held_names[i] + " is not a matched case");
        for (const SiloCase& c : split.matched)
            (std::find(held_names.begin(), held_names.end(), c.name) != held_names.end() ? split.held_out : split.training)
                .push_back(c);
    }
    if (split.training.empty() || split.held_out.empty())
        throw DiagnosisError("/held_out_cases", "need at least one training and one held-out case");
    for (const SiloCase& c : split.training) split.training_names.insert(c.name);
    for (const SiloCase& c : split.held_out) split.held_out_names.insert(c.name);
    return split;
}

namespace {

using Clock = std::chrono::steady_clock;

// The candidates to fit, in the order asked for; the unavailable ones go into the report as
// slots, with their reason.
std::vector<CandidateState> candidate_states(const DiagnosisOptions& opt, const CaseSplit& split, DiagnosisReport& report) {
    const std::vector<CandidateEffect>& registry = opt.registry.empty() ? default_candidates() : opt.registry;
    std::vector<const CandidateEffect*> selected;
    if (opt.candidates.empty()) {
        for (const CandidateEffect& e : registry) selected.push_back(&e);
    } else {
        for (const std::string& n : opt.candidates) selected.push_back(find_candidate(n, registry));   // checked by check_options
    }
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
        s.res.baseline_parameters = e->baseline_values(split.training.front());
        s.nested = s.res.baseline_parameters.has_value();
        states.push_back(std::move(s));
    }
    return states;
}

// The runs the diagnosis expects (refinements that find nothing new are not made).
int planned_runs(const std::vector<CandidateState>& states, const CaseSplit& split, const DiagnosisOptions& opt) {
    const int n_train = static_cast<int>(split.training.size()), n_held = static_cast<int>(split.held_out.size());
    int runs = static_cast<int>(split.matched.size()) * opt.baseline_replicates;
    for (const CandidateState& s : states)
        runs += static_cast<int>(s.effect->parameters.size()) * (opt.probes_per_parameter + opt.refine_steps) * n_train *
                    opt.fit_replicates +
                n_held * opt.fit_replicates;
    return runs;
}

// The baseline model on every matched case, baseline_replicates times: the report's baseline
// (the error model's spread), and its paired runs scored on the training and held-out cases.
Baseline run_baseline(const CaseSplit& split, const MeasuredDataset& measured, const DiagnosisOptions& opt,
                      StageRunner& stages, DiagnosisReport& report) {
    const int Rb = opt.baseline_replicates;
    const std::vector<SiloResult> base_results = stages.run(replicate(split.matched, Rb, opt.seed), "baseline",
                                                            "baseline model on " + std::to_string(split.matched.size()) + " cases");
    Baseline b;
    b.runs = by_replicate(base_results, split.matched.size(), static_cast<std::size_t>(Rb));
    score_baseline(b, split, measured, opt, report);
    if (b.held_out.residual.empty()) report.warnings.push_back("the held-out cases have nothing to score");
    return b;
}

// The baseline agrees with the measured data: the candidates are left unfitted, and say so.
void leave_unfitted(std::vector<CandidateState>& states, std::size_t baseline_replicates) {
    for (CandidateState& s : states)
        s.res.note = "the baseline agrees with the measured data within noise at " + std::to_string(baseline_replicates) +
                     " replicates: nothing to explain";
}

}  // namespace

DiagnosisReport diagnose(const std::vector<SiloCase>& baseline_cases, const MeasuredDataset& measured,
                         const DiagnosisOptions& opt, const DiagnosisRunner& runner, const DiagnosisProgressFn& progress) {
    const auto t0 = Clock::now();
    check_options(opt);
    if (!runner) throw std::invalid_argument("runner: missing");
    DiagnosisReport report;
    report.options = options_to_json(opt);
    const CaseSplit split = split_cases(baseline_cases, measured, opt);
    report.warnings = split.warnings;
    for (const SiloCase& c : split.training) report.training_cases.push_back(c.name);
    for (const SiloCase& c : split.held_out) report.held_out_cases.push_back(c.name);
    std::vector<CandidateState> states = candidate_states(opt, split, report);
    const std::vector<CandidateResult> unavailable = report.candidates;

    StageRunner stages{opt, runner, progress, 0, 0, 0.0, {}};
    stages.runs_planned = planned_runs(states, split, opt);
    const int fit_runs = stages.runs_planned - static_cast<int>(split.matched.size()) * opt.baseline_replicates;
    Baseline baseline = run_baseline(split, measured, opt, stages, report);
    RunsAdded runs_added;
    const SequentialContext context{split, measured, opt, stages, baseline, states, unavailable, runs_added};
    if (settle_baseline(context, fit_runs, report)) {
        leave_unfitted(states, baseline.runs.size());
        conclude_from(states, unavailable, {}, opt, report);
    } else {
        fit_candidates(states, split, measured, baseline, opt, stages);
        run_held_out(states, split, baseline, opt, stages);
        conclude_from(states, unavailable, score_held_out(states, split, measured, baseline, opt), opt, report);
    }
    add_replicates_where_close(context, report);
    try_two_causes(context, report);

    report.stages = stages.spent;
    report.runs = stages.runs_done;
    report.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    stages.runs_planned = stages.runs_done;
    stages.report("done", verdict_name(report.verdict));
    return report;
}

}  // namespace granary::diagnosis
