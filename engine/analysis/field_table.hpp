#pragma once
// The strict JSON reader: typed values, range checks, and field tables. A Table<T> lists the
// leaf fields of T by JSON pointer; Codec<T> reads an object against it (rejecting unknown
// fields, wrong types and out-of-range values) and writes T back. ObjectReader reads one object
// key by key, for inputs that are not a struct. Every refusal is a DataError naming the JSON
// pointer of the field and the reason. Study files, case payloads, results and the server's
// requests all read through here.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/data_error.hpp"

namespace granary::analysis {

using json = nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& reason);   // throws DataError
std::string escape_token(const std::string& key);   // JSON pointer escaping: ~ -> ~0, / -> ~1
std::string format_number(double v);                // shortest readable form, e.g. 2.16, 3, 1e-05

// Input (study files, requests) is checked strictly; payloads that the engine wrote itself only
// for structure and type, and may carry NaN/inf (written as null / "inf" / "-inf") because
// results can contain them. A complete payload must carry every field: a result missing one is
// not a result (it would read as zeros).
struct ReadMode {
    bool check_ranges = true;
    bool allow_nonfinite = false;
    bool require_all = false;
};
inline constexpr ReadMode kCheckedInput{true, false};
inline constexpr ReadMode kPayload{false, true};
inline constexpr ReadMode kCompletePayload{false, true, true};

// ---- values <-> JSON ----
// An enum is read and written by name: its namespace provides enum_names(E) (found by ADL).
template <class E>
using EnumNames = std::vector<std::pair<E, std::string>>;

void decode(const json& j, double& v, const std::string& where, const ReadMode& m);
void decode(const json& j, int& v, const std::string& where, const ReadMode& m);
void decode(const json& j, long long& v, const std::string& where, const ReadMode& m);
void decode(const json& j, std::uint64_t& v, const std::string& where, const ReadMode& m);
void decode(const json& j, bool& v, const std::string& where, const ReadMode& m);
void decode(const json& j, std::string& v, const std::string& where, const ReadMode& m);
void decode(const json& j, std::optional<std::string>& v, const std::string& where, const ReadMode& m);

json encode(double v);
inline json encode(int v) { return v; }
inline json encode(long long v) { return v; }
inline json encode(std::uint64_t v) { return v; }
inline json encode(bool v) { return v; }
inline json encode(const std::string& v) { return v; }
inline json encode(const std::optional<std::string>& v) { return v ? json(*v) : json(nullptr); }

template <class E>
    requires std::is_enum_v<E>
void decode(const json& j, E& v, const std::string& where, const ReadMode&) {
    std::string choices;
    for (const auto& [value, name] : enum_names(E{})) {
        if (j.is_string() && j.get<std::string>() == name) {
            v = value;
            return;
        }
        choices += (choices.empty() ? "" : ", ") + name;
    }
    fail(where, "must be one of " + choices);
}

template <class E>
    requires std::is_enum_v<E>
json encode(E v) {
    for (const auto& [value, name] : enum_names(E{}))
        if (value == v) return name;
    return nullptr;
}

template <class V>
void decode(const json& j, std::vector<V>& v, const std::string& where, const ReadMode& m) {
    if (!j.is_array()) fail(where, "must be an array");
    std::vector<V> out(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) decode(j[i], out[i], where + "/" + std::to_string(i), m);
    v = std::move(out);
}

template <class V>
json encode(const std::vector<V>& v) {
    json out = json::array();
    for (const V& x : v) out.push_back(encode(x));
    return out;
}

// ---- range checks: return the reason when the value is out of range ----
template <class V>
using Check = std::function<std::optional<std::string>(const V&)>;

Check<double> interval(double lo, double hi, bool lo_open, bool hi_open);  // e.g. (0.05, 1]
Check<double> positive();
Check<double> non_negative();
Check<double> greater_than(double lo);
Check<int> at_least(int lo);
Check<int> between(int lo, int hi);  // [lo, hi]

// ---- fields and tables ----
template <class T>
struct Field {
    std::string path;   // JSON pointer relative to T, e.g. "/geometry/bin_diameter_m"
    std::function<void(T&, const json&, const std::string& where, const ReadMode&)> read;
    std::function<json(const T&)> write;
};

template <class T>
using Table = std::vector<Field<T>>;

// Accessor to a member, usable on const and non-const objects: GRANARY_AT(geometry.bin_diameter_m).
#define GRANARY_AT(member) [](auto& s_) -> auto& { return s_.member; }

template <class T, class Acc, class V = std::remove_cvref_t<std::invoke_result_t<Acc, T&>>>
Field<T> field(std::string path, Acc acc, std::type_identity_t<Check<V>> check = {}) {
    return {std::move(path),
            [acc, check](T& t, const json& j, const std::string& where, const ReadMode& m) {
                V v{};
                decode(j, v, where, m);
                if (check && m.check_ranges)
                    if (auto why = check(v)) fail(where, *why);
                acc(t) = std::move(v);
            },
            [acc](const T& t) { return encode(acc(t)); }};
}

