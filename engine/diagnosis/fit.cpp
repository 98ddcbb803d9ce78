#include "diagnosis/fit.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <utility>

namespace granary::diagnosis {

namespace {

using Batch = std::vector<std::pair<CandidateState*, Evaluation>>;

// Vertex of the parabola through three points, or nullopt when they do not curve upwards.
std::optional<double> parabola_vertex(double x1, double y1, double x2, double y2, double x3, double y3) {
    const double d1 = (y2 - y1) / (x2 - x1), d2 = (y3 - y2) / (x3 - x2);
    const double curvature = (d2 - d1) / (x3 - x1);
    if (!(curvature > 0)) return std::nullopt;
    return 0.5 * (x1 + x2) - d1 / (2.0 * curvature);   // Newton form y1 + d1 (x - x1) + c (x - x1)(x - x2)
}

struct Fit {
    const CaseSplit& split;
    const analysis::MeasuredDataset& measured;
    const Baseline& baseline;
    const DiagnosisOptions& opt;
    StageRunner& stages;

    void score_on_training(Evaluation& ev) const {
        const ModelComparison mc = compare_with_measured(split.training, ev.results, measured, baseline.candidate_options);
        const ScoredPoints p = scored_points(mc, *baseline.comparison, split.training_names, opt.compare.robust_k);
        ev.chi = p.chi_square();
        ev.n_points = p.residual.size();
    }

    // A nested candidate starts at its baseline values, scored with the baseline's paired runs.
    void start_at_baseline(CandidateState& s) const {
        Evaluation ev;
        ev.params = *s.res.baseline_parameters;
        ev.stage = "baseline";
        ev.chi = baseline.training.chi_square();
        ev.n_points = baseline.training.residual.size();
        s.evals.push_back(std::move(ev));
        s.best = 0;
    }

    // Runs a set of (candidate, params) evaluations on the training cases in one stage.
    void evaluate(Batch& batch, const std::string& stage, const std::string& message) const {
        const int Rc = opt.fit_replicates;
        const int n_train = static_cast<int>(split.training.size());
        std::vector<SiloCase> cases;
        for (auto& [s, ev] : batch) {
            const std::vector<SiloCase> cs = replicate(applied(*s->effect, split.training, ev.params), Rc, opt.seed);
            cases.insert(cases.end(), cs.begin(), cs.end());
        }
        if (cases.empty()) return;
        std::vector<SiloResult> results = stages.run(cases, stage, message);
        std::size_t at = 0;
        for (auto& [s, ev] : batch) {
            const std::size_t n = static_cast<std::size_t>(n_train * Rc);
            ev.results.assign(std::make_move_iterator(results.begin() + at), std::make_move_iterator(results.begin() + at + n));
            at += n;
            score_on_training(ev);
            s->res.runs += static_cast<int>(n);
        }
    }

    static void adopt(Batch& batch) {
        for (auto& [s, ev] : batch) {
            s->evals.push_back(std::move(ev));
            const int i = static_cast<int>(s->evals.size()) - 1;
            if (s->best < 0 || s->evals[i].chi < s->evals[s->best].chi) s->best = i;
        }
    }

    // The coarse probes of parameter j around each candidate's best point so far.
    Batch probes(std::vector<CandidateState>& states, std::size_t j) const {
        Batch batch;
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
        return batch;
    }

    // One refinement of parameter j per candidate: the parabola's vertex through the best point
    // and its neighbours along j, or a half step beyond a best end point; none where the new
    // point would lie within 5 % of the range of a point already tried.
    static Batch refinements(std::vector<CandidateState>& states, std::size_t j) {
        Batch refine;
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
        return refine;
    }
};

}  // namespace

ModelComparison paired_baseline(const Baseline& baseline, const CaseSplit& split, const analysis::MeasuredDataset& measured,
                                std::size_t replicates) {
    ModelComparison paired =
        compare_with_measured(split.matched, case_major(baseline.runs, replicates), measured, baseline.candidate_options);
    paired.label = "baseline (paired seeds)";
    return paired;
}

void score_baseline(Baseline& b, const CaseSplit& split, const analysis::MeasuredDataset& measured, const DiagnosisOptions& opt,
                    DiagnosisReport& report) {
    report.baseline = compare_with_measured(split.matched, case_major(b.runs, b.runs.size()), measured, opt.compare);
    report.baseline.label = "baseline";
    b.comparison = &report.baseline;
    b.candidate_options = opt.compare;
    b.candidate_options.spread_from = &report.baseline;
    // The candidates run with the seeds of the first fit_replicates baseline replicates (common
    // random numbers: with the same seed the fill starts alike), so they are compared with those
    // baseline runs, not with the mean of all of them; the rest only sharpen the spread.
    b.paired = paired_baseline(b, split, measured, static_cast<std::size_t>(opt.fit_replicates));
    b.training = scored_points(b.paired, report.baseline, split.training_names, opt.compare.robust_k);
    b.held_out = scored_points(b.paired, report.baseline, split.held_out_names, opt.compare.robust_k);
}

void evaluate_points(CandidateState& s, const std::vector<std::vector<double>>& points, const std::string& stage,
                     const CaseSplit& split, const analysis::MeasuredDataset& measured, const Baseline& baseline,
                     const DiagnosisOptions& opt, StageRunner& stages) {
    const Fit fit{split, measured, baseline, opt, stages};
    if (s.nested && s.evals.empty()) fit.start_at_baseline(s);
    Batch batch;
    for (const std::vector<double>& p : points) {
        Evaluation ev;
        ev.params = p;
        ev.stage = stage;
        batch.push_back({&s, std::move(ev)});
    }
    fit.evaluate(batch, stage, s.res.name + " at " + std::to_string(points.size()) + " points");
    Fit::adopt(batch);
}

void fit_candidates(std::vector<CandidateState>& states, const CaseSplit& split, const analysis::MeasuredDataset& measured,
                    const Baseline& baseline, const DiagnosisOptions& opt, StageRunner& stages) {
    const Fit fit{split, measured, baseline, opt, stages};
    for (CandidateState& s : states)
        if (s.nested) fit.start_at_baseline(s);
    std::size_t max_params = 0;
    for (const CandidateState& s : states) max_params = std::max(max_params, s.effect->parameters.size());
    std::vector<std::size_t> all(max_params);
    for (std::size_t j = 0; j < max_params; ++j) all[j] = j;
    fit_parameters(states, all, "fit", "refine", split, measured, baseline, opt, stages);
}

void fit_parameters(std::vector<CandidateState>& states, const std::vector<std::size_t>& parameters,
                    const std::string& probe_stage, const std::string& refine_stage, const CaseSplit& split,
                    const analysis::MeasuredDataset& measured, const Baseline& baseline, const DiagnosisOptions& opt,
                    StageRunner& stages) {
    const Fit fit{split, measured, baseline, opt, stages};
    for (std::size_t j : parameters) {
        Batch batch = fit.probes(states, j);
        fit.evaluate(batch, probe_stage, "probing parameter " + std::to_string(j + 1) + " of the candidates");
        Fit::adopt(batch);
        for (int step = 0; step < opt.refine_steps; ++step) {
            Batch refine = Fit::refinements(states, j);
            if (refine.empty()) break;
            fit.evaluate(refine, refine_stage, "refining parameter " + std::to_string(j + 1));
            Fit::adopt(refine);
        }
    }
}

}  // namespace granary::diagnosis
