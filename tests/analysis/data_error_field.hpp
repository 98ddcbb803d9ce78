#pragma once
// Test helper: the field named by the DataError a call throws, or a marker when it throws none.
#include <string>

#include "analysis/data_error.hpp"

namespace granary::analysis::test {

template <class Call>
std::string data_error_field(Call&& call) {
    try {
        call();
    } catch (const DataError& e) {
        return e.field;
    }
    return "<no DataError>";
}

}  // namespace granary::analysis::test
