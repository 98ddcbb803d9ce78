#pragma once
// Test-side reads of a queue database file, and the workers the queue tests claim as.
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "store/queue.hpp"
#include "store/store.hpp"
#include "catalog/study_catalog.hpp"
#include "test_env.hpp"

namespace granary::testing {

// Two workers on different hosts, running the same build.
inline const server::WorkerIdentity kAlice{"alice", "host-a", "abc123"};
inline const server::WorkerIdentity kBob{"bob", "host-b", "abc123"};

// The first column of a query's first row, on an open store.
inline long long store_integer(server::Store& store, const std::string& sql) {
    server::Statement s = store.prepare(sql);
    s.step();
    return s.integer(0);
}
inline double store_real(server::Store& store, const std::string& sql) {
    server::Statement s = store.prepare(sql);
    s.step();
    return s.real(0);
}

inline long long db_count(const std::string& db, const std::string& sql) {
    server::Store store(db);
    return store_integer(store, sql);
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
