#include "diagnosis/text_format.hpp"

#include <cmath>
#include <cstdio>

namespace granary::diagnosis {

std::string fmt(double v, int digits) {
    if (std::isnan(v)) return "n/a";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char b[64];
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    return b;
}
std::string fixed(double v, int decimals) {
    if (!std::isfinite(v)) return fmt(v);
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
    return b;
}
std::string signed_fixed(double v, int decimals) {
    if (!std::isfinite(v)) return fmt(v);
    char b[64];
    std::snprintf(b, sizeof b, "%+.*f", decimals, v);
    return b;
}
std::string percent(double v) { return std::isfinite(v) ? signed_fixed(100.0 * v, 1) + " %" : fmt(v); }

std::string params_text(const std::vector<ParameterSpec>& specs, const std::vector<double>& values) {
    std::string s;
    for (std::size_t i = 0; i < specs.size() && i < values.size(); ++i) {
        if (i) s += ", ";
        s += specs[i].name + " = " + fmt(values[i], 3);
    }
    return s;
}

}  // namespace granary::diagnosis
