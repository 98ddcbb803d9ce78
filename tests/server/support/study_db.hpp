#pragma once
// Test-side reads of a queue database file.
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "store.hpp"
#include "study_catalog.hpp"
#include "test_env.hpp"

namespace granary::testing {

inline long long db_count(const std::string& db, const std::string& sql) {
    server::Store store(db);
    server::Statement s = store.prepare(sql);
    s.step();
    return s.integer(0);
}

inline std::int64_t submit_to_db(const std::string& db, const std::string& study_text) {
    server::Store store(db);
    return server::StudyCatalog(store).submit({study_text, "study.json", std::nullopt}, server::SubmitPolicy{})["id"];
}

// Lines the fake runner logs at each start: (case, replicate, first step, pid).
struct FakeStart {
    std::string name;
    int replicate, step, pid;
};
inline std::vector<FakeStart> fake_starts(const std::string& log) {
    std::vector<FakeStart> out;
    std::istringstream in(read_text(log));
    FakeStart s;
    while (in >> s.name >> s.replicate >> s.step >> s.pid) out.push_back(s);
    return out;
}

}  // namespace granary::testing
