#pragma once
// Numbers as the diagnosis's text shows them (reports, summaries, notes).
#include <string>
#include <vector>

#include "diagnosis/candidate_effects.hpp"

namespace granary::diagnosis {

std::string fmt(double v, int digits = 3);          // %g; "n/a" for NaN, "inf" / "-inf"
std::string fixed(double v, int decimals);          // %f
std::string signed_fixed(double v, int decimals);   // %+f
std::string percent(double v);                      // 0.123 -> "+12.3 %"
// "name = value, ..." of a candidate's parameters.
std::string params_text(const std::vector<ParameterSpec>& specs, const std::vector<double>& values);

}  // namespace granary::diagnosis
