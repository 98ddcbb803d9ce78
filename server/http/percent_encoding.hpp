#pragma once
// Percent-decoding of request targets (RFC 3986), shared by the connection layer (path and
// params) and the API's strict query parsing.
#include <optional>
#include <string>
#include <string_view>

#include <httplib.h>

namespace granary::server::http {

// nullopt when a '%' is not followed by two hex digits. In a query, '+' stands for a space.
std::optional<std::string> percent_decode(std::string_view text, bool plus_is_space);

// The query string of a target ("/p?a=1&b" -> {a: 1, b: ""}). Pairs that do not decode are
// kept as sent: the API re-parses the target itself and names such a parameter in its error.
httplib::Params query_params(std::string_view target);

}  // namespace granary::server::http
