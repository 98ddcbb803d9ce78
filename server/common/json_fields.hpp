#pragma once
// Request bodies: the engine's strict object reader (analysis/field_table.hpp) with its refusals
// as bad_request, and the parsing of a body into JSON.
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "analysis/field_table.hpp"
#include "common/errors.hpp"

namespace granary::server {

// analysis::ObjectReader whose DataError reaches the caller as ServiceError (bad_request), the
// error every request handler maps to its response.
class FieldReader {
    template <class Read>
    static std::invoke_result_t<Read> as_bad_request(Read&& read) {
        try {
            return read();
        } catch (const analysis::DataError& e) {
            throw bad_request(e.field, e.reason);
        }
    }

public:
    FieldReader(const nlohmann::json& object, std::string path)
        : reader_(as_bad_request([&] { return analysis::ObjectReader(object, std::move(path)); })) {}

    std::string string(const std::string& key, std::size_t max_length = 4096) {
        return as_bad_request([&] { return reader_.string(key, max_length); });
    }
    std::optional<std::string> optional_string(const std::string& key, std::size_t max_length = 4096) {
        return as_bad_request([&] { return reader_.optional_string(key, max_length); });
    }
    double number(const std::string& key) {
        return as_bad_request([&] { return reader_.number(key); });
    }
    std::optional<double> optional_number(const std::string& key) {
        return as_bad_request([&] { return reader_.optional_number(key); });
    }
    std::int64_t integer(const std::string& key) {
        return as_bad_request([&] { return reader_.integer(key); });
    }
    std::optional<std::int64_t> optional_integer(const std::string& key) {
        return as_bad_request([&] { return reader_.optional_integer(key); });
    }
    bool boolean(const std::string& key) {
        return as_bad_request([&] { return reader_.boolean(key); });
    }
    std::optional<bool> optional_boolean(const std::string& key) {
        return as_bad_request([&] { return reader_.optional_boolean(key); });
    }
    const nlohmann::json& object(const std::string& key) {
        return as_bad_request([&]() -> const nlohmann::json& { return reader_.object(key); });
    }
    bool present(const std::string& key) { return reader_.present(key); }
    std::string where(const std::string& key) const { return reader_.where(key); }
    void finish() const {
        as_bad_request([&] { reader_.finish(); });
    }

private:
    analysis::ObjectReader reader_;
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
