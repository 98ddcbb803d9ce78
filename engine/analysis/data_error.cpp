#include "analysis/data_error.hpp"

#include <cmath>

namespace granary::analysis {

namespace {
std::string indexed(const std::string& field, std::size_t i) {
    return field + "[" + std::to_string(i) + "]";
}
}  // namespace

void require_finite(double value, const std::string& field) {
    if (!std::isfinite(value)) throw DataError(field, "must be a finite number");
}

void require_finite(std::span<const double> values, const std::string& field) {
    for (std::size_t i = 0; i < values.size(); ++i) require_finite(values[i], indexed(field, i));
}

void require_same_size(std::size_t size, std::size_t expected, const std::string& field) {
    if (size != expected)
        throw DataError(field, "has " + std::to_string(size) + " values, expected " +
                                   std::to_string(expected));
}

void require_strictly_increasing(std::span<const double> values, const std::string& field) {
    for (std::size_t i = 1; i < values.size(); ++i)
        if (!(values[i] > values[i - 1])) throw DataError(indexed(field, i), "must be strictly increasing");
}

}  // namespace granary::analysis
