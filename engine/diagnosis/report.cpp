#include "diagnosis/report.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "diagnosis/text_format.hpp"

namespace granary::diagnosis {

using nlohmann::json;

namespace {

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json nums(const std::vector<double>& v) {
    json a = json::array();
    for (double x : v) a.push_back(num(x));
    return a;
}

json near_empty_json(const std::vector<NearEmptySample>& samples) {
    json a = json::array();
    for (const NearEmptySample& e : samples)
        a.push_back({{"x", num(e.x)},
                     {"mass_share", num(e.mass_share)},
                     {"measured", num(e.measured)},
                     {"simulated", num(e.simulated)},
                     {"residual", num(e.residual)}});
    return a;
}

json curve_json(const CurveComparison& c) {
    json weighted = nullptr;
    if (!c.mass_share.empty())
        weighted = {{"rmse", num(c.weighted.rmse)},
                    {"n_points", c.weighted.n_points},
                    {"median_share", num(c.weighted.median_share)},
                    {"near_empty", near_empty_json(c.weighted.near_empty)}};
    return {{"x", nums(c.x)},
            {"measured", nums(c.measured)},
            {"measured_err", nums(c.measured_err)},
            {"simulated_mean", nums(c.simulated_mean)},
            {"replicate_std", nums(c.replicate_std)},
            {"sample_std", nums(c.sample_std)},
            {"residual_autocorrelation", num(c.residual_autocorrelation)},
            {"evidence_fraction", num(c.evidence_fraction)},
            {"measured_noise", nums(c.measured_noise)},
            {"spread_dof", nums(c.spread_dof)},
            {"sigma", nums(c.sigma)},
            {"residual", nums(c.residual)},
            {"mass_share", nums(c.mass_share)},
            {"mass_weighted", weighted},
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
              {"effective_points", num(c.effective_points)},
              {"notes", c.notes}};
    if (c.regions)
        j["regions"] = {{"early_excess", region_json(c.regions->early_excess)},
                        {"middle_retention", region_json(c.regions->middle_retention)},
                        {"final_rise", region_json(c.regions->final_rise)}};
    else
        j["regions"] = nullptr;
    return j;
}


json near_empty_gain_json(const std::vector<NearEmptyGain>& samples) {
    json a = json::array();
    for (const NearEmptyGain& e : samples)
        a.push_back({{"x", num(e.x)},
                     {"mass_share", num(e.mass_share)},
                     {"measured", num(e.measured)},
                     {"residual_before", num(e.residual_before)},
                     {"residual_after", num(e.residual_after)}});
    return a;
}

json misfit(const analysis::ModelScore& s) {
    return s.n_points ? num(s.chi_square / static_cast<double>(s.n_points)) : json(nullptr);
}

json params_json(const std::vector<ParameterSpec>& specs, const std::vector<double>& values) {
    json j = json::object();
    for (std::size_t i = 0; i < specs.size() && i < values.size(); ++i) j[specs[i].name] = num(values[i]);
    return j;
}

json score_json(const analysis::ModelScore& s) {
    return {{"chi_square", num(s.chi_square)}, {"n_points", s.n_points}, {"n_parameters", s.n_parameters}, {"aic", num(s.aic)}};
}

void near_empty_line(std::ostringstream& out, const MassWeightedError& w) {
    if (w.near_empty.empty()) return;
    out << "      near-empty samples, apart from the RMSE (median mass share " << fmt(w.median_share, 3) << "):";
    for (const NearEmptySample& e : w.near_empty)
        out << " [M/M0 " << fixed(e.x, 3) << ", mass share " << fmt(e.mass_share, 3) << ", measured " << fixed(e.measured, 2)
            << ", simulated " << fixed(e.simulated, 2) << ", residual " << signed_fixed(e.residual, 2) << "]";
    out << "\n";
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
             {{"fines_ratio_weighted_rmse", num(mc.fines_ratio_weighted_rmse)},
              {"fines_ratio_weighted_points", mc.fines_ratio_weighted_points},
              {"fines_ratio_near_empty", mc.fines_ratio_near_empty},
              {"fines_ratio_rmse", num(mc.fines_ratio_overall.rmse)},
              {"fines_ratio_nrmse", num(mc.fines_ratio_overall.nrmse)},
              {"fines_ratio_points", mc.fines_ratio_overall.n_points},
              {"fines_ratio_noise_rmse", num(mc.fines_ratio_noise_rmse)},
              {"flow_rate_rms_relative_error", num(mc.flow_rate_rms_relative_error)},
              {"flow_rate_cases", mc.flow_rate_cases},
              {"chi_square", num(mc.chi_square)},
              {"n_points", mc.n_points},
              {"effective_points", num(mc.effective_points)},
              {"chi_square_threshold", num(mc.chi_square_threshold)},
              {"discrepancy_significant", mc.discrepancy_significant},
              {"misfit", num(mc.misfit)}}},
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
            out << "    fines ratio: chi2 " << fixed(f.chi_square, 1) << " over " << f.x.size() << " points (threshold "
                << fixed(f.chi_square_threshold, 1) << "): " << (f.significant ? "SIGNIFICANT" : "within noise")
                << "; RMSE by sample mass " << fixed(f.weighted.rmse, 3) << " over " << f.weighted.n_points
                << " samples; noise alone " << fixed(f.noise_rmse, 3) << "; thesis eq. 7.1-7.2 over every sample: RMSE "
                << fixed(f.error.rmse, 3) << ", NRMSE " << fixed(f.error.nrmse, 3);
            if (std::isfinite(f.residual_autocorrelation))
                out << "; neighbouring samples of a run correlate " << signed_fixed(f.residual_autocorrelation, 2);
            if (f.evidence_fraction < 1.0)
                out << " (counted as " << fixed(f.evidence_fraction * static_cast<double>(f.x.size()), 1) << " independent points)";
            out << "\n";
            near_empty_line(out, f.weighted);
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
    out << "  overall: chi2 " << fixed(mc.chi_square, 1) << " over " << mc.n_points << " points (chi2/n "
        << fixed(mc.misfit, 2) << ", threshold " << fixed(mc.chi_square_threshold, 1) << "): "
        << (mc.discrepancy_significant ? "SIGNIFICANT DISCREPANCY" : "no significant discrepancy")
        << "; fines ratio RMSE by sample mass " << fixed(mc.fines_ratio_weighted_rmse, 3) << " over "
        << mc.fines_ratio_weighted_points << " samples (" << mc.fines_ratio_near_empty << " near-empty apart; noise alone "
        << fixed(mc.fines_ratio_noise_rmse, 3) << "); flow rate rms error " << percent(mc.flow_rate_rms_relative_error)
        << "; thesis eq. 7.1-7.2 over all " << mc.fines_ratio_overall.n_points << " samples: RMSE "
        << fixed(mc.fines_ratio_overall.rmse, 3) << ", NRMSE " << fixed(mc.fines_ratio_overall.nrmse, 3) << "\n";
    if (!mc.unmatched_cases.empty()) {
        out << "  unmatched cases:";
        for (const std::string& n : mc.unmatched_cases) out << " " << n;
        out << "\n";
    }
    for (const std::string& n : mc.notes) out << "  note: " << n << "\n";
    return out.str();
}
namespace {

json candidate_json(const CandidateResult& c) {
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
                          g.has_fines_ratio ? json{{"weighted_rmse_before", num(g.weighted_rmse_before)},
                                                   {"weighted_rmse_after", num(g.weighted_rmse_after)},
                                                   {"weighted_points", g.weighted_points},
                                                   {"near_empty", near_empty_gain_json(g.near_empty)},
                                                   {"rmse_before", num(g.rmse_before)},
                                                   {"nrmse_before", num(g.nrmse_before)},
                                                   {"rmse_after", num(g.rmse_after)},
                                                   {"nrmse_after", num(g.nrmse_after)}}
                                            : json(nullptr)},
                         {"flow_rate_relative_error",
                          g.has_flow_rate ? json{{"before", num(g.flow_relative_error_before)},
                                                 {"after", num(g.flow_relative_error_after)}}
                                          : json(nullptr)},
                         {"chi_square_before", num(g.chi_square_before)},
                         {"chi_square_after", num(g.chi_square_after)},
                         {"n_points", g.n_points},
                         {"misfit_before", num(g.misfit_before)},
                         {"misfit_after", num(g.misfit_after)}});
    return {{"name", c.name},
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
            {"held_out_misfit_before", misfit(c.held_out_baseline)},
            {"held_out_misfit_after", misfit(c.held_out_score)},
            {"improvement", num(c.improvement)},
            {"improvement_noise", num(c.improvement_noise)},
            {"improvement_z", num(c.improvement_z)},
            {"significant", c.significant},
            {"explained_fraction", num(c.explained_fraction)},
            {"explains", c.explains},
            {"runs", c.runs},
            {"gains", gains},
            {"fitted_comparison", c.fitted_comparison ? to_json(*c.fitted_comparison) : json(nullptr)}};
}

