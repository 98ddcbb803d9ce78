#pragma once
// A comparison or a diagnosis as JSON (what the service stores), as text (what a person reads)
// and as SVG plots (analysis::render_svg).
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "diagnosis/comparison.hpp"
#include "diagnosis/diagnosis.hpp"

namespace granary::diagnosis {

nlohmann::json to_json(const ModelComparison& comparison);
std::string to_text(const ModelComparison& comparison);
nlohmann::json to_json(const DiagnosisReport& report);
std::string to_text(const DiagnosisReport& report);

// `after`: the same case under a fitted candidate, overlaid.
std::string svg_fines_ratio(const CaseComparison& before, const CaseComparison* after = nullptr,
                            const std::string& after_label = "fitted");
std::string svg_residuals(const CaseComparison& before, const CaseComparison* after = nullptr,
                          const std::string& after_label = "fitted");
std::string svg_flow_rate(const ModelComparison& before, const ModelComparison* after = nullptr,
                          const std::string& after_label = "fitted");

// File name -> SVG: per case "<case>_fines_ratio.svg" and "<case>_residuals.svg" (baseline, and
// the first named cause, or two causes together, overlaid when there is one) and "flow_rate.svg".
std::map<std::string, std::string> diagnosis_plots(const DiagnosisReport& report);

}  // namespace granary::diagnosis
