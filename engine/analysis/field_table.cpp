// Value conversions, range checks and the object reader of the strict JSON reader (field_table.hpp).
#include "analysis/field_table.hpp"

#include <climits>
#include <cmath>
#include <cstdio>
#include <limits>

namespace granary::analysis {

void fail(const std::string& where, const std::string& reason) { throw DataError(where, reason); }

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

ObjectReader::ObjectReader(const json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) fail(path_.empty() ? "/" : path_, "must be an object");
}

std::string ObjectReader::where(const std::string& key) const { return path_ + "/" + escape_token(key); }

bool ObjectReader::present(const std::string& key) {
    read_.insert(key);
    return object_.contains(key) && !object_.at(key).is_null();
}

const json& ObjectReader::require(const std::string& key) {
    if (!present(key)) fail(where(key), "required");
    return object_.at(key);
}

std::string ObjectReader::string(const std::string& key, std::size_t max_length) {
    std::string s;
    decode(require(key), s, where(key), kCheckedInput);
    if (s.size() > max_length) fail(where(key), "longer than " + std::to_string(max_length) + " characters");
    return s;
}

std::optional<std::string> ObjectReader::optional_string(const std::string& key, std::size_t max_length) {
    if (!present(key)) return std::nullopt;
    return string(key, max_length);
}

double ObjectReader::number(const std::string& key, const Check<double>& check) {
    double v = 0.0;
    decode(require(key), v, where(key), kCheckedInput);
    if (check)
        if (auto why = check(v)) fail(where(key), *why);
    return v;
}

std::optional<double> ObjectReader::optional_number(const std::string& key, const Check<double>& check) {
    if (!present(key)) return std::nullopt;
    return number(key, check);
}

std::int64_t ObjectReader::integer(const std::string& key) {
    long long v = 0;
    decode(require(key), v, where(key), kCheckedInput);
    return v;
}

std::optional<std::int64_t> ObjectReader::optional_integer(const std::string& key) {
    if (!present(key)) return std::nullopt;
    return integer(key);
}

bool ObjectReader::boolean(const std::string& key) {
    bool v = false;
    decode(require(key), v, where(key), kCheckedInput);
    return v;
}

std::optional<bool> ObjectReader::optional_boolean(const std::string& key) {
    if (!present(key)) return std::nullopt;
    return boolean(key);
}

const json& ObjectReader::object(const std::string& key) {
    const json& v = require(key);
    if (!v.is_object()) fail(where(key), "must be an object");
    return v;
}

void ObjectReader::finish() const {
    for (const auto& [key, value] : object_.items())
        if (!read_.contains(key)) fail(where(key), "unknown field");
}

}  // namespace granary::analysis
