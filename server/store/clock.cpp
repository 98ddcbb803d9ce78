#include "store/clock.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <random>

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

namespace {

class SystemClock final : public Clock {
public:
    SystemClock() {
        std::ifstream in("/proc/sys/kernel/random/boot_id");
        std::getline(in, boot_id_);   // empty where unreadable: a reboot is then told by the clock going back
    }
    double wall_s() const override { return now_unix(); }
    double monotonic_s() const override {
        timespec ts{};
        clock_gettime(CLOCK_MONOTONIC, &ts);   // one clock for every process of this machine
        return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
    std::string boot_id() const override { return boot_id_; }
    double uniform() const override {
        thread_local std::mt19937_64 engine{std::random_device{}()};
        return std::uniform_real_distribution<double>(0.0, 1.0)(engine);
    }

private:
    std::string boot_id_;
};

}  // namespace

const Clock& system_clock() {
    static const SystemClock clock;
    return clock;
}

}  // namespace granary::server
