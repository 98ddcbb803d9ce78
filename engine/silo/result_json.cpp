// The result as JSON (result_json.hpp): one field table of SiloResult.
#include "silo/result_json.hpp"

#include "analysis/field_table.hpp"

#define AT(member) GRANARY_AT(member)

namespace granary::silo {
namespace {

using namespace granary::analysis;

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

nlohmann::json result_to_json(const SiloResult& r) { return result_codec().write(r); }

SiloResult result_from_json(const nlohmann::json& j) {
    SiloResult r;
    result_codec().read(j, "", r, analysis::kCompletePayload);
    return r;
}

}  // namespace granary::silo
