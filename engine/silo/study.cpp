// Study files (schema/study-format.md): read the base sections, overlay each entry of "cases",
// expand the matrix and the replicates, then check every expanded case as a whole.
#include "silo/study.hpp"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <set>

#include "silo/grain_shape.hpp"
#include "silo/time_step_check.hpp"
#include "analysis/field_table.hpp"
#include "silo/case_fields.hpp"

#define AT(member) GRANARY_AT(member)

namespace granary::silo {
namespace {

using analysis::fail;
using analysis::format_number;
using json = nlohmann::json;

constexpr long long kMaxParticles = 5'000'000;   // ~1 KB each in the engine: about 5 GB, under 8 GiB
constexpr std::size_t kMaxCases = 1000;
constexpr double kMaxSamples = 1e6;              // mass-vs-time records of one discharge

// What a study file describes before scaling and matrix expansion.
struct Draft {
    SiloCase c;                     // DR, fines fraction, scale, geometry, contact, filling, run
    SpeciesSpec coarse{.name = "coarse"};
    SpeciesSpec fines{.name = "fines"};   // nominal diameter = coarse diameter / DR
    double fill_mass_kg = 2.274;    // before scale (thesis case C)
    int replicates = 1;
    analysis::Origins origin;

    // Where a field was set (a pointer into the file), or its own path if left at the default.
    std::string at(const std::string& path) const {
        auto it = origin.find(path);
        return it == origin.end() ? path : it->second;
    }
};

const analysis::Codec<Draft>& study_codec() {
    static const analysis::Codec<Draft> codec([] {
        using analysis::field;
        using analysis::mount;
        analysis::Table<Draft> t{
            field<Draft>("/particles/diameter_ratio", AT(c.diameter_ratio), analysis::greater_than(1)),
            field<Draft>("/particles/fines_fraction", AT(c.fines_fraction),
                         analysis::interval(0, 1, false, false)),
            field<Draft>("/particles/fill_mass_kg", AT(fill_mass_kg), analysis::interval(1e-6, 1e3, false, false)),
            field<Draft>("/run/replicates", AT(replicates), analysis::at_least(1)),
            field<Draft>("/run/scale", AT(c.scale), analysis::interval(0, 1, true, false)),
            field<Draft>("/run/scale_geometry", AT(c.scale_geometry))};
        mount(t, "/geometry", geometry_table(), AT(c.geometry));
        mount(t, "/materials/coarse", material_table(), AT(coarse.material));
        mount(t, "/materials/fines", material_table(), AT(fines.material));
        mount(t, "/materials/wall", material_table(), AT(c.contact.wall_material));
        mount(t, "/contact", contact_table(), AT(c.contact));
        mount(t, "/particles/coarse", size_table(true), AT(coarse));
        mount(t, "/particles/fines", size_table(false), AT(fines));
        mount(t, "/filling", filling_table(), AT(c.filling));
        mount(t, "/run", run_table(), AT(c.run));
        return t;
    }());
    return codec;
}

// ---- names ----
bool is_safe_name(const std::string& s) {   // names end up in file names and URLs
    if (s.empty() || s.size() > 100 || !std::isalnum(static_cast<unsigned char>(s[0]))) return false;
    for (char ch : s)
        if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '.' && ch != '_' && ch != '-')
            return false;
    return true;
}

std::string read_name(const json& obj, const std::string& where) {
    std::string name;
    analysis::decode(obj.at("name"), name, where, analysis::kCheckedInput);
    if (!is_safe_name(name)) fail(where, "must be 1-100 characters from A-Z a-z 0-9 . _ -, starting with a letter or digit");
    return name;
}

std::string fraction_label(double f) {   // 0.3 -> "0.30"; more digits only when needed
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", f);
    return std::abs(std::strtod(buf, nullptr) - f) < 1e-12 ? buf : format_number(f);
}

std::string value_label(const json& v) {
    // A mesh (matrix over geometry.bin_stl): the start of its hash keeps case names file-safe.
    if (v.is_object() && v.contains("sha256") && v["sha256"].is_string()) return v["sha256"].get<std::string>().substr(0, 12);
    return v.is_number() ? format_number(v.get<double>()) : v.is_string() ? v.get<std::string>() : v.dump();
}

// ---- matrix ----
struct Axis {
    std::string path;    // field in the study table
    std::string where;   // "/matrix/<key>"
    std::string label;   // name prefix of its values, e.g. "dr"
    json values;
};

std::string label_of(const std::string& path) {   // "/contact/coarse_hopper/rolling_friction"
    if (path == "/particles/diameter_ratio") return "dr";
    if (path == "/particles/fines_fraction") return "f";
    const auto last = path.rfind('/');
    const auto before = path.rfind('/', last - 1);
    return path.substr(before + 1, last - before - 1) + "." + path.substr(last + 1);
}

std::vector<Axis> read_matrix(const json& file, const Draft& base) {
    std::vector<Axis> axes;
    if (!file.contains("matrix")) return axes;
    const json& m = file["matrix"];
    if (!m.is_object() || m.empty()) fail("/matrix", "must be an object of field -> list of values");
    for (const auto& [key, values] : m.items()) {
        const std::string where = "/matrix/" + analysis::escape_token(key);
        const std::string path = key.starts_with("/") ? key : "/particles/" + key;
        if (!key.starts_with("/") && key != "diameter_ratio" && key != "fines_fraction")
            fail(where, "unknown field (use diameter_ratio, fines_fraction or a JSON pointer)");
        if (!study_codec().has_leaf(path)) fail(where, "not a field of a study case: " + path);
        if (!values.is_array() || values.empty()) fail(where, "must be a non-empty list of values");
        for (std::size_t i = 0; i < values.size(); ++i) {   // check each value once, up front
            Draft scratch = base;
            study_codec().read_leaf(path, values[i], where + "/" + std::to_string(i), scratch,
                                    analysis::kCheckedInput);
        }
        axes.push_back({path, where, label_of(path), values});
    }
    // DR, then fines fraction, then the other axes: names read "dr2.16_f0.30_...".
    std::stable_sort(axes.begin(), axes.end(), [](const Axis& a, const Axis& b) {
        auto rank = [](const Axis& x) { return x.label == "dr" ? 0 : x.label == "f" ? 1 : 2; };
        return rank(a) < rank(b);
    });
    return axes;
}

// ---- entries ("cases" overlays on the base sections) ----
struct Entry {
    std::optional<std::string> name;
    std::string where;   // "/cases/3", or "" for the implicit single entry
    Draft draft;
};

const std::set<std::string> kTopLevelKeys{"format_version", "name", "description", "matrix", "cases"};
const std::set<std::string> kEntryKeys{"name", "description"};

void check_description(const json& obj, const std::string& where) {
    if (obj.contains("description") && !obj["description"].is_string())
        fail(where + "/description", "must be a string");
}

std::vector<Entry> read_entries(const json& file, const Draft& base) {
    if (!file.contains("cases")) return {Entry{std::nullopt, "", base}};
    const json& list = file["cases"];
    if (!list.is_array() || list.empty()) fail("/cases", "must be a non-empty list of case objects");
    std::vector<Entry> entries;
    for (std::size_t i = 0; i < list.size(); ++i) {
        Entry e{std::nullopt, "/cases/" + std::to_string(i), base};
        if (!list[i].is_object()) fail(e.where, "must be an object");
        if (list[i].contains("name")) e.name = read_name(list[i], e.where + "/name");
        check_description(list[i], e.where);
        study_codec().read(list[i], e.where, e.draft, analysis::kCheckedInput, &e.draft.origin, kEntryKeys);
        entries.push_back(std::move(e));
    }
    return entries;
}

// ---- building and checking one case ----
// Same as dem::InsertionSpecies::mean_particle_mass, on the case's spec rather than the engine's species.
double mean_particle_mass(const SpeciesSpec& s) {
    const double a = s.diameter_min_m, b = s.diameter_max_m;
    double d3 = s.diameter_m * s.diameter_m * s.diameter_m;   // mean of d^3 over particles
    if (s.distribution == SizeDistribution::uniform_diameter)
        d3 = (a + b) * (a * a + b * b) / 4;   // d uniform in [a, b] by number
    else if (s.distribution == SizeDistribution::uniform_volume)
        d3 = (a * a * a + b * b * b) / 2;     // particle volume uniform in [a^3, b^3] by number
    return s.material.density_kg_m3 * std::numbers::pi / 6 * d3;
}

void shrink_geometry(SiloCase& c, double volume_factor) {
    // Volumes scale with the fill mass, lengths with its cube root; the outlet keeps its size
    // because the flow rate and arching depend on outlet / particle diameter.
    const double f = std::cbrt(volume_factor);
    c.geometry.bin_diameter_m *= f;
    c.geometry.bin_height_m *= f;
    c.filling.region_radius_m *= f;
    c.filling.region_z_min_m *= f;
    c.filling.region_z_max_m *= f;
}

SiloCase build_case(const Draft& d, const std::string& name, int replicate) {
    SiloCase c = d.c;
    c.name = name;
    c.replicate = replicate;
    c.run.seed = d.c.run.seed + static_cast<std::uint64_t>(replicate);
    c.fill_mass_kg = d.fill_mass_kg * c.scale;
    if (c.scale_geometry) shrink_geometry(c, c.scale);
    SpeciesSpec coarse = d.coarse;
    coarse.mass_fraction = 1 - c.fines_fraction;
    c.species = {coarse};
    if (c.fines_fraction > 0) {
        SpeciesSpec fines = d.fines;
        fines.diameter_m = coarse.diameter_m / c.diameter_ratio;
        fines.mass_fraction = c.fines_fraction;
        c.species.push_back(fines);
    } else {
        c.diameter_ratio = 0;   // one species
    }
    return c;
}

std::string mm(double m) { return format_number(m * 1e3) + " mm"; }

void check_species(const Draft& d, const SpeciesSpec& s, const std::string& prefix) {
    if (s.aspect_ratio > s.clump_spheres)
        fail(d.at(prefix + "/aspect_ratio"), "a row of " + std::to_string(s.clump_spheres) +
                                                 " spheres is at most " + std::to_string(s.clump_spheres) +
                                                 " times as long as wide (got " + format_number(s.aspect_ratio) +
                                                 "); raise clump_spheres");
    const std::string min_at = d.at(prefix + "/diameter_min_m");
    if (s.distribution == SizeDistribution::single) {
        if (s.diameter_min_m != 0 || s.diameter_max_m != 0)
            fail(min_at, "diameter bounds need a sieve-cut distribution (distribution is single)");
        return;
    }
    if (!(s.diameter_min_m > 0 && s.diameter_max_m > s.diameter_min_m))
        fail(min_at, "a sieve cut needs 0 < diameter_min_m < diameter_max_m");
    if (s.diameter_m < s.diameter_min_m || s.diameter_m > s.diameter_max_m)
        fail(min_at, "nominal diameter " + mm(s.diameter_m) + " lies outside the cut [" +
                         mm(s.diameter_min_m) + ", " + mm(s.diameter_max_m) + "]");
}

void check_geometry(const Draft& d, const SiloCase& c) {
    const std::string after = c.scale_geometry ? " (after scale_geometry)" : "";
    const double bin_d = c.geometry.bin_diameter_m;
    if (c.geometry.outlet_diameter_m >= bin_d)
        fail(d.at("/geometry/outlet_diameter_m"), "outlet " + mm(c.geometry.outlet_diameter_m) +
                                                      " is not smaller than the bin diameter " +
                                                      mm(bin_d) + after);
    if (c.filling.region_radius_m >= bin_d / 2)
        fail(d.at("/filling/region_radius_m"), "insertion region radius " +
                                                   mm(c.filling.region_radius_m) +
                                                   " must be smaller than the bin radius " + mm(bin_d / 2) + after);
    if (c.filling.region_z_max_m <= c.filling.region_z_min_m)
        fail(d.at("/filling/region_z_max_m"), "must be above region_z_min_m");
    if (c.scale_geometry && (c.geometry.bin_stl || c.geometry.hopper_stl))
        fail(d.at("/run/scale_geometry"), "STL walls cannot be shrunk; drop scale_geometry or the meshes");
}

void check_run(const Draft& d, const SiloCase& c) {
    if (c.run.flow_fit_low >= c.run.flow_fit_high)
        fail(d.at("/run/flow_fit_high"), "must be above flow_fit_low");
    if (c.run.sample_interval_s < c.run.time_step_s)
        fail(d.at("/run/sample_interval_s"), "is shorter than the time step");
    if (c.run.max_discharge_time_s / c.run.sample_interval_s > kMaxSamples)
        fail(d.at("/run/sample_interval_s"), "max_discharge_time_s / sample_interval_s is more than " +
                                                 format_number(kMaxSamples) + " samples");
    if (c.run.vtk_interval_s > 0 && c.run.vtk_interval_s < c.run.sample_interval_s)
        fail(d.at("/run/vtk_interval_s"), "is shorter than sample_interval_s (0: no snapshots)");
    if (c.run.segregation_slice_s > 0 && c.run.segregation_slice_s < c.run.sample_interval_s)
        fail(d.at("/run/segregation_slice_s"), "is shorter than sample_interval_s (0: segregation_samples slices)");
    if (const auto why = time_step_beyond_rayleigh(c)) fail(d.at("/run/time_step_s"), *why);
}

void check_cost(const Draft& d, const SiloCase& c, const StudyLimits& limits) {
    if (!(limits.max_particle_steps > 0)) return;
    const CaseCost cost = estimated_cost(c);
    if (cost.particle_steps <= limits.max_particle_steps) return;
    // Name the longest phase limit: the likeliest thing to lower.
    std::string longest = "/run/max_discharge_time_s";
    if (c.run.max_fill_time_s > std::max(c.run.max_settle_time_s, c.run.max_discharge_time_s))
        longest = "/run/max_fill_time_s";
    else if (c.run.max_settle_time_s > c.run.max_discharge_time_s)
        longest = "/run/max_settle_time_s";
    char numbers[160];
    std::snprintf(numbers, sizeof numbers, "%.3g particle-steps (%lld particles x %.3g steps)", cost.particle_steps,
                  cost.particles, cost.steps);
    char limit[32];
    std::snprintf(limit, sizeof limit, "%.3g", limits.max_particle_steps);
    fail(d.at(longest), "case " + c.name + " may cost up to " + numbers + ": (max_fill_time_s " +
                            format_number(c.run.max_fill_time_s) + " + max_settle_time_s " +
                            format_number(c.run.max_settle_time_s) + " + max_discharge_time_s " +
                            format_number(c.run.max_discharge_time_s) + ") / time_step_s " +
                            format_number(c.run.time_step_s) + "; the limit is " + limit +
                            " (max_particle_steps); lower the time limits, the fill mass or the scale");
}

void check_case(const Draft& d, const SiloCase& c, const StudyLimits& limits) {
    if (c.fines_fraction > 0 && c.diameter_ratio == 0)
        fail(d.at("/particles/diameter_ratio"), "required when fines_fraction > 0");
    check_species(d, c.species[0], "/particles/coarse");
    if (c.species.size() > 1) check_species(d, c.species[1], "/particles/fines");
    check_geometry(d, c);
    check_run(d, c);
    const long long n = estimated_particle_count(c);
    if (n > kMaxParticles)
        fail(d.at("/particles/fill_mass_kg"),
             "case " + c.name + " needs about " + std::to_string(n) + " particles (fill " +
                 format_number(c.fill_mass_kg) + " kg); the limit is " + std::to_string(kMaxParticles) +
                 " (~1 KB each); lower the fill mass or the scale");
    if (n < 1)
        fail(d.at("/particles/fill_mass_kg"), "case " + c.name + " fills " + format_number(c.fill_mass_kg) +
                                                  " kg, less than one particle; raise the fill mass or the scale");
    if (c.run.seed > static_cast<std::uint64_t>(INT64_MAX))
        fail(d.at("/run/seed"), "case " + c.name + " (replicate " + std::to_string(c.replicate) + ") would run with seed " +
                                    std::to_string(c.run.seed) + ", above 2^63 - 1 (the largest seed a case may have)");
    check_cost(d, c, limits);
}

// ---- expansion ----
std::string case_name(const Entry& e, const std::vector<Axis>& axes, const std::vector<std::size_t>& point,
                      const Draft& d) {
    std::string name;
    if (e.name)
        name = *e.name;
    else if (d.c.diameter_ratio > 0)
        name = "dr" + format_number(d.c.diameter_ratio) + "_f" + fraction_label(d.c.fines_fraction);
    else
        name = "mono";
    for (std::size_t k = 0; k < axes.size(); ++k) {
        const Axis& a = axes[k];
        if (!e.name && (a.label == "dr" || a.label == "f")) continue;   // already in the name
        const json& v = a.values[point[k]];
        name += "_" + a.label + (a.label == "f" ? fraction_label(v.get<double>()) : value_label(v));
    }
    return name;
}

// Calls visit(point) for every point of the cartesian product, first axis slowest.
template <class Visit>
void for_each_point(const std::vector<Axis>& axes, Visit visit) {
    std::vector<std::size_t> point(axes.size(), 0);
    while (true) {
        visit(point);
        std::size_t k = axes.size();
        while (k > 0 && ++point[k - 1] == axes[k - 1].values.size()) point[--k] = 0;
        if (k == 0) return;
    }
}

// Fills study.cases, and study.axis_values with each case's point.
void expand(const std::vector<Entry>& entries, const std::vector<Axis>& axes, const StudyLimits& limits,
            Study& study) {
    const std::string count_at = axes.empty() ? "/run/replicates" : "/matrix";
    std::size_t points = 1;
    for (const Axis& a : axes) points = std::min(points * a.values.size(), kMaxCases + 1);
    if (points * entries.size() > kMaxCases)
        fail(count_at, "more than " + std::to_string(kMaxCases) + " cases");

    std::vector<SiloCase>& cases = study.cases;
    std::set<std::pair<std::string, int>> seen;
    for (const Entry& e : entries)
        for_each_point(axes, [&](const std::vector<std::size_t>& point) {
            Draft d = e.draft;
            for (std::size_t k = 0; k < axes.size(); ++k)
                study_codec().read_leaf(axes[k].path, axes[k].values[point[k]],
                                        axes[k].where + "/" + std::to_string(point[k]), d,
                                        analysis::kCheckedInput, &d.origin);
            const std::string name = case_name(e, axes, point, d);
            if (cases.size() + static_cast<std::size_t>(d.replicates) > kMaxCases)
                fail(axes.empty() ? d.at("/run/replicates") : count_at,
                     "more than " + std::to_string(kMaxCases) + " cases (matrix points x replicates)");
            for (int r = 0; r < d.replicates; ++r) {
                SiloCase c = build_case(d, name, r);
                check_case(d, c, limits);
                if (!seen.insert({c.name, r}).second)
                    fail(e.name ? e.where + "/name" : (axes.empty() ? e.where : "/matrix"),
                         "two cases are both named " + c.name);
                cases.push_back(std::move(c));
                std::vector<json> values;
                for (std::size_t k = 0; k < axes.size(); ++k) values.push_back(axes[k].values[point[k]]);
                study.axis_values.push_back(std::move(values));
            }
        });
}

}  // namespace

