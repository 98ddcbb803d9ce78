#pragma once
// CSV cells (RFC 4180): numbers with 10 significant digits, non-finite as an empty cell; text
// quoted when it holds a comma, a quote, a line break or edge spaces.
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace granary::server {

inline std::string csv_number(double v) {
    if (!std::isfinite(v)) return "";
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.10g", v);
    return buffer;
}

inline std::string csv_text(std::string_view text) {
    const bool quote = text.find_first_of(",\"\r\n") != std::string_view::npos ||
                       (!text.empty() && (text.front() == ' ' || text.back() == ' '));
    if (!quote) return std::string(text);
    std::string out = "\"";
    for (char c : text) {
        if (c == '"') out += '"';
        out += c;
    }
    return out + "\"";
}

// A JSON scalar as a cell: numbers as csv_number, strings quoted as needed, null empty.
inline std::string csv_value(const nlohmann::json& v) {
    if (v.is_number()) return csv_number(v.get<double>());
    if (v.is_string()) return csv_text(v.get<std::string>());
    if (v.is_null()) return "";
    return csv_text(v.dump());
}

}  // namespace granary::server
