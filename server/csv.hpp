#pragma once
// CSV cells: numbers with 10 significant digits, non-finite as an empty cell.
#include <cmath>
#include <cstdio>
#include <string>

namespace granary::server {

inline std::string csv_number(double v) {
    if (!std::isfinite(v)) return "";
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.10g", v);
    return buffer;
}

}  // namespace granary::server
