#pragma once
// Strict reading of a JSON object from a request: typed getters that name the offending field
// (as a JSON pointer) and finish(), which rejects any key that was not read.
#include <cmath>
#include <cstdint>
#include <optional>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "common/errors.hpp"

namespace granary::server {

class FieldReader {
public:
    FieldReader(const nlohmann::json& object, std::string path) : object_(object), path_(std::move(path)) {
        if (!object_.is_object()) throw bad_request(path_.empty() ? "/" : path_, "must be a JSON object");
    }

    std::string string(const std::string& key, std::size_t max_length = 4096) {
        const auto& v = require(key);
        if (!v.is_string()) throw bad_request(where(key), "must be a string");
        auto s = v.get<std::string>();
        if (s.size() > max_length)
            throw bad_request(where(key), "longer than " + std::to_string(max_length) + " characters");
        return s;
    }
    std::optional<std::string> optional_string(const std::string& key, std::size_t max_length = 4096) {
        if (!present(key)) return std::nullopt;
        return string(key, max_length);
    }
    double number(const std::string& key) {
        const auto& v = require(key);
        if (!v.is_number()) throw bad_request(where(key), "must be a number");
        double d = v.get<double>();
        if (!std::isfinite(d)) throw bad_request(where(key), "must be finite");
        return d;
    }
    std::optional<double> optional_number(const std::string& key) {   // absent or null: nullopt
        if (!present(key)) return std::nullopt;
        return number(key);
    }
    std::int64_t integer(const std::string& key) {
        const auto& v = require(key);
        if (!v.is_number_integer()) throw bad_request(where(key), "must be an integer");
        if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))
            throw bad_request(where(key), "out of range");
        return v.get<std::int64_t>();
    }
    std::optional<std::int64_t> optional_integer(const std::string& key) {
        if (!present(key)) return std::nullopt;
        return integer(key);
    }
    bool boolean(const std::string& key) {
        const auto& v = require(key);
        if (!v.is_boolean()) throw bad_request(where(key), "must be true or false");
        return v.get<bool>();
    }
    std::optional<bool> optional_boolean(const std::string& key) {
        if (!present(key)) return std::nullopt;
        return boolean(key);
    }
    const nlohmann::json& object(const std::string& key) {
        const auto& v = require(key);
        if (!v.is_object()) throw bad_request(where(key), "must be a JSON object");
        return v;
    }
    bool present(const std::string& key) {
        read_.insert(key);
        return object_.contains(key) && !object_.at(key).is_null();
    }
    std::string where(const std::string& key) const { return path_ + "/" + key; }

    // Every key must have been read: unknown fields are mistakes, not extensions.
    void finish() const {
        for (const auto& [key, value] : object_.items())
            if (!read_.count(key)) throw bad_request(where(key), "unknown field");
    }

private:
    const nlohmann::json& require(const std::string& key) {
        read_.insert(key);
        if (!object_.contains(key) || object_.at(key).is_null()) throw bad_request(where(key), "is required");
        return object_.at(key);
    }

    const nlohmann::json& object_;
    std::string path_;
    std::set<std::string> read_;
};

// Refuses JSON nested deeper than max_depth before it is parsed: a megabyte of "[[[[" must
// not exhaust the stack of a request thread.
inline void check_json_depth(const std::string& text, const std::string& field, int max_depth = 64) {
    int depth = 0;
    bool in_string = false, escaped = false;
    for (char c : text) {
        if (in_string) {
            if (escaped) escaped = false;
            else if (c == '\\') escaped = true;
            else if (c == '"') in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            if (++depth > max_depth)
                throw bad_request(field, "JSON nested deeper than " + std::to_string(max_depth) + " levels");
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
}

// Parses a request body as JSON; an empty body is {} when allow_empty.
inline nlohmann::json parse_body(const std::string& body, bool allow_empty = false) {
    if (allow_empty && body.find_first_not_of(" \t\r\n") == std::string::npos) return nlohmann::json::object();
    check_json_depth(body, "body");
    try {
        return nlohmann::json::parse(body);
    } catch (const nlohmann::json::parse_error& e) {
        throw bad_request("body", std::string("malformed JSON: ") + e.what());
    }
}

}  // namespace granary::server
