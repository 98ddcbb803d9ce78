#include "dem/kernel_lanes.hpp"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <stdexcept>

namespace granary::dem {

int supported_kernel_lanes() {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    static const int lanes = [] {
        __builtin_cpu_init();  // (its checks include the OS saving the wide registers)
        if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")) return 8;
        if (__builtin_cpu_supports("avx2")) return 4;
        return 1;
    }();
    return lanes;
#else
    return 1;
#endif
}

int parse_kernel_lanes(const std::string& value) {
    if (value == "1" || value == "4" || value == "8") return std::stoi(value);
    throw std::invalid_argument("GRANARY_KERNEL_LANES: '" + value + "' is not a kernel width (1, 4 or 8)");
}

namespace {
std::atomic<int> limit{0};  // limit_kernel_lanes(); 0: none

int environment_cap() {
    static const int cap = [] {
        const char* e = std::getenv("GRANARY_KERNEL_LANES");
        return e ? parse_kernel_lanes(e) : 8;
    }();  // (a throw leaves it unset: the next call reads the variable again)
    return cap;
}
}  // namespace

int kernel_lanes() {
    const int cap = limit.load(std::memory_order_relaxed);
    return std::min(supported_kernel_lanes(), cap ? cap : environment_cap());
}

void limit_kernel_lanes(int lanes) {
    if (lanes != 0 && lanes != 1 && lanes != 4 && lanes != 8)
        throw std::invalid_argument("kernel lanes: " + std::to_string(lanes) + " is not a kernel width (1, 4 or 8)");
    limit.store(lanes, std::memory_order_relaxed);
}

}  // namespace granary::dem
