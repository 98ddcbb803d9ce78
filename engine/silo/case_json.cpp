// The case payload (case_json.hpp): the section tables of case_fields.hpp plus the case's own
// fields and its species.
#include "silo/case_json.hpp"

#include "silo/case_fields.hpp"

#define AT(member) GRANARY_AT(member)

namespace granary::silo {
namespace {

using namespace granary::analysis;

Table<SpeciesSpec> species_table() {
    using S = SpeciesSpec;
    Table<S> t{field<S>("/name", AT(name)), field<S>("/mass_fraction", AT(mass_fraction))};
    for (Field<S>& f : size_table(true)) t.push_back(std::move(f));
    mount(t, "/material", material_table(), AT(material));
    return t;
}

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

}  // namespace

nlohmann::json case_to_json(const SiloCase& c) { return case_codec().write(c); }

SiloCase case_from_json(const nlohmann::json& j) {
    SiloCase c;
    case_codec().read(j, "", c, analysis::kPayload);
    return c;
}

}  // namespace granary::silo
