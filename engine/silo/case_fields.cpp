// The field tables of SiloCase's parts (shared with study files) and the lossless JSON payloads
// of a case and of a result. Field names are the C++ member names, units included.
#include "silo/study_fields.hpp"

#define AT(member) GRANARY_AT(member)

namespace granary::silo {
namespace detail {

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

namespace {
Table<SpeciesSpec> species_table() {
    using S = SpeciesSpec;
    Table<S> t{field<S>("/name", AT(name)), field<S>("/mass_fraction", AT(mass_fraction))};
    for (Field<S>& f : size_table(true)) t.push_back(std::move(f));
    mount(t, "/material", material_table(), AT(material));
    return t;
}
}  // namespace

const Codec<SiloCase>& case_codec() {
    static const Codec<SiloCase> codec([] {
        using C = SiloCase;
        Table<C> t{field<C>("/name", AT(name)),
                   field<C>("/diameter_ratio", AT(diameter_ratio)),
                   field<C>("/fines_fraction", AT(fines_fraction)),
                   field<C>("/replicate", AT(replicate)),
                   field<C>("/scale", AT(scale)),
                   field<C>("/scale_geometry", AT(scale_geometry)),
                   field<C>("/fill_mass_kg", AT(fill_mass_kg)),
                   list_field<C>("/species", AT(species), species_table())};
        mount(t, "/geometry", geometry_table(), AT(geometry));
        mount(t, "/contact", contact_table(), AT(contact));
        mount(t, "/contact/wall_material", material_table(), AT(contact.wall_material));
        mount(t, "/filling", filling_table(), AT(filling));
        mount(t, "/run", run_table(), AT(run));
        return t;
    }());
    return codec;
}

namespace {
const Codec<SiloResult>& result_codec() {
    static const Codec<SiloResult> codec([] {
        using R = SiloResult;
        using F = FlowRateFit;
        const Table<SpeciesMass> fill{field<SpeciesMass>("/name", AT(name)),
                                      field<SpeciesMass>("/target_kg", AT(target_kg)),
                                      field<SpeciesMass>("/achieved_kg", AT(achieved_kg)),
                                      field<SpeciesMass>("/count", AT(count))};
        const Table<TimeSample> sample{field<TimeSample>("/time_s", AT(time_s)),
                                       field<TimeSample>("/discharged_kg", AT(discharged_kg)),
                                       field<TimeSample>("/inside_kg", AT(inside_kg)),
                                       field<TimeSample>("/particles_inside", AT(particles_inside))};
        const Table<SegregationSample> segregation{
            field<SegregationSample>("/mass_kg", AT(mass_kg)),
            field<SegregationSample>("/fines_fraction", AT(fines_fraction)),
            field<SegregationSample>("/fines_ratio", AT(fines_ratio)),
            field<SegregationSample>("/cumulative_mass_ratio", AT(cumulative_mass_ratio))};
        const Table<F> flow{field<F>("/rate_kg_s", AT(rate_kg_s)),
                            field<F>("/intercept_kg", AT(intercept_kg)),
                            field<F>("/r_squared", AT(r_squared)),
                            field<F>("/window_start_s", AT(window_start_s)),
                            field<F>("/window_end_s", AT(window_end_s)),
                            field<F>("/valid", AT(valid))};
        Table<R> t{field<R>("/case_name", AT(case_name)),
                   field<R>("/replicate", AT(replicate)),
                   field<R>("/scale", AT(scale)),
                   list_field<R>("/fill", AT(fill), fill),
                   field<R>("/particle_count", AT(particle_count)),
                   field<R>("/fill_time_s", AT(fill_time_s)),
                   field<R>("/settle_time_s", AT(settle_time_s)),
                   field<R>("/discharge_time_s", AT(discharge_time_s)),
                   field<R>("/jammed", AT(jammed)),
                   field<R>("/mass_left_kg", AT(mass_left_kg)),
                   field<R>("/porosity", AT(porosity)),
                   field<R>("/bulk_density_kg_m3", AT(bulk_density_kg_m3)),
                   field<R>("/beverloo_kg_s", AT(beverloo_kg_s)),
                   field<R>("/arteaga_tuzun_limit", AT(arteaga_tuzun_limit)),
                   list_field<R>("/series", AT(series), sample),
                   list_field<R>("/segregation", AT(segregation), segregation),
                   field<R>("/steps", AT(steps)),
                   field<R>("/wall_seconds", AT(wall_seconds)),
                   field<R>("/warnings", AT(warnings))};
        mount(t, "/flow", flow, AT(flow));
        return t;
    }());
    return codec;
}
}  // namespace
}  // namespace detail

nlohmann::json case_to_json(const SiloCase& c) { return detail::case_codec().write(c); }

SiloCase case_from_json(const nlohmann::json& j) {
    SiloCase c;
    detail::case_codec().read(j, "", c, detail::kPayloadMode);
    return c;
}

nlohmann::json result_to_json(const SiloResult& r) { return detail::result_codec().write(r); }

SiloResult result_from_json(const nlohmann::json& j) {
    SiloResult r;
    detail::result_codec().read(j, "", r, detail::kResultMode);
    return r;
}

}  // namespace granary::silo
