#pragma once
// Test helpers: what the DataError a call throws names (its field, or "field: reason"), or a
// marker when it throws none.
#include <string>

#include "analysis/data_error.hpp"

namespace granary::analysis::test {

template <class Call, class Describe>
std::string describe_data_error(Call&& call, Describe describe) {
    try {
        call();
    } catch (const DataError& e) {
        return describe(e);
    }
    return "<no DataError>";
}

template <class Call>
std::string data_error_field(Call&& call) {
    return describe_data_error(call, [](const DataError& e) { return e.field; });
}

template <class Call>
std::string data_error_text(Call&& call) {   // "field: reason"
    return describe_data_error(call, [](const DataError& e) { return e.field + ": " + e.reason; });
}

}  // namespace granary::analysis::test
