#pragma once
// Wall-clock time as the queue stores it: Unix seconds (double, UTC).
#include <optional>
#include <string>

namespace granary::server {

double now_unix();
std::string iso8601(double unix_seconds);                 // "2024-05-01T12:00:00.123Z"
std::optional<std::string> iso8601(std::optional<double> unix_seconds);

}  // namespace granary::server
