#pragma once
// Numeric command-line values of the bench programs, checked whole: "--seeds 2x" or
// "--particles abc" is refused, naming the option, instead of read as 2 or 0.
#include <stdexcept>
#include <string>

namespace granary::bench {

// Throws std::invalid_argument naming `option` unless all of `text` is a number of that kind.
inline long long option_integer(const std::string& option, const std::string& text) {
    std::size_t used = 0;
    long long v = 0;
    try {
        v = std::stoll(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size()) throw std::invalid_argument(option + ": '" + text + "' is not an integer");
    return v;
}

inline double option_number(const std::string& option, const std::string& text) {
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size()) throw std::invalid_argument(option + ": '" + text + "' is not a number");
    return v;
}

}  // namespace granary::bench