void candidate_text(std::ostream& out, const CandidateResult& c) {
    if (!c.evaluated) {
        out << "  -  " << c.name << " (" << c.title << "): not evaluated: " << c.note << "\n";
        return;
    }
    out << "  " << (c.rank > 0 ? std::to_string(c.rank) + "." : std::string("+")) << " " << c.name << " (" << c.title << "): "
        << (c.explains ? "EXPLAINS THE DISCREPANCY" : c.significant ? "significant, partial" : "not significant")
        << "\n     fitted " << params_text(c.parameters, c.fitted);
    if (c.baseline_parameters) out << " (baseline " << params_text(c.parameters, *c.baseline_parameters) << ")";
    out << "\n     held-out chi2 " << fixed(c.held_out_baseline.chi_square, 1) << " -> " << fixed(c.held_out_score.chi_square, 1)
        << " over " << c.held_out_score.n_points << " points (chi2/n "
        << fixed(c.held_out_baseline.chi_square / std::max<double>(1.0, c.held_out_baseline.n_points), 2) << " -> "
        << fixed(c.held_out_score.chi_square / std::max<double>(1.0, c.held_out_score.n_points), 2)
        << "), k = " << c.held_out_score.n_parameters << ": improvement "
        << fixed(c.improvement, 1) << ", noise " << fixed(c.improvement_noise, 1) << ", z " << fixed(c.improvement_z, 1)
        << ", explains " << (std::isfinite(c.explained_fraction) ? fixed(100.0 * c.explained_fraction, 0) + " %" : "n/a")
        << " of the excess; " << c.runs << " runs\n     " << c.note << "\n";
    for (const CaseGain& g : c.gains) {
        out << "     " << (g.held_out ? "held-out " : "training ") << g.case_name << ": chi2/n " << fixed(g.misfit_before, 2)
            << " -> " << fixed(g.misfit_after, 2) << " (chi2 " << fixed(g.chi_square_before, 1) << " -> "
            << fixed(g.chi_square_after, 1) << " over " << g.n_points << " points);";
        if (g.has_fines_ratio)
            out << " fines-ratio RMSE by sample mass " << fixed(g.weighted_rmse_before, 3) << " -> "
                << fixed(g.weighted_rmse_after, 3) << " over " << g.weighted_points << " samples;";
        if (g.has_flow_rate)
            out << " flow-rate error " << percent(g.flow_relative_error_before) << " -> " << percent(g.flow_relative_error_after)
                << ";";
        if (g.has_fines_ratio)
            out << " thesis eq. 7.1-7.2 over every sample: RMSE " << fixed(g.rmse_before, 3) << " -> " << fixed(g.rmse_after, 3)
                << ", NRMSE " << fixed(g.nrmse_before, 3) << " -> " << fixed(g.nrmse_after, 3);
        out << "\n";
        if (!g.near_empty.empty()) {
            out << "       near-empty samples, apart:";
            for (const NearEmptyGain& e : g.near_empty)
                out << " [M/M0 " << fixed(e.x, 3) << ", mass share " << fmt(e.mass_share, 3) << ", measured "
                    << fixed(e.measured, 2) << ", residual " << signed_fixed(e.residual_before, 2) << " -> "
                    << signed_fixed(e.residual_after, 2) << "]";
            out << "\n";
        }
    }
    out << "     probes (training chi2):";
    for (const FitProbe& p : c.probes) out << " [" << params_text(c.parameters, p.parameters) << ": " << fixed(p.training_chi_square, 1) << "]";
    out << "\n";
}

}  // namespace

