#include "diagnosis/verdict.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "analysis/estimated_spread.hpp"
#include "diagnosis/text_format.hpp"

namespace granary::diagnosis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Ranked {
    std::vector<const CandidateResult*> explaining, partial;   // in rank order
};

void decide(DiagnosisReport& report, const Ranked& ranked, const std::map<std::string, ScoredPoints>& all_points,
            const DiagnosisOptions& opt) {
    if (!report.baseline.discrepancy_significant) {
        report.verdict = Verdict::no_significant_discrepancy;
        return;
    }
    if (ranked.explaining.empty()) {
        report.verdict = Verdict::unexplained;
        return;
    }
    const CandidateResult& first = *ranked.explaining.front();
    report.causes = {first.name};
    report.verdict = Verdict::cause_named;
    if (ranked.explaining.size() < 2) return;
    const CandidateResult& second = *ranked.explaining[1];
    const Difference d = chi_square_difference(all_points.at(second.name), all_points.at(first.name));
    const double gap = d.delta + 2.0 * (static_cast<double>(second.parameters.size()) - static_cast<double>(first.parameters.size()));
    report.best_vs_second_z = d.noise > 0 ? gap / d.noise : kNaN;
    if (!(report.best_vs_second_z >= opt.distinguish_z)) {
        report.verdict = Verdict::cannot_tell_apart;
        report.causes.push_back(second.name);
    }
}

std::string summary(const DiagnosisReport& report, const Ranked& ranked, const DiagnosisOptions& opt) {
    const ModelComparison& b = report.baseline;
    std::ostringstream why;
    why << "Baseline chi2 " << fixed(b.chi_square, 1) << " over " << b.n_points << " points (threshold "
        << fixed(b.chi_square_threshold, 1) << "). ";
    switch (report.verdict) {
        case Verdict::no_significant_discrepancy:
            why << "The baseline agrees with the measured data within the replicate noise: no significant discrepancy";
            if (!ranked.explaining.empty())
                why << " (" << ranked.explaining.front()->name
                    << " improves the held-out cases, but there is no significant misfit to explain)";
            why << ".";
            break;
        case Verdict::unexplained:
            if (ranked.partial.empty())
                why << "The baseline is significantly off, but no candidate improves the held-out cases beyond noise: the "
                       "discrepancy is unexplained by the candidates evaluated.";
            else
                why << "The baseline is significantly off; " << ranked.partial.front()->name
                    << " improves the held-out cases beyond noise but removes only "
                    << fixed(100.0 * ranked.partial.front()->explained_fraction, 0)
                    << " % of their excess misfit: the discrepancy is unexplained by the candidates evaluated.";
            break;
        case Verdict::cause_named:
        case Verdict::cannot_tell_apart:
        case Verdict::causes_together: {   // (drawn by two_causes.hpp, from a cause_named or cannot_tell_apart one)
            const CandidateResult& first = *ranked.explaining.front();
            why << "Cause: " << first.title << " (" << first.name << "), fitted " << params_text(first.parameters, first.fitted)
                << "; held-out AIC improvement " << fixed(first.improvement, 1) << " (z " << fixed(first.improvement_z, 1) << ").";
            if (report.verdict == Verdict::cannot_tell_apart) {
                const CandidateResult& second = *ranked.explaining[1];
                why << " It cannot be told apart from " << second.title << " (" << second.name << ", improvement "
                    << fixed(second.improvement, 1) << "; separation z " << fixed(report.best_vs_second_z, 1) << " < "
                    << fixed(opt.distinguish_z, 1) << ").";
            }
            break;
        }
    }
    return why.str();
}

}  // namespace

std::string verdict_name(Verdict v) {
    switch (v) {
        case Verdict::no_significant_discrepancy: return "no_significant_discrepancy";
        case Verdict::cause_named: return "cause_named";
        case Verdict::cannot_tell_apart: return "cannot_tell_apart";
        case Verdict::causes_together: return "causes_together";
        case Verdict::unexplained: return "unexplained";
    }
    return "?";
}

void judge(CandidateResult& res, const ScoredPoints& p, const DiagnosisOptions& opt) {
    res.significant = res.improvement > analysis::kSignificantScoreDrop && std::isfinite(res.improvement_z) &&
                      res.improvement_z > opt.improvement_z;
    const double n_held_points = p.effective_points();
    const double excess = res.held_out_baseline.chi_square - n_held_points;
    res.explained_fraction = excess > 0 ? (res.held_out_baseline.chi_square - res.held_out_score.chi_square) / excess : kNaN;
    double held_var = 0.0;
    for (std::size_t i = 0; i < p.dof.size(); ++i) held_var += p.weight[i] * 2.0 * analysis::spread_variance_factor(p.dof[i]);
    const bool within_noise =
        res.held_out_score.chi_square <= analysis::scaled_chi_square_quantile(n_held_points, held_var, opt.compare.discrepancy_z);
    res.explains = res.significant && (within_noise || (std::isfinite(res.explained_fraction) &&
                                                        res.explained_fraction >= opt.min_explained_fraction));
    if (!res.significant)
        res.note = "no held-out improvement beyond noise";
    else if (res.explains)
        res.note = within_noise ? "improves the held-out cases beyond noise and leaves a misfit within noise"
                                : "improves the held-out cases beyond noise and removes most of their excess misfit";
    else
        res.note = "improves the held-out cases beyond noise, but removes only " + fixed(100.0 * res.explained_fraction, 0) +
                   " % of their excess misfit";
}

void conclude(DiagnosisReport& report, std::vector<CandidateResult> ranked,
              const std::map<std::string, ScoredPoints>& all_points, const DiagnosisOptions& opt) {
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const CandidateResult& a, const CandidateResult& b) { return a.improvement > b.improvement; });
    for (std::size_t i = 0; i < ranked.size(); ++i) ranked[i].rank = static_cast<int>(i) + 1;
    Ranked r;
    for (const CandidateResult& c : ranked) {
        if (c.explains) r.explaining.push_back(&c);
        else if (c.significant) r.partial.push_back(&c);
    }
    decide(report, r, all_points, opt);
    report.summary = summary(report, r, opt);
    for (CandidateResult& c : report.candidates) ranked.push_back(std::move(c));   // the unavailable slots last
    report.candidates = std::move(ranked);
}

}  // namespace granary::diagnosis
