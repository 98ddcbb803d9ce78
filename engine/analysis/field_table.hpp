#pragma once
// Internal to the study code: a small table-driven JSON codec. A Table<T> lists the leaf fields
// of T by JSON pointer; Codec<T> reads an object against it (rejecting unknown fields, wrong
// types and out-of-range values, each named by pointer) and writes T back. Study files, case
// payloads and results all go through it, so every field is read and checked in one place.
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

#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"
#include "silo/study.hpp"

namespace granary::silo::detail {

using json = nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& reason);
std::string escape_token(const std::string& key);   // JSON pointer escaping: ~ -> ~0, / -> ~1
std::string format_number(double v);                // shortest readable form, e.g. 2.16, 3, 1e-05

// Study files are checked strictly; payloads (case, result) only for structure and type, and
// may carry NaN/inf (written as null / "inf" / "-inf") because results can contain them.
// Results must carry every field: a result missing one is not a result (it would read as zeros).
struct ReadMode {
    bool check_ranges = true;
    bool allow_nonfinite = false;
    bool require_all = false;
};
inline constexpr ReadMode kStudyMode{true, false};
inline constexpr ReadMode kPayloadMode{false, true};
inline constexpr ReadMode kResultMode{false, true, true};

// ---- values <-> JSON ----
template <class E>
using EnumNames = std::vector<std::pair<E, std::string>>;
const EnumNames<RollingModel>& enum_names(RollingModel);
const EnumNames<SizeDistribution>& enum_names(SizeDistribution);
const EnumNames<FillingProtocol>& enum_names(FillingProtocol);
const EnumNames<MeshUnit>& enum_names(MeshUnit);

void decode(const json& j, double& v, const std::string& where, const ReadMode& m);
void decode(const json& j, int& v, const std::string& where, const ReadMode& m);
void decode(const json& j, long long& v, const std::string& where, const ReadMode& m);
void decode(const json& j, std::uint64_t& v, const std::string& where, const ReadMode& m);
void decode(const json& j, bool& v, const std::string& where, const ReadMode& m);
void decode(const json& j, std::string& v, const std::string& where, const ReadMode& m);
void decode(const json& j, std::optional<std::string>& v, const std::string& where, const ReadMode& m);
// A mesh: null, or {"sha256": "<64 lowercase hex>"[, "unit": "m" | "mm"]}. A path is refused.
void decode(const json& j, std::optional<MeshRef>& v, const std::string& where, const ReadMode& m);

json encode(double v);
inline json encode(int v) { return v; }
inline json encode(long long v) { return v; }
inline json encode(std::uint64_t v) { return v; }
inline json encode(bool v) { return v; }
inline json encode(const std::string& v) { return v; }
inline json encode(const std::optional<std::string>& v) { return v ? json(*v) : json(nullptr); }
json encode(const std::optional<MeshRef>& v);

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

// Accessor to a member, usable on const and non-const objects: AT(geometry.bin_diameter_m).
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

// ---- the section tables shared by study files and case payloads ----
Table<SiloGeometry> geometry_table();
Table<MaterialSpec> material_table();
Table<ContactSpec> contact_table();        // rolling model and the seven pairs, not the wall material
Table<SpeciesSpec> size_table(bool with_nominal_diameter);  // diameter, distribution, cut bounds
Table<FillingSpec> filling_table();
Table<RunControl> run_table();

const Codec<SiloCase>& case_codec();
std::vector<std::string> study_field_paths();   // every leaf a study file may set

}  // namespace granary::silo::detail
