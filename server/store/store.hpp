#pragma once
// SQLite wrapper: one connection, prepared statements, IMMEDIATE write transactions, and the
// embedded schema migrations (schema/migrations) applied when the file is opened.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

struct sqlite3;
struct sqlite3_stmt;

namespace granary::server {

// Bytes bound as a BLOB (bind(Blob{bytes})); read back with Statement::blob.
struct Blob {
    std::string_view bytes;
};

struct StoreError : std::runtime_error {
    int code;   // SQLite extended result code, 0 when not from SQLite
    StoreError(const std::string& what, int c) : std::runtime_error(what), code(c) {}
};

class Statement {
public:
    Statement(sqlite3* db, std::string_view sql);
    ~Statement();
    Statement(Statement&& other) noexcept;
    Statement(const Statement&) = delete;
    Statement& operator=(const Statement&) = delete;
    Statement& operator=(Statement&&) = delete;

    // Binds parameters ?1..?n in order. Accepts integers, bool, floating point, strings,
    // nullptr and std::optional of those (nullopt binds NULL).
    template <class... Args>
    Statement& bind(const Args&... args) {
        int index = 0;
        (bind_one(++index, args), ...);
        return *this;
    }

    void reset();   // ready to bind and run again
    bool step();    // true while a row is available
    void run();     // steps to completion; for statements without result rows

    std::int64_t integer(int column) const;
    double real(int column) const;
    std::string text(int column) const;
    std::string blob(int column) const;
    bool is_null(int column) const;
    std::optional<std::int64_t> opt_integer(int column) const;
    std::optional<double> opt_real(int column) const;
    std::optional<std::string> opt_text(int column) const;

private:
    template <class T>
    struct is_optional : std::false_type {};
    template <class T>
    struct is_optional<std::optional<T>> : std::true_type {};

    template <class T>
    void bind_one(int index, const T& value) {
        if constexpr (std::is_same_v<T, std::nullptr_t>) {
            bind_null(index);
        } else if constexpr (is_optional<T>::value) {
            if (value) bind_one(index, *value); else bind_null(index);
        } else if constexpr (std::is_same_v<T, Blob>) {
            bind_blob(index, value.bytes);
        } else if constexpr (std::is_same_v<T, bool>) {
            bind_int(index, value ? 1 : 0);
        } else if constexpr (std::is_integral_v<T>) {
            bind_int(index, static_cast<std::int64_t>(value));   // uint64 round-trips bit-exactly
        } else if constexpr (std::is_floating_point_v<T>) {
            bind_real(index, static_cast<double>(value));
        } else {
            bind_text(index, std::string_view(value));
        }
    }
    void bind_null(int index);
    void bind_int(int index, std::int64_t value);
    void bind_real(int index, double value);
    void bind_text(int index, std::string_view value);
    void bind_blob(int index, std::string_view value);
    void check(int rc, const char* what) const;

    sqlite3* db_;
    sqlite3_stmt* stmt_ = nullptr;
};

struct StoreOptions {
    int busy_timeout_ms = 20000;   // how long a writer waits for another's transaction
};

class Store {
public:
    // Opens (creating if needed) the database file, turns on WAL, foreign keys and the busy
    // timeout, and applies any migration newer than the file's schema_version.
    explicit Store(const std::string& path, StoreOptions options = {});
    ~Store();
    Store(Store&& other) noexcept;
    Store(const Store&) = delete;
    Store& operator=(const Store&) = delete;
    Store& operator=(Store&&) = delete;

    Statement prepare(std::string_view sql);
    void exec(std::string_view sql);   // one or more statements without result rows
    std::int64_t last_insert_id() const;
    int changes() const;

    int schema_version();
    std::string instance_id();          // random per database file, from the meta table
    const std::string& path() const { return path_; }

    // The one way to write: fn runs inside BEGIN IMMEDIATE .. COMMIT, rolled back if it throws.
    // IMMEDIATE takes the write lock up front, so a read-then-update never deadlocks on upgrade.
    template <class Fn>
    auto write(Fn&& fn) -> decltype(fn()) {
        Transaction t(*this, "BEGIN IMMEDIATE");
        if constexpr (std::is_void_v<decltype(fn())>) {
            fn();
            t.commit();
        } else {
            auto value = fn();
            t.commit();
            return value;
        }
    }

    // fn runs inside a deferred transaction: one consistent snapshot for several queries.
    template <class Fn>
    auto read(Fn&& fn) -> decltype(fn()) {
        Transaction t(*this, "BEGIN");
        if constexpr (std::is_void_v<decltype(fn())>) {
            fn();
            t.commit();
        } else {
            auto value = fn();
            t.commit();
            return value;
        }
    }

    // Latest schema version this build knows, and how many migrations lead to it (versions
    // may have gaps: each branch of the schema takes its own number).
    static int latest_schema_version();
    static int migration_count();

private:
    class Transaction {
    public:
        Transaction(Store& store, const char* begin);
        ~Transaction();
        void commit();
    private:
        Store& store_;
        bool open_ = true;
    };

    void configure(const StoreOptions& options);
    void migrate();

    std::string path_;
    sqlite3* db_ = nullptr;
};

// Where checkpoints of jobs in the database at db_path live: "<dir>/<stem>-checkpoints".
std::string checkpoint_dir_for(const std::string& db_path);

}  // namespace granary::server
