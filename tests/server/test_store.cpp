// The SQLite store: migrations, schema_version, pragmas, refusal of a newer schema.
#include <gtest/gtest.h>

#include "store/store.hpp"
#include "support/test_env.hpp"

namespace granary::server {
namespace {

using testing::TempDir;

std::string pragma(Store& store, const std::string& name) {
    Statement s = store.prepare("PRAGMA " + name);
    EXPECT_TRUE(s.step());
    return s.text(0);
}

TEST(Store, FreshDatabaseGetsEveryMigrationAndTheRightPragmas) {
    TempDir dir;
    Store store(dir.file("g.db"));
    EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
    EXPECT_GE(Store::latest_schema_version(), 1);
    EXPECT_EQ(pragma(store, "journal_mode"), "wal");
    EXPECT_EQ(pragma(store, "foreign_keys"), "1");
    EXPECT_GE(std::stoi(pragma(store, "busy_timeout")), 1000);
    for (const char* table : {"studies", "jobs", "attempts", "progress", "results", "segregation_samples",
                              "time_samples", "measured_datasets", "schema_version", "meta"}) {
        Statement s = store.prepare("SELECT COUNT(*) FROM sqlite_master WHERE name = ?");
        s.bind(table).step();
        EXPECT_EQ(s.integer(0), 1) << table;
    }
    EXPECT_EQ(store.instance_id().size(), 16u);
}

TEST(Store, ReopeningAppliesNothingTwiceAndKeepsTheInstanceId) {
    TempDir dir;
    std::string id;
    {
        Store store(dir.file("g.db"));
        id = store.instance_id();
    }
    Store again(dir.file("g.db"));
    Statement s = again.prepare("SELECT COUNT(*) FROM schema_version");
    s.step();
    EXPECT_EQ(s.integer(0), Store::migration_count());
    EXPECT_EQ(again.instance_id(), id);
}

TEST(Store, RefusesADatabaseFromANewerBuild) {
    TempDir dir;
    {
        Store store(dir.file("g.db"));
        store.exec("INSERT INTO schema_version (version, name, applied_at) VALUES (999, 'future', 0)");
    }
    try {
        Store store(dir.file("g.db"));
        FAIL() << "opened a database with a newer schema";
    } catch (const StoreError& e) {
        EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
    }
}

TEST(Store, ForeignKeysAreEnforced) {
    TempDir dir;
    Store store(dir.file("g.db"));
    EXPECT_THROW(store.exec("INSERT INTO jobs (study_id, case_index, case_name, replicate, diameter_ratio,"
                            " fines_fraction, seed, threads, case_json, max_failures, created_at, updated_at)"
                            " VALUES (42, 0, 'x', 0, 2, 0.1, 1, 1, '{}', 3, 0, 0)"),
                 StoreError);
}

TEST(Store, WriteRollsBackWhenTheBodyThrows) {
    TempDir dir;
    Store store(dir.file("g.db"));
    EXPECT_THROW(store.write([&] {
        store.exec("INSERT INTO meta (key, value) VALUES ('k', 'v')");
        throw std::runtime_error("boom");
    }),
                 std::runtime_error);
    Statement s = store.prepare("SELECT COUNT(*) FROM meta WHERE key = 'k'");
    s.step();
    EXPECT_EQ(s.integer(0), 0);
}

TEST(Store, CheckpointDirectoryLivesNextToTheDatabase) {
    EXPECT_EQ(checkpoint_dir_for("/data/runs/granary.db"), "/data/runs/granary-checkpoints");
    EXPECT_EQ(checkpoint_dir_for("granary.db"), "granary-checkpoints");
}

}  // namespace
}  // namespace granary::server
