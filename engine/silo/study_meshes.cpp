#include "silo/study_meshes.hpp"

#include <algorithm>
#include <stdexcept>

#include "analysis/field_table.hpp"

namespace granary::silo {

using nlohmann::json;

namespace {

const char* const kMeshKeys[] = {"bin_stl", "hopper_stl"};

void visit_geometry(json& section, const std::string& at, const MeshFieldVisitor& visit) {
    if (!section.is_object() || !section.contains("geometry") || !section["geometry"].is_object()) return;
    json& geometry = section["geometry"];
    for (const char* key : kMeshKeys)
        if (geometry.contains(key)) visit(geometry[key], at + "/geometry/" + key);
}

}  // namespace

bool is_sha256_hex(const std::string& s) {
    return s.size() == 64 &&
           std::all_of(s.begin(), s.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

void for_each_mesh_field(json& study_file, const MeshFieldVisitor& visit) {
    if (!study_file.is_object()) return;
    visit_geometry(study_file, "", visit);
    if (study_file.contains("cases") && study_file["cases"].is_array()) {
        json& cases = study_file["cases"];
        for (std::size_t i = 0; i < cases.size(); ++i) visit_geometry(cases[i], "/cases/" + std::to_string(i), visit);
    }
    if (study_file.contains("matrix") && study_file["matrix"].is_object()) {
        for (auto& [key, values] : study_file["matrix"].items()) {
            bool mesh_axis = false;
            for (const char* k : kMeshKeys) mesh_axis = mesh_axis || key == std::string("/geometry/") + k;
            if (!mesh_axis || !values.is_array()) continue;
            const std::string at = "/matrix/" + analysis::escape_token(key);
            for (std::size_t i = 0; i < values.size(); ++i) visit(values[i], at + "/" + std::to_string(i));
        }
    }
}

std::vector<CaseMesh> case_meshes(SiloCase& c) {
    std::vector<CaseMesh> out;
    if (c.geometry.bin_stl) out.push_back({&*c.geometry.bin_stl, "geometry.bin_stl"});
    if (c.geometry.hopper_stl) out.push_back({&*c.geometry.hopper_stl, "geometry.hopper_stl"});
    return out;
}

std::shared_ptr<const std::vector<dem::Triangle>> parse_mesh(std::string_view stl_bytes, MeshUnit unit,
                                                             const std::string& name, const dem::StlLimits& limits) {
    auto triangles = std::make_shared<std::vector<dem::Triangle>>(
        dem::parse_stl(stl_bytes, name, {.scale = metres_per_unit(unit)}, limits));
    if (triangles->empty()) throw std::runtime_error("STL " + name + ": no triangles");
    return triangles;
}

}  // namespace granary::silo
