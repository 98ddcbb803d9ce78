#pragma once
// A sampled curve y(x), the common currency of segregation curves, metrics and plots.
#include <vector>

namespace granary::analysis {

struct Curve {
    std::vector<double> x;
    std::vector<double> y;
    bool operator==(const Curve&) const = default;
};

}  // namespace granary::analysis
