#pragma once
// A request the service refuses: which input field is at fault and why. The HTTP layer maps
// the kind to a 4xx status; the CLI maps it to an exit code.
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace granary::server {

enum class ErrorKind { bad_request, unauthorized, not_found, conflict, payload_too_large, not_implemented };

struct ServiceError : std::runtime_error {
    ErrorKind kind;
    std::string field, reason;
    ServiceError(ErrorKind k, std::string f, std::string r)
        : std::runtime_error(f.empty() ? r : f + ": " + r), kind(k), field(std::move(f)), reason(std::move(r)) {}
};

inline ServiceError bad_request(std::string field, std::string reason) {
    return {ErrorKind::bad_request, std::move(field), std::move(reason)};
}
inline ServiceError not_found(std::string field, std::string reason) {
    return {ErrorKind::not_found, std::move(field), std::move(reason)};
}
inline ServiceError conflict(std::string field, std::string reason) {
    return {ErrorKind::conflict, std::move(field), std::move(reason)};
}

// The body of every error response: {"error": {"field": ..., "reason": ...}}.
inline nlohmann::json error_body(const std::string& field, const std::string& reason) {
    return {{"error", {{"field", field}, {"reason", reason}}}};
}

}  // namespace granary::server
