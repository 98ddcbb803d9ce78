#pragma once
// Bad input anywhere in the analysis layer: DataError naming the offending field and the reason.
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

namespace granary::analysis {

struct DataError : std::invalid_argument {
    std::string field, reason;
    DataError(std::string f, std::string r)
        : std::invalid_argument(f + ": " + r), field(std::move(f)), reason(std::move(r)) {}
};

// Shared input checks; each throws DataError(field or field[i], ...) on failure.
void require_finite(double value, const std::string& field);
void require_finite(std::span<const double> values, const std::string& field);
void require_same_size(std::size_t size, std::size_t expected, const std::string& field);
void require_strictly_increasing(std::span<const double> values, const std::string& field);

}  // namespace granary::analysis
