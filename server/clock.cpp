#include "clock.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace granary::server {

double now_unix() {
    using namespace std::chrono;
    return duration<double>(system_clock::now().time_since_epoch()).count();
}

std::string iso8601(double unix_seconds) {
    double whole = std::floor(unix_seconds);
    auto t = static_cast<std::time_t>(whole);
    int millis = static_cast<int>(std::lround((unix_seconds - whole) * 1000.0));
    if (millis == 1000) {
        ++t;
        millis = 0;
    }
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                  tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, millis);
    return buffer;
}

std::optional<std::string> iso8601(std::optional<double> unix_seconds) {
    if (!unix_seconds) return std::nullopt;
    return iso8601(*unix_seconds);
}

}  // namespace granary::server