SiloCase rescaled(const SiloCase& c, double factor) {
    if (!(factor > 0 && factor <= 1)) throw StudyError("/run/scale", "a rescale factor must be in (0, 1]");
    if (c.geometry.bin_stl || c.geometry.hopper_stl)
        throw StudyError("/run/scale_geometry", "STL walls cannot be shrunk");
    SiloCase out = c;
    out.scale = c.scale * factor;
    out.scale_geometry = true;
    out.fill_mass_kg = c.fill_mass_kg * factor;
    shrink_geometry(out, factor);
    return out;
}

std::vector<std::string> study_field_paths() {
    std::vector<std::string> paths;
    for (const auto& f : study_codec().fields()) paths.push_back(f.path);
    return paths;
}

Study parse_study(const json& file, const StudyLimits& limits) {
    if (!file.is_object()) fail("/", "a study file must be a JSON object");
    if (file.contains("format_version") && file["format_version"] != 1)
        fail("/format_version", "only format_version 1 is known");
    if (!file.contains("name")) fail("/name", "required");
    check_description(file, "");
    Study study;
    study.name = read_name(file, "/name");
    study.source = file;
    Draft base;
    study_codec().read(file, "", base, analysis::kCheckedInput, &base.origin, kTopLevelKeys);
    const std::vector<Axis> axes = read_matrix(file, base);
    expand(read_entries(file, base), axes, limits, study);
    for (const Axis& a : axes)
        study.axes.push_back({a.label == "dr" ? "diameter_ratio" : a.label == "f" ? "fines_fraction" : a.label, a.path,
                              a.values});
    return study;
}

