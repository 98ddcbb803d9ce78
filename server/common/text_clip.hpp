#pragma once
// Error texts that the queue stores and a worker reports are bounded: a runaway message (a whole
// log) must not bloat the database or the failure report.
#include <cstddef>
#include <string>

namespace granary::server {

inline constexpr std::size_t kMaxErrorLength = 4000;   // characters

// text, cut after kMaxErrorLength characters and marked "..." where it was cut.
inline std::string clip(const std::string& text) {
    return text.size() <= kMaxErrorLength ? text : text.substr(0, kMaxErrorLength) + "...";
}

}  // namespace granary::server