// Adds the fields of a sub-structure S of T under prefix.
template <class T, class S, class Acc>
void mount(Table<T>& into, const std::string& prefix, const Table<S>& sub, Acc acc) {
    for (const Field<S>& f : sub)
        into.push_back({prefix + f.path,
                        [acc, read = f.read](T& t, const json& j, const std::string& w,
                                             const ReadMode& m) { read(acc(t), j, w, m); },
                        [acc, write = f.write](const T& t) { return write(acc(t)); }});
}

using Origins = std::map<std::string, std::string>;   // table path -> pointer where it was set

template <class T>
class Codec {
public:
    explicit Codec(Table<T> fields) : fields_(std::move(fields)) {
        for (std::size_t i = 0; i < fields_.size(); ++i) {
            const std::string& p = fields_[i].path;
            leaves_[p] = i;
            for (std::size_t slash = p.find('/', 1); slash != std::string::npos; slash = p.find('/', slash + 1))
                groups_.insert(p.substr(0, slash));
        }
    }

    // Reads the fields present in obj into target; fields absent keep their value. Keys in
    // skip (top level only) are the caller's business.
    void read(const json& obj, const std::string& where, T& target, const ReadMode& m,
              Origins* origins = nullptr, const std::set<std::string>& skip = {}) const {
        Origins seen_here;
        Origins* seen = origins ? origins : (m.require_all ? &seen_here : nullptr);
        walk(obj, "", where, target, m, seen, skip);
        if (!m.require_all) return;
        for (const Field<T>& f : fields_)
            if (!seen->contains(f.path)) fail(where + f.path, "missing");
    }

    bool has_leaf(const std::string& path) const { return leaves_.contains(path); }

    void read_leaf(const std::string& path, const json& value, const std::string& where, T& target,
                   const ReadMode& m, Origins* origins = nullptr) const {
        fields_[leaves_.at(path)].read(target, value, where, m);
        if (origins) (*origins)[path] = where;
    }

    json write(const T& source) const {
        json out = json::object();
        for (const Field<T>& f : fields_) out[json::json_pointer(f.path)] = f.write(source);
        return out;
    }

    const Table<T>& fields() const { return fields_; }

private:
    void walk(const json& obj, const std::string& path, const std::string& where, T& target,
              const ReadMode& m, Origins* origins, const std::set<std::string>& skip) const {
        if (!obj.is_object()) fail(where.empty() ? "/" : where, "must be an object");
        for (const auto& [key, value] : obj.items()) {
            if (skip.contains(key)) continue;
            const std::string p = path + "/" + escape_token(key);
            const std::string w = where + "/" + escape_token(key);
            if (has_leaf(p))
                read_leaf(p, value, w, target, m, origins);
            else if (groups_.contains(p))
                walk(value, p, w, target, m, origins, {});
            else
                fail(w, "unknown field");
        }
    }

    Table<T> fields_;
    std::map<std::string, std::size_t> leaves_;
    std::set<std::string> groups_;
};

// A vector of sub-structures, each an object read with its own table.
template <class T, class Acc, class S = typename std::remove_cvref_t<std::invoke_result_t<Acc, T&>>::value_type>
Field<T> list_field(std::string path, Acc acc, Table<S> sub) {
    auto codec = std::make_shared<const Codec<S>>(std::move(sub));
    return {std::move(path),
            [acc, codec](T& t, const json& j, const std::string& where, const ReadMode& m) {
                if (!j.is_array()) fail(where, "must be an array");
                std::vector<S> items(j.size());
                for (std::size_t i = 0; i < j.size(); ++i)
                    codec->read(j[i], where + "/" + std::to_string(i), items[i], m);
                acc(t) = std::move(items);
            },
            [acc, codec](const T& t) {
                json out = json::array();
                for (const S& item : acc(t)) out.push_back(codec->write(item));
                return out;
            }};
}

// ---- one object, key by key ----
// For inputs read into locals rather than a struct (requests, configuration): typed getters
// with the same checks as the tables, and finish(), which refuses any key that was not read.
// A key that is absent or null is missing: the getter of a required key refuses it, the
// optional_ getter returns nullopt.
class ObjectReader {
public:
    ObjectReader(const json& object, std::string path);   // path: the object's JSON pointer ("" at the top)

    std::string string(const std::string& key, std::size_t max_length = 4096);
    std::optional<std::string> optional_string(const std::string& key, std::size_t max_length = 4096);
    double number(const std::string& key, const Check<double>& check = {});
    std::optional<double> optional_number(const std::string& key, const Check<double>& check = {});
    std::int64_t integer(const std::string& key);
    std::optional<std::int64_t> optional_integer(const std::string& key);
    bool boolean(const std::string& key);
    std::optional<bool> optional_boolean(const std::string& key);
    const json& object(const std::string& key);
    bool present(const std::string& key);   // marks the key read
    std::string where(const std::string& key) const;   // the key's JSON pointer

    // Every key must have been read: unknown fields are mistakes, not extensions.
    void finish() const;

private:
    const json& require(const std::string& key);

    const json& object_;
    std::string path_;
    std::set<std::string> read_;
};

}  // namespace granary::analysis