json to_json(const DiagnosisReport& r) {
    json cands = json::array();
    for (const CandidateResult& c : r.candidates) cands.push_back(candidate_json(c));
    json decisions = json::array();
    for (const Decision& d : r.decisions)
        decisions.push_back({{"name", d.name},
                             {"subject", d.subject},
                             {"z", num(d.z)},
                             {"threshold", num(d.threshold)},
                             {"marginal", d.marginal},
                             {"replicates", d.replicates},
                             {"runs_per_replicate", d.runs_per_replicate},
                             {"runs_added", d.runs_added},
                             {"runs_to_clear", d.runs_to_clear}});
    json stages = json::array();
    for (const StageSpend& s : r.stages)
        stages.push_back({{"stage", s.stage}, {"runs", s.runs}, {"wall_seconds", num(s.wall_seconds)}, {"jam_reruns", s.jam_reruns}});
    return {{"verdict", verdict_name(r.verdict)},
            {"causes", r.causes},
            {"summary", r.summary},
            {"training_cases", r.training_cases},
            {"held_out_cases", r.held_out_cases},
            {"baseline", to_json(r.baseline)},
            {"candidates", cands},
            {"best_vs_second_z", num(r.best_vs_second_z)},
            {"pair", r.pair ? candidate_json(*r.pair) : json(nullptr)},
            {"pair_vs_best_z", num(r.pair_vs_best_z)},
            {"decisions", decisions},
            {"sequential_stop", r.sequential_stop},
            {"stages", stages},
            {"runs", r.runs},
            {"runs_reused", r.runs_reused},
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
        case Verdict::causes_together: out << "causes together: " << r.causes[0] << " and " << r.causes[1]; break;
    }
    out << "\n" << r.summary << "\n\n";
    out << "Training cases:";
    for (const std::string& n : r.training_cases) out << " " << n;
    out << "; held-out cases:";
    for (const std::string& n : r.held_out_cases) out << " " << n;
    out << "\n\nWHAT THE BASELINE GETS WRONG\n" << to_text(r.baseline) << "\n";
    out << "CANDIDATES (ranked by held-out improvement = baseline AIC - candidate AIC, AIC = chi2 + 2 k)\n";
    for (const CandidateResult& c : r.candidates) candidate_text(out, c);
    if (r.pair) {
        out << "\nTWO CAUSES TOGETHER (the best with the one whose own fit gained most on the training cases, fitted "
               "together; over every case z "
            << fixed(r.pair_vs_best_z, 2) << " against the best alone)\n";
        candidate_text(out, *r.pair);
    }
    out << "\nDECISIONS (z against threshold; marginal within " << fmt(r.options.value("decision_margin", 0.0))
        << "; sequential design: " << r.sequential_stop << ")\n";
    for (const Decision& d : r.decisions) {
        out << "  " << d.name << " (" << d.subject << "): ";
        if (std::isfinite(d.z))
            out << "z " << fixed(d.z, 2) << ", threshold " << fixed(d.threshold, 2) << ", " << d.replicates << " replicates: "
                << (d.marginal ? "MARGINAL" : "clear");
        else
            out << "n/a";
        if (d.runs_added > 0) out << "; " << d.runs_added << " runs added";
        if (d.marginal)
            out << "; " << (d.runs_to_clear > 0 ? "about " + std::to_string(d.runs_to_clear) + " more runs to settle it"
                                                : std::string("more runs would not settle it"));
        out << "\n";
    }
    out << "\nRuns: " << r.runs << " (" << r.runs_reused << " reused from earlier diagnoses), wall " << fixed(r.wall_seconds, 0) << " s";
    for (const StageSpend& s : r.stages)
        out << (&s == &r.stages.front() ? " (" : ", ") << s.stage << " " << s.runs << " runs " << fixed(s.wall_seconds, 0) << " s"
            << (s.jam_reruns > 0 ? ", " + std::to_string(s.jam_reruns) + " of them after a jam" : std::string());
    out << (r.stages.empty() ? "\n" : ")\n");
    for (const std::string& w : r.warnings) out << "warning: " << w << "\n";
    return out.str();
}

}  // namespace granary::diagnosis