Study parse_study_text(const std::string& text, const StudyLimits& limits) {
    json file;
    try {
        file = json::parse(text);
    } catch (const json::parse_error& e) {
        throw StudyError("/", std::string("malformed JSON: ") + e.what());
    }
    return parse_study(file, limits);
}

long long estimated_particle_count(const SiloCase& c) {
    // As LIGGGHTS: count = floor(M * sum_k f_k / m_k), m_k the mean particle mass of species k.
    double n = 0;
    for (const SpeciesSpec& s : c.species) {
        if (s.mass_fraction <= 0) continue;
        const double m = mean_particle_mass(s);
        if (!(m > 0)) return LLONG_MAX;
        n += c.fill_mass_kg * s.mass_fraction / m * spheres_per_grain(s);   // spheres, clump members included
    }
    return n >= static_cast<double>(LLONG_MAX) ? LLONG_MAX : static_cast<long long>(std::floor(n));
}

}  // namespace granary::silo

namespace granary::silo {

CaseCost estimated_cost(const SiloCase& c) {
    CaseCost cost;
    cost.particles = estimated_particle_count(c);
    const double simulated_s = c.run.max_fill_time_s + c.run.max_settle_time_s + c.run.max_discharge_time_s;
    cost.steps = c.run.time_step_s > 0 ? simulated_s / c.run.time_step_s : HUGE_VAL;
    cost.particle_steps = static_cast<double>(cost.particles) * cost.steps;
    return cost;
}

}  // namespace granary::silo
