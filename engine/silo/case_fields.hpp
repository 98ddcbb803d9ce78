#pragma once
// The field tables of a case's sections (geometry, materials, contact, sizes, filling, run),
// shared by the study file reader (study.cpp) and the case payload (case_json.cpp), and the JSON
// forms of the case's own value types (its enums by name, a mesh by its content hash). Field
// names are the C++ member names, units included.
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "analysis/field_table.hpp"
#include "silo/silo_case.hpp"

namespace granary::silo {

// Found by analysis::decode / encode through argument-dependent lookup.
const analysis::EnumNames<RollingModel>& enum_names(RollingModel);
const analysis::EnumNames<SizeDistribution>& enum_names(SizeDistribution);
const analysis::EnumNames<FillingProtocol>& enum_names(FillingProtocol);
const analysis::EnumNames<MeshUnit>& enum_names(MeshUnit);

// A mesh: null, or {"sha256": "<64 lowercase hex>"[, "unit": "m" | "mm"]}. A path is refused.
void decode(const nlohmann::json& j, std::optional<MeshRef>& v, const std::string& where,
            const analysis::ReadMode& m);
nlohmann::json encode(const std::optional<MeshRef>& v);

analysis::Table<SiloGeometry> geometry_table();
analysis::Table<MaterialSpec> material_table();
analysis::Table<ContactSpec> contact_table();   // rolling model and the seven pairs, not the wall material
analysis::Table<SpeciesSpec> size_table(bool with_nominal_diameter);   // diameter, distribution, cut bounds
analysis::Table<FillingSpec> filling_table();
analysis::Table<RunControl> run_table();

}  // namespace granary::silo
