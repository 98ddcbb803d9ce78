#include "store/store.hpp"

#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "store/clock.hpp"
#include "granary_migrations.hpp"

namespace granary::server {

namespace {

[[noreturn]] void fail(sqlite3* db, int rc, const std::string& what) {
    std::string message = what + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
    throw StoreError(message, rc);
}

}  // namespace

// ---- Statement ------------------------------------------------------------------------

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db) {
    int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr);
    if (rc != SQLITE_OK) fail(db_, rc, "prepare '" + std::string(sql.substr(0, 80)) + "'");
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement::Statement(Statement&& other) noexcept : db_(other.db_), stmt_(other.stmt_) {
    other.stmt_ = nullptr;
}

void Statement::check(int rc, const char* what) const {
    if (rc != SQLITE_OK) fail(db_, rc, what);
}

void Statement::bind_null(int index) { check(sqlite3_bind_null(stmt_, index), "bind"); }
void Statement::bind_int(int index, std::int64_t value) {
    check(sqlite3_bind_int64(stmt_, index, value), "bind");
}
void Statement::bind_real(int index, double value) { check(sqlite3_bind_double(stmt_, index, value), "bind"); }
void Statement::bind_blob(int index, std::string_view value) {
    check(sqlite3_bind_blob64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT), "bind");
}
void Statement::bind_text(int index, std::string_view value) {
    check(sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT, SQLITE_UTF8), "bind");
}

void Statement::reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
}

bool Statement::step() {
    int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, rc, std::string("step '") + std::string(sqlite3_sql(stmt_)).substr(0, 80) + "'");
}

void Statement::run() {
    while (step()) {
    }
}

std::int64_t Statement::integer(int column) const { return sqlite3_column_int64(stmt_, column); }
double Statement::real(int column) const { return sqlite3_column_double(stmt_, column); }
std::string Statement::text(int column) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column))) : std::string();
}
std::string Statement::blob(int column) const {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, column));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column))) : std::string();
}
bool Statement::is_null(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
std::optional<std::int64_t> Statement::opt_integer(int column) const {
    if (is_null(column)) return std::nullopt;
    return integer(column);
}
std::optional<double> Statement::opt_real(int column) const {
    if (is_null(column)) return std::nullopt;
    return real(column);
}
std::optional<std::string> Statement::opt_text(int column) const {
    if (is_null(column)) return std::nullopt;
    return text(column);
}

// ---- Store ----------------------------------------------------------------------------

Store::Store(const std::string& path, StoreOptions options) : path_(path) {
    int rc = sqlite3_open_v2(path.c_str(), &db_,
                             SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
    if (rc != SQLITE_OK) {
        std::string message = "cannot open database '" + path + "': " +
                              (db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc));
        sqlite3_close(db_);
        db_ = nullptr;
        throw StoreError(message, rc);
    }
    try {
        configure(options);
        migrate();
    } catch (...) {
        sqlite3_close(db_);
        db_ = nullptr;
        throw;
    }
}

Store::~Store() {
    if (db_) sqlite3_close(db_);
}

Store::Store(Store&& other) noexcept : path_(std::move(other.path_)), db_(other.db_) { other.db_ = nullptr; }

void Store::configure(const StoreOptions& options) {
    sqlite3_extended_result_codes(db_, 1);
    sqlite3_busy_timeout(db_, options.busy_timeout_ms);
    exec("PRAGMA foreign_keys = ON");
    // Switching to WAL needs a moment of exclusive access; the busy timeout does not cover it
    // when several processes open a new file at once, so retry for a while.
    auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(options.busy_timeout_ms);
    for (;;) {
        try {
            Statement mode = prepare("PRAGMA journal_mode = WAL");
            if (mode.step() && mode.text(0) == "wal") break;
            throw StoreError("database '" + path_ + "' cannot use WAL journal mode", 0);
        } catch (const StoreError& e) {
            if ((e.code & 0xff) != SQLITE_BUSY && (e.code & 0xff) != SQLITE_LOCKED) throw;
            if (std::chrono::steady_clock::now() > deadline) throw;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    }
    exec("PRAGMA synchronous = FULL");   // a committed result or lease survives a power cut
}

int Store::latest_schema_version() {
    int latest = 0;
    for (const auto& m : generated::kMigrations) latest = std::max(latest, m.version);
    return latest;
}

int Store::migration_count() { return static_cast<int>(std::size(generated::kMigrations)); }

void Store::migrate() {
    write([&] {
        exec("CREATE TABLE IF NOT EXISTS schema_version ("
             " version INTEGER PRIMARY KEY, name TEXT NOT NULL, applied_at REAL NOT NULL)");
        int current = schema_version();
        if (current > latest_schema_version()) {
            throw StoreError("database '" + path_ + "' has schema version " + std::to_string(current) +
                                 ", newer than this build knows (" + std::to_string(latest_schema_version()) +
                                 "); use a newer granary",
                             0);
        }
        for (const auto& m : generated::kMigrations) {
            if (m.version <= current) continue;
            try {
                exec(m.sql);
            } catch (const StoreError& e) {
                throw StoreError(std::string("migration ") + m.name + " failed: " + e.what(), e.code);
            }
            prepare("INSERT INTO schema_version (version, name, applied_at) VALUES (?, ?, ?)")
                .bind(m.version, m.name, now_unix())
                .run();
        }
    });
}

Statement Store::prepare(std::string_view sql) { return Statement(db_, sql); }

void Store::exec(std::string_view sql) {
    std::string owned(sql);   // sqlite3_exec needs a terminated string
    char* error = nullptr;
    int rc = sqlite3_exec(db_, owned.c_str(), nullptr, nullptr, &error);
    if (rc != SQLITE_OK) {
        std::string message = error ? error : sqlite3_errstr(rc);
        sqlite3_free(error);
        throw StoreError(message, rc);
    }
}

std::int64_t Store::last_insert_id() const { return sqlite3_last_insert_rowid(db_); }
int Store::changes() const { return sqlite3_changes(db_); }

int Store::schema_version() {
    Statement s = prepare("SELECT COALESCE(MAX(version), 0) FROM schema_version");
    s.step();
    return static_cast<int>(s.integer(0));
}

std::string Store::instance_id() {
    Statement s = prepare("SELECT value FROM meta WHERE key = 'instance_id'");
    if (!s.step()) throw StoreError("database '" + path_ + "' has no instance_id", 0);
    return s.text(0);
}

Store::Transaction::Transaction(Store& store, const char* begin) : store_(store) { store_.exec(begin); }

Store::Transaction::~Transaction() {
    if (open_) sqlite3_exec(store_.db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

void Store::Transaction::commit() {
    store_.exec("COMMIT");
    open_ = false;
}

std::string checkpoint_dir_for(const std::string& db_path) {
    std::filesystem::path p(db_path);
    return (p.parent_path() / (p.stem().string() + "-checkpoints")).string();
}

}  // namespace granary::server
