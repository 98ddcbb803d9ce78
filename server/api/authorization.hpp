#pragma once
// Who may make a request (server/API.md, "Threat model"): the decision alone, from what any
// transport can hand over, so that it does not depend on the HTTP library.
#include <string>
#include <string_view>
#include <vector>

namespace granary::server {

struct AuthPolicy {
    std::string token;              // the bearer token (GRANARY_TOKEN)
    bool protect_reads = false;     // false: GET/HEAD from a loopback address need no token
};

struct AuthDecision {
    bool allowed = false;
    int status = 0;                 // when refused: 400 (ambiguous credentials) or 401
    std::string field;              // "Authorization"
    std::string reason;
};

// authorization: every value of the request's Authorization headers, in order. The scheme is
// case-insensitive (RFC 7235 section 2.1); more than one header is refused rather than
// guessing which one counts. /healthz is always open.
AuthDecision authorize(const AuthPolicy& policy, std::string_view method, std::string_view path,
                       std::string_view remote_address, const std::vector<std::string>& authorization);

bool is_loopback_address(const std::string& address);

}  // namespace granary::server
