#include "api/authorization.hpp"

#include <cctype>

#include "common/digest.hpp"

namespace granary::server {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t'; }

// The credentials of "Bearer <token>", the scheme in any case; false for another scheme or none.
bool bearer_credentials(std::string_view value, std::string_view& credentials) {
    constexpr std::string_view scheme = "bearer";
    std::size_t begin = 0;
    while (begin < value.size() && is_space(value[begin])) ++begin;
    if (value.size() - begin <= scheme.size()) return false;
    for (std::size_t i = 0; i < scheme.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(value[begin + i])) != scheme[i]) return false;
    std::size_t at = begin + scheme.size();
    if (!is_space(value[at])) return false;
    while (at < value.size() && is_space(value[at])) ++at;
    std::size_t end = value.size();
    while (end > at && is_space(value[end - 1])) --end;
    credentials = value.substr(at, end - at);
    return !credentials.empty();
}

AuthDecision refuse(int status, std::string reason) { return {false, status, "Authorization", std::move(reason)}; }

}  // namespace

bool is_loopback_address(const std::string& a) {
    return a.rfind("127.", 0) == 0 || a == "::1" || a.rfind("::ffff:127.", 0) == 0;
}

AuthDecision authorize(const AuthPolicy& policy, std::string_view method, std::string_view path,
                       std::string_view remote_address, const std::vector<std::string>& authorization) {
    if (path == "/healthz") return {true, 0, "", ""};
    if (authorization.size() > 1)
        return refuse(400, "sent " + std::to_string(authorization.size()) +
                               " times; send one Authorization header");
    const bool read = method == "GET" || method == "HEAD";
    if (read && !policy.protect_reads && is_loopback_address(std::string(remote_address))) return {true, 0, "", ""};
    if (authorization.empty())
        return refuse(401, std::string("missing 'Authorization: Bearer <token>' (the server's GRANARY_TOKEN)") +
                               (read ? "; this server protects reads too" : ""));
    std::string_view credentials;
    if (!bearer_credentials(authorization.front(), credentials))
        return refuse(401, "not a bearer token: expected 'Authorization: Bearer <token>'");
    if (policy.token.empty() || !constant_time_equal(credentials, policy.token))
        return refuse(401, "wrong bearer token");
    return {true, 0, "", ""};
}

}  // namespace granary::server
