#include "diagnosis/scale_transfer.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "diagnosis/report.hpp"
#include "diagnosis/scored_points.hpp"
#include "diagnosis/stages.hpp"
#include "diagnosis/text_format.hpp"
#include "diagnosis/verdict.hpp"
#include "silo/study.hpp"

namespace granary::diagnosis {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<SiloCase> reduced_cases(const std::vector<SiloCase>& cases, double fit_scale) {
    std::vector<SiloCase> out;
    for (const SiloCase& c : cases) {
        try {
            out.push_back(silo::rescaled(c, fit_scale));
        } catch (const silo::StudyError& e) {
            throw DiagnosisError("/fit_scale", "case " + c.name + " cannot be shrunk: " + e.reason);
        }
    }
    return out;
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

ScaleTransferReport diagnose_across_scales(const std::vector<SiloCase>& baseline_cases, const analysis::MeasuredDataset& measured,
                                           const DiagnosisOptions& opt, const DiagnosisRunner& runner,
                                           const DiagnosisProgressFn& progress) {
    check_options(opt);
    if (!(opt.fit_scale < 1.0)) throw DiagnosisError("/fit_scale", "must be below 1 to fit at a reduced scale");
    if (!runner) throw std::invalid_argument("runner: missing");
    const CaseSplit split = split_cases(baseline_cases, measured, opt);   // at the measured scale
    ScaleTransferReport out;
    out.fit_scale = opt.fit_scale;

    const auto t0 = Clock::now();
    // The reduced diagnosis's end is not the end: its "done" is reported as "reduced".
    const DiagnosisProgressFn reduced_progress = [&](const DiagnosisProgress& p) {
        if (!progress) return;
        DiagnosisProgress q = p;
        if (q.stage == "done") {
            q.stage = "reduced";
            q.message = "verdict at the reduced scale: " + q.message;
        }
        progress(q);
    };
    out.reduced = diagnose(reduced_cases(split.matched, opt.fit_scale), measured, opt, runner, reduced_progress);
    out.runs_reduced = out.reduced.runs;
    out.reduced_seconds = seconds_since(t0);

    const auto t1 = Clock::now();
    // What to confirm: each named cause, or the two causes together as one model.
    std::vector<const CandidateResult*> causes;
    if (out.reduced.verdict == Verdict::causes_together && out.reduced.pair) causes.push_back(&*out.reduced.pair);
    for (const std::string& name : out.reduced.causes)
        for (const CandidateResult& c : out.reduced.candidates)
            if (c.name == name && out.reduced.verdict != Verdict::causes_together) causes.push_back(&c);
    if (causes.empty()) {
        if (progress) progress({"done", verdict_name(out.reduced.verdict), out.runs_reduced, out.runs_reduced, 1.0});
        out.summary = "At " + fixed(opt.fit_scale, 3) + " of the measured scale: " + verdict_name(out.reduced.verdict) +
                      "; no cause to confirm at the measured scale, no run made there.";
        return out;
    }
    const std::vector<CandidateEffect>& registry = opt.registry.empty() ? default_candidates() : opt.registry;
    const int R = opt.confirm_replicates;
    std::vector<SiloCase> cases = replicate(split.matched, R, opt.seed);
    for (const CandidateResult* c : causes) {
        const std::vector<SiloCase> cs = replicate(applied(*resolve_candidate(c->name, registry), split.matched, c->fitted), R, opt.seed);
        cases.insert(cases.end(), cs.begin(), cs.end());
    }
    StageRunner stages{opt, runner, progress, 0, 0, 0.0, {}};
    stages.runs_done = out.runs_reduced;
    stages.runs_planned = out.runs_reduced + static_cast<int>(cases.size());
    std::vector<SiloResult> results = stages.run(cases, "confirm",
                                                 "baseline and " + std::to_string(causes.size()) +
                                                     " fitted cause(s) at the measured scale on " +
                                                     std::to_string(split.matched.size()) + " cases");
    out.runs_at_scale = stages.runs_done - out.runs_reduced;

    const std::size_t per_model = split.matched.size() * static_cast<std::size_t>(R);
    const std::vector<SiloResult> base_results(results.begin(), results.begin() + static_cast<std::ptrdiff_t>(per_model));
    out.baseline_at_scale = compare_with_measured(split.matched, base_results, measured, opt.compare);
    out.baseline_at_scale.label = "baseline at the measured scale";
    CompareOptions candidate_options = opt.compare;
    candidate_options.spread_from = &out.baseline_at_scale;
    std::set<std::string> names = split.training_names;
    names.insert(split.held_out_names.begin(), split.held_out_names.end());
    const ScoredPoints base_points = scored_points(out.baseline_at_scale, out.baseline_at_scale, names, opt.compare.robust_k);

    out.carries_over = true;
    for (std::size_t k = 0; k < causes.size(); ++k) {
        ScaleConfirmation conf;
        conf.candidate = *causes[k];
        const std::vector<SiloResult> mine(results.begin() + static_cast<std::ptrdiff_t>(per_model * (k + 1)),
                                           results.begin() + static_cast<std::ptrdiff_t>(per_model * (k + 2)));
        conf.at_scale = compare_with_measured(split.matched, mine, measured, candidate_options);
        conf.at_scale.label = conf.candidate.name + " at the measured scale";
        const ScoredPoints p = scored_points(conf.at_scale, out.baseline_at_scale, names, opt.compare.robust_k);
        CandidateResult& c = conf.candidate;
        const std::size_t n_params = c.parameters.size();
        c.held_out_baseline = {base_points.chi_square(), base_points.residual.size(), 0, base_points.chi_square()};
        c.held_out_score = {p.chi_square(), p.residual.size(), n_params, p.chi_square() + 2.0 * static_cast<double>(n_params)};
        c.improvement = c.held_out_baseline.aic - c.held_out_score.aic;
        const Difference d = chi_square_difference(base_points, p);
        c.improvement_noise = d.noise;
        c.improvement_z = d.noise > 0 ? d.delta / d.noise : kNaN;
        c.runs = static_cast<int>(per_model);
        judge(c, p, opt);
        conf.carries_over = c.explains;
        out.carries_over = out.carries_over && conf.carries_over;
        out.confirmations.push_back(std::move(conf));
    }
    out.at_scale_seconds = seconds_since(t1);

    std::ostringstream s;
    s << "Fitted at " << fixed(opt.fit_scale, 3) << " of the measured scale (" << out.runs_reduced << " runs): "
      << verdict_name(out.reduced.verdict) << ". At the measured scale (" << out.runs_at_scale << " runs): ";
    for (std::size_t k = 0; k < out.confirmations.size(); ++k) {
        const CandidateResult& c = out.confirmations[k].candidate;
        s << (k ? "; " : "") << c.name << " (" << params_text(c.parameters, c.fitted) << ") "
          << (out.confirmations[k].carries_over ? "carries over" : "does not carry over") << ", improvement "
          << fixed(c.improvement, 1) << " (z " << fixed(c.improvement_z, 1) << "): " << c.note;
    }
    s << ".";
    out.summary = s.str();
    if (progress) {
        DiagnosisProgress p{"done", out.carries_over ? "the reduced-scale fit carries over" : "the reduced-scale fit does not carry over",
                            out.runs_reduced + out.runs_at_scale, out.runs_reduced + out.runs_at_scale, 1.0};
        progress(p);
    }
    return out;
}

nlohmann::json to_json(const ScaleTransferReport& r) {
    nlohmann::json j = to_json(r.reduced);
    j["runs"] = r.runs_reduced + r.runs_at_scale;
    j["runs_reused"] = r.runs_reused;
    nlohmann::json confirmations = nlohmann::json::array();
    for (const ScaleConfirmation& c : r.confirmations) {
        nlohmann::json fitted = nlohmann::json::object();
        for (std::size_t i = 0; i < c.candidate.parameters.size() && i < c.candidate.fitted.size(); ++i)
            fitted[c.candidate.parameters[i].name] = c.candidate.fitted[i];
        confirmations.push_back({{"candidate", c.candidate.name},
                                 {"fitted", fitted},
                                 {"chi_square_baseline", c.candidate.held_out_baseline.chi_square},
                                 {"chi_square_candidate", c.candidate.held_out_score.chi_square},
                                 {"n_points", c.candidate.held_out_score.n_points},
                                 {"improvement", c.candidate.improvement},
                                 {"improvement_noise", c.candidate.improvement_noise},
                                 {"improvement_z", std::isfinite(c.candidate.improvement_z) ? nlohmann::json(c.candidate.improvement_z)
                                                                                            : nlohmann::json(nullptr)},
                                 {"explained_fraction", std::isfinite(c.candidate.explained_fraction)
                                                            ? nlohmann::json(c.candidate.explained_fraction)
                                                            : nlohmann::json(nullptr)},
                                 {"carries_over", c.carries_over},
                                 {"note", c.candidate.note},
                                 {"at_scale", to_json(c.at_scale)}});
    }
    j["scale_transfer"] = {{"fit_scale", r.fit_scale},
                           {"carries_over", r.carries_over},
                           {"summary", r.summary},
                           {"runs_reduced", r.runs_reduced},
                           {"runs_at_scale", r.runs_at_scale},
                           {"reduced_seconds", r.reduced_seconds},
                           {"at_scale_seconds", r.at_scale_seconds},
                           {"baseline_at_scale", r.confirmations.empty() ? nlohmann::json(nullptr) : to_json(r.baseline_at_scale)},
                           {"confirmations", confirmations}};
    return j;
}

std::string to_text(const ScaleTransferReport& r) {
    std::ostringstream out;
    out << "SCALE TRANSFER: " << r.summary << "\nRuns: " << r.runs_reduced + r.runs_at_scale << " (" << r.runs_reused
        << " reused from earlier diagnoses)\n\nThe diagnosis at the reduced scale:\n"
        << to_text(r.reduced);
    return out.str();
}

}  // namespace granary::diagnosis
