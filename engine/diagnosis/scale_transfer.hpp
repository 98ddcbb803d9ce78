#pragma once
// A diagnosis fitted at a reduced scale and confirmed at the measured one. At the thesis rig's
// full fill a run costs hours, and a diagnosis makes 17-40 of them. Here every stage of
// diagnose() runs on the matched cases shrunk by options.fit_scale (silo::rescaled: the fill x
// fit_scale, bin, hopper and insertion region x fit_scale^(1/3), the outlet kept, so the flow rate
// and the curves phi_F/phi_F0 against M/M0 stay comparable with the measured ones); then, at the
// cases' own scale, confirm_replicates runs per matched case of the baseline and of each cause the
// reduced diagnosis named, at its reduced-scale fitted parameters, with the baseline's seeds
// (common random numbers). The fit carries over when, at the measured scale and over every
// matched case, the cause improves on the baseline by the rule a held-out improvement is judged
// by (verdict.hpp, judge: beyond improvement_z times its noise, and explaining the excess misfit
// or leaving one within noise), the baseline's own spread as the error model.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "diagnosis/diagnosis.hpp"

namespace granary::diagnosis {

struct ScaleConfirmation {
    CandidateResult candidate;   // name, fitted (reduced scale); its scores at the measured scale:
                                 // held_out_baseline / held_out_score over every matched case,
                                 // improvement, improvement_z, significant, explains, note
    ModelComparison at_scale;    // the candidate at the measured scale, every matched case
    bool carries_over = false;   // candidate.explains
};

struct ScaleTransferReport {
    double fit_scale = 1.0;
    DiagnosisReport reduced;                       // the diagnosis on the reduced cases
    ModelComparison baseline_at_scale;             // the baseline at the measured scale
    std::vector<ScaleConfirmation> confirmations;  // one per cause of reduced.verdict
    bool carries_over = false;                     // a cause was named and every one carries over
    std::string summary;
    int runs_reduced = 0, runs_at_scale = 0;
    int runs_reused = 0;   // of both parts, taken from runs the runner already had (set by its owner)
    double reduced_seconds = 0.0, at_scale_seconds = 0.0;   // wall time of each part
};

// Throws DiagnosisError as diagnose() does, and "/fit_scale" when it is not below 1 or a case
// cannot be shrunk (STL walls); DiagnosisCancelled when stopped. The progress stages are the
// reduced diagnosis's, then "confirm".
ScaleTransferReport diagnose_across_scales(const std::vector<SiloCase>& baseline_cases,
                                           const analysis::MeasuredDataset& measured, const DiagnosisOptions& options,
                                           const DiagnosisRunner& runner, const DiagnosisProgressFn& progress = {});

// The reduced diagnosis's report (report.hpp) with "scale_transfer" added, "runs" and
// "runs_reused" counting both parts; its text likewise.
nlohmann::json to_json(const ScaleTransferReport& report);
std::string to_text(const ScaleTransferReport& report);

}  // namespace granary::diagnosis
