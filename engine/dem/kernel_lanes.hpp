#pragma once
// How many contacts the pair kernel evaluates side by side: 8 (AVX-512), 4 (AVX2) or 1, the
// widest this CPU runs. Every width gives the same bits (lanes.hpp), so the choice is the
// hardware's, not the run's: it is process-wide and no part of a run's settings or checkpoint.
// GRANARY_KERNEL_LANES=1|4|8 caps it (to time or test the narrower kernels on a wider CPU).
#include <string>

namespace granary::dem {

// 8, 4 or 1: the widest kernel this CPU (and its operating system) runs.
int supported_kernel_lanes();

// A cap: "1", "4" or "8". Throws std::invalid_argument naming GRANARY_KERNEL_LANES otherwise.
int parse_kernel_lanes(const std::string& value);

// The width the pair kernel uses: the supported one, capped by limit_kernel_lanes() or else by
// GRANARY_KERNEL_LANES (read once; an invalid value throws, at every call).
int kernel_lanes();

// Caps the width for this process (tests): 1, 4 or 8; 0 returns to the environment's cap.
void limit_kernel_lanes(int lanes);

}  // namespace granary::dem
