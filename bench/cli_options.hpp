#pragma once
// The command lines of the bench programs: numeric values checked whole ("--seeds 2x" or
// "--particles abc" is refused, naming the option, instead of read as 2 or 0), and the walk over
// the arguments.
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace granary::bench {

constexpr int kMaxInt = std::numeric_limits<int>::max();

// parse(text, &used) as std::stoll or std::stod; throws std::invalid_argument naming `option`
// unless all of `text` was read, as a `kind` ("integer", "number").
template <class Parse>
auto option_value(const std::string& option, const std::string& text, const char* kind, Parse&& parse) {
    std::size_t used = 0;
    decltype(parse(text, &used)) v{};
    try {
        v = parse(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size()) throw std::invalid_argument(option + ": '" + text + "' is not " + kind);
    return v;
}

inline long long option_integer(const std::string& option, const std::string& text) {
    return option_value(option, text, "an integer", [](const std::string& t, std::size_t* used) { return std::stoll(t, used); });
}

inline double option_number(const std::string& option, const std::string& text) {
    return option_value(option, text, "a number", [](const std::string& t, std::size_t* used) { return std::stod(t, used); });
}

// An integer option that must lie in [lo, hi] (a count or an index; out of range, it would wrap
// when narrowed to int).
inline int option_int(const std::string& option, const std::string& text, int lo, int hi) {
    const long long v = option_integer(option, text);
    if (v < lo || v > hi)
        throw std::invalid_argument(option + ": " + text + " is out of range, " + std::to_string(lo) + " to " + std::to_string(hi));
    return static_cast<int>(v);
}

inline std::string shortest(double v) {  // 1e+06, 0.5: as %g prints it
    std::ostringstream out;
    out << v;
    return out.str();
}

// A number option that must lie in [lo, hi] (NaN is refused too).
inline double option_number(const std::string& option, const std::string& text, double lo, double hi) {
    const double v = option_number(option, text);
    if (!(v >= lo && v <= hi))
        throw std::invalid_argument(option + ": " + text + " is out of range, " + shortest(lo) + " to " + shortest(hi));
    return v;
}

// Calls handle(argument, value) for each argument in turn; value() takes the next argument as the
// option's value. A missing value, or a std::invalid_argument thrown by handle (a malformed
// number), goes to usage(why), which does not return.
template <class Usage, class Handle>
void parse_arguments(int argc, char** argv, Usage&& usage, Handle&& handle) {
    try {
        for (int i = 1; i < argc; ++i) {
            const std::string a = argv[i];
            auto value = [&]() -> std::string {
                if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
                return argv[++i];
            };
            handle(a, value);
        }
    } catch (const std::invalid_argument& e) {
        usage(e.what());
    }
}

}  // namespace granary::bench
