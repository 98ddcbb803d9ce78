// Value conversions and range checks of the study codec (study_fields.hpp).
#include <climits>
#include <cmath>
#include <cstdio>
#include <limits>

#include "silo/study_fields.hpp"

namespace granary::silo::detail {

void fail(const std::string& where, const std::string& reason) { throw StudyError(where, reason); }

std::string escape_token(const std::string& key) {
    std::string out;
    for (char ch : key) {
        if (ch == '~')
            out += "~0";
        else if (ch == '/')
            out += "~1";
        else
            out += ch;
    }
    return out;
}

std::string format_number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

const EnumNames<RollingModel>& enum_names(RollingModel) {
    static const EnumNames<RollingModel> names{{RollingModel::epsd2, "epsd2"},
                                               {RollingModel::cdt, "cdt"},
                                               {RollingModel::epsd, "epsd"},
                                               {RollingModel::none, "none"}};
    return names;
}

const EnumNames<SizeDistribution>& enum_names(SizeDistribution) {
    static const EnumNames<SizeDistribution> names{{SizeDistribution::single, "single"},
                                                   {SizeDistribution::uniform_diameter, "uniform_diameter"},
                                                   {SizeDistribution::uniform_volume, "uniform_volume"}};
    return names;
}

const EnumNames<MeshUnit>& enum_names(MeshUnit) {
    static const EnumNames<MeshUnit> names{{MeshUnit::m, "m"}, {MeshUnit::mm, "mm"}};
    return names;
}

const EnumNames<FillingProtocol>& enum_names(FillingProtocol) {
    static const EnumNames<FillingProtocol> names{{FillingProtocol::stream, "stream"},
                                                  {FillingProtocol::batches, "batches"}};
    return names;
}

void decode(const json& j, double& v, const std::string& where, const ReadMode& m) {
    if (j.is_number()) {
        v = j.get<double>();
        if (!std::isfinite(v) && !m.allow_nonfinite) fail(where, "must be a finite number");
        return;
    }
    if (m.allow_nonfinite) {
        if (j.is_null()) {
            v = std::numeric_limits<double>::quiet_NaN();
            return;
        }
        if (j == "inf" || j == "-inf") {
            v = (j == "inf" ? 1.0 : -1.0) * std::numeric_limits<double>::infinity();
            return;
        }
    }
    fail(where, "must be a number");
}

json encode(double v) {
    if (std::isnan(v)) return nullptr;   // JSON has no NaN or inf
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    return v;
}

namespace {
// Integers arrive as signed or unsigned JSON numbers; both are read into [lo, hi].
long long integer_in(const json& j, long long lo, long long hi, const std::string& where) {
    if (!j.is_number_integer()) fail(where, "must be an integer");
    if (j.is_number_unsigned() && j.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
        fail(where, "integer too large");
    const long long x = j.get<long long>();
    if (x < lo || x > hi) fail(where, "integer out of range");
    return x;
}
}  // namespace

void decode(const json& j, int& v, const std::string& where, const ReadMode&) {
    v = static_cast<int>(integer_in(j, INT_MIN, INT_MAX, where));
}

void decode(const json& j, long long& v, const std::string& where, const ReadMode&) {
    v = integer_in(j, LLONG_MIN, LLONG_MAX, where);
}

void decode(const json& j, std::uint64_t& v, const std::string& where, const ReadMode&) {
    if (j.is_number_unsigned()) {
        v = j.get<std::uint64_t>();
        return;
    }
    v = static_cast<std::uint64_t>(integer_in(j, 0, LLONG_MAX, where));
}

void decode(const json& j, bool& v, const std::string& where, const ReadMode&) {
    if (!j.is_boolean()) fail(where, "must be true or false");
    v = j.get<bool>();
}

void decode(const json& j, std::string& v, const std::string& where, const ReadMode&) {
    if (!j.is_string()) fail(where, "must be a string");
    v = j.get<std::string>();
}

void decode(const json& j, std::optional<std::string>& v, const std::string& where, const ReadMode&) {
    if (j.is_null())
        v.reset();
    else if (j.is_string())
        v = j.get<std::string>();
    else
        fail(where, "must be a string or null");
}

Check<double> interval(double lo, double hi, bool lo_open, bool hi_open) {
    const std::string text = std::string(lo_open ? "(" : "[") + format_number(lo) + ", " +
                             format_number(hi) + (hi_open ? ")" : "]");
    return [=](const double& v) -> std::optional<std::string> {
        const bool above = lo_open ? v > lo : v >= lo;
        const bool below = hi_open ? v < hi : v <= hi;
        if (above && below) return std::nullopt;
        return format_number(v) + " is outside " + text;
    };
}

Check<double> greater_than(double lo) {
    return [lo](const double& v) -> std::optional<std::string> {
        if (v > lo) return std::nullopt;
        return "must be > " + format_number(lo) + " (got " + format_number(v) + ")";
    };
}

Check<double> positive() { return greater_than(0.0); }

Check<double> non_negative() {
    return [](const double& v) -> std::optional<std::string> {
        if (v >= 0.0) return std::nullopt;
        return "must be >= 0 (got " + format_number(v) + ")";
    };
}

Check<int> at_least(int lo) {
    return [lo](const int& v) -> std::optional<std::string> {
        if (v >= lo) return std::nullopt;
        return "must be >= " + std::to_string(lo) + " (got " + std::to_string(v) + ")";
    };
}

Check<int> between(int lo, int hi) {
    return [lo, hi](const int& v) -> std::optional<std::string> {
        if (v >= lo && v <= hi) return std::nullopt;
        return "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " + std::to_string(v) + ")";
    };
}

// A path would make whoever runs the case open a file of its own host: meshes travel as content.
void decode(const json& j, std::optional<MeshRef>& v, const std::string& where, const ReadMode& m) {
    if (j.is_null()) {
        v.reset();
        return;
    }
    if (j.is_string())
        fail(where, "a mesh is named by its content, {\"sha256\": \"<64 hex digits>\"[, \"unit\": \"mm\"]}, "
                    "never by a path (granary submit and granary run upload the file a study file names)");
    if (!j.is_object()) fail(where, "must be {\"sha256\": ...} or null");
    MeshRef ref;
    for (const auto& [key, value] : j.items()) {
        const std::string at = where + "/" + escape_token(key);
        if (key == "sha256") {
            if (!value.is_string() || !is_sha256_hex(value.get<std::string>()))
                fail(at, "must be the SHA-256 of the STL file: 64 lowercase hex digits");
            ref.sha256 = value.get<std::string>();
        } else if (key == "unit") {
            decode(value, ref.unit, at, m);
        } else if (key == "path") {
            fail(at, "a path is read by granary submit and granary run only; send {\"sha256\": ...}");
        } else {
            fail(at, "unknown field (a mesh reference has sha256 and unit)");
        }
    }
    if (ref.sha256.empty()) fail(where + "/sha256", "required");
    v = std::move(ref);
}

json encode(const std::optional<MeshRef>& v) {
    if (!v) return nullptr;
    return {{"sha256", v->sha256}, {"unit", encode(v->unit)}};
}

}  // namespace granary::silo::detail
