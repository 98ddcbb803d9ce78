// The field tables of a case's sections and the JSON forms of its value types (case_fields.hpp).
#include "silo/case_fields.hpp"

#include "silo/study.hpp"   // kMaxThreads

#define AT(member) GRANARY_AT(member)

namespace granary::silo {

using namespace granary::analysis;

const EnumNames<RollingModel>& enum_names(RollingModel) {
    static const EnumNames<RollingModel> names{{RollingModel::epsd2, "epsd2"},
                                               {RollingModel::cdt, "cdt"},
                                               {RollingModel::epsd, "epsd"},
                                               {RollingModel::none, "none"}};
    return names;
}

const EnumNames<SizeDistribution>& enum_names(SizeDistribution) {
    static const EnumNames<SizeDistribution> names{{SizeDistribution::single, "single"},
                                                   {SizeDistribution::uniform_diameter, "uniform_diameter"},
                                                   {SizeDistribution::uniform_volume, "uniform_volume"}};
    return names;
}

const EnumNames<MeshUnit>& enum_names(MeshUnit) {
    static const EnumNames<MeshUnit> names{{MeshUnit::m, "m"}, {MeshUnit::mm, "mm"}};
    return names;
}

const EnumNames<FillingProtocol>& enum_names(FillingProtocol) {
    static const EnumNames<FillingProtocol> names{{FillingProtocol::stream, "stream"},
                                                  {FillingProtocol::batches, "batches"}};
    return names;
}

// A path would make whoever runs the case open a file of its own host: meshes travel as content.
void decode(const json& j, std::optional<MeshRef>& v, const std::string& where, const ReadMode& m) {
    if (j.is_null()) {
        v.reset();
        return;
    }
    if (j.is_string())
        fail(where, "a mesh is named by its content, {\"sha256\": \"<64 hex digits>\"[, \"unit\": \"mm\"]}, "
                    "never by a path (granary submit and granary run upload the file a study file names)");
    if (!j.is_object()) fail(where, "must be {\"sha256\": ...} or null");
    MeshRef ref;
    for (const auto& [key, value] : j.items()) {
        const std::string at = where + "/" + escape_token(key);
        if (key == "sha256") {
            if (!value.is_string() || !is_sha256_hex(value.get<std::string>()))
                fail(at, "must be the SHA-256 of the STL file: 64 lowercase hex digits");
            ref.sha256 = value.get<std::string>();
        } else if (key == "unit") {
            analysis::decode(value, ref.unit, at, m);
        } else if (key == "path") {
            fail(at, "a path is read by granary submit and granary run only; send {\"sha256\": ...}");
        } else {
            fail(at, "unknown field (a mesh reference has sha256 and unit)");
        }
    }
    if (ref.sha256.empty()) fail(where + "/sha256", "required");
    v = std::move(ref);
}

json encode(const std::optional<MeshRef>& v) {
    if (!v) return nullptr;
    return {{"sha256", v->sha256}, {"unit", analysis::encode(v->unit)}};
}


Table<SiloGeometry> geometry_table() {
    using G = SiloGeometry;
    return {field<G>("/bin_diameter_m", AT(bin_diameter_m), positive()),
            field<G>("/bin_height_m", AT(bin_height_m), positive()),
            field<G>("/hopper_angle_deg", AT(hopper_angle_deg), interval(0, 90, true, true)),
            field<G>("/outlet_diameter_m", AT(outlet_diameter_m), positive()),
            field<G>("/bin_stl", AT(bin_stl)),
            field<G>("/hopper_stl", AT(hopper_stl))};
}

// Ranges LIGGGHTS enforces (contact-model.md).
Table<MaterialSpec> material_table() {
    using M = MaterialSpec;
    return {field<M>("/youngs_modulus_pa", AT(youngs_modulus_pa), interval(5e6, 1e9, false, false)),
            field<M>("/poisson_ratio", AT(poisson_ratio), interval(0, 0.5, false, false)),
            field<M>("/density_kg_m3", AT(density_kg_m3), positive())};
}

namespace {
Table<PairSpec> pair_table() {
    using P = PairSpec;
    return {field<P>("/restitution", AT(restitution), interval(0.05, 1, true, false)),
            field<P>("/sliding_friction", AT(sliding_friction), non_negative()),
            field<P>("/rolling_friction", AT(rolling_friction), non_negative())};
}
}  // namespace

Table<ContactSpec> contact_table() {
    using C = ContactSpec;
    Table<C> t{field<C>("/rolling_model", AT(rolling_model)),
               field<C>("/epsd_viscous_damping", AT(epsd_viscous_damping), non_negative())};
    const Table<PairSpec> pair = pair_table();
    mount(t, "/coarse_coarse", pair, AT(coarse_coarse));
    mount(t, "/coarse_fines", pair, AT(coarse_fines));
    mount(t, "/fines_fines", pair, AT(fines_fines));
    mount(t, "/coarse_bin", pair, AT(coarse_bin));
    mount(t, "/fines_bin", pair, AT(fines_bin));
    mount(t, "/coarse_hopper", pair, AT(coarse_hopper));
    mount(t, "/fines_hopper", pair, AT(fines_hopper));
    return t;
}

Table<SpeciesSpec> size_table(bool with_nominal_diameter) {
    using S = SpeciesSpec;
    Table<S> t{field<S>("/distribution", AT(distribution)),
               field<S>("/diameter_min_m", AT(diameter_min_m), non_negative()),
               field<S>("/diameter_max_m", AT(diameter_max_m), non_negative()),
               field<S>("/aspect_ratio", AT(aspect_ratio), interval(1, 8, false, false)),
               field<S>("/clump_spheres", AT(clump_spheres), between(2, 8))};
    if (with_nominal_diameter) t.push_back(field<S>("/diameter_m", AT(diameter_m), positive()));
    return t;
}

Table<FillingSpec> filling_table() {
    using F = FillingSpec;
    return {field<F>("/protocol", AT(protocol)),
            field<F>("/region_radius_m", AT(region_radius_m), positive()),
            field<F>("/region_z_min_m", AT(region_z_min_m)),
            field<F>("/region_z_max_m", AT(region_z_max_m)),
            field<F>("/insertion_rate_per_s", AT(insertion_rate_per_s), positive()),
            field<F>("/insert_every_steps", AT(insert_every_steps), at_least(1)),
            field<F>("/initial_velocity_z_m_s", AT(initial_velocity_z_m_s)),
            field<F>("/batch_count", AT(batch_count), at_least(1))};
}

Table<RunControl> run_table() {
    using R = RunControl;
    const Check<double> fraction = interval(0, 1, false, false);
    // Physically sane bounds: DEM time steps of grains from 0.1 mm upwards are 1e-8 s or more;
    // a phase longer than 1000 s of simulated time is no silo discharge (a thesis case runs 30 s).
    const Check<double> phase_time = interval(0, 1000, true, false);
    return {field<R>("/time_step_s", AT(time_step_s), interval(1e-8, 1e-3, false, false)),
            field<R>("/max_time_step_fraction_of_rayleigh", AT(max_time_step_fraction_of_rayleigh),
                     interval(0, 1, true, false)),
            field<R>("/settle_kinetic_energy_per_particle_j", AT(settle_kinetic_energy_per_particle_j),
                     positive()),
            field<R>("/max_fill_time_s", AT(max_fill_time_s), phase_time),
            field<R>("/max_settle_time_s", AT(max_settle_time_s), phase_time),
            field<R>("/max_discharge_time_s", AT(max_discharge_time_s), phase_time),
            field<R>("/jam_time_s", AT(jam_time_s), phase_time),
            field<R>("/sample_interval_s", AT(sample_interval_s), positive()),
            field<R>("/segregation_samples", AT(segregation_samples), between(1, 10000)),
            field<R>("/segregation_slice_s", AT(segregation_slice_s), non_negative()),
            field<R>("/flow_fit_low", AT(flow_fit_low), fraction),
            field<R>("/flow_fit_high", AT(flow_fit_high), fraction),
            field<R>("/vtk_interval_s", AT(vtk_interval_s), non_negative()),
            field<R>("/threads", AT(threads), between(1, kMaxThreads)),
            field<R>("/force_lanes", AT(force_lanes), at_least(1)),
            field<R>("/speed_skin_cap", AT(speed_skin_cap), interval(1, 8, false, false)),
            field<R>("/seed", AT(seed))};
}

}  // namespace granary::silo
