#include "catalog/mesh_files.hpp"

#include <fstream>
#include <map>
#include <sstream>

#include "common/errors.hpp"
#include "silo/study_meshes.hpp"

namespace granary::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Regular files only, size checked before reading: a device or a FIFO is never opened.
std::string read_mesh_file(const fs::path& path, const std::string& field, const MeshLimits& limits) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        throw bad_request(field, "'" + path.string() + "' is not a readable regular file");
    const auto size = fs::file_size(path, ec);
    if (ec) throw bad_request(field, "cannot read '" + path.string() + "'");
    if (size > limits.max_mesh_bytes)
        throw ServiceError(ErrorKind::payload_too_large, field,
                           "'" + path.string() + "' is larger than " + std::to_string(limits.max_mesh_bytes) + " bytes");
    std::ifstream in(path, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    if (!in) throw bad_request(field, "cannot read '" + path.string() + "'");
    return bytes.str();
}

}  // namespace

std::vector<MeshContent> resolve_mesh_files(json& study, const fs::path& study_dir, const MeshLimits& limits) {
    std::vector<MeshContent> meshes;
    silo::for_each_mesh_field(study, [&](json& value, const std::string& at) {
        std::string path;
        json unit;
        if (value.is_string()) {
            path = value.get<std::string>();
        } else if (value.is_object() && value.contains("path")) {
            for (const auto& [key, v] : value.items()) {
                if (key == "path" && v.is_string())
                    path = v.get<std::string>();
                else if (key == "unit")
                    unit = v;   // checked by parse_study
                else
                    throw bad_request(at + "/" + key, key == "path" ? "must be a string"
                                                                   : "unknown field (a local mesh has path and unit)");
            }
        } else {
            return;   // a reference, inline content, null, or something parse_study refuses
        }
        if (path.empty()) throw bad_request(at, "the mesh file path is empty");
        const fs::path file = fs::path(path).is_absolute() ? fs::path(path) : study_dir / path;
        MeshContent mesh = check_mesh(read_mesh_file(file, at, limits), at, limits);
        json ref{{"sha256", mesh.sha256}};
        if (!unit.is_null()) ref["unit"] = unit;
        value = std::move(ref);
        for (const MeshContent& m : meshes)
            if (m.sha256 == mesh.sha256) return;
        meshes.push_back(std::move(mesh));
    });
    return meshes;
}

LocalStudy resolve_mesh_files(const std::string& study_text, const fs::path& study_dir, const MeshLimits& limits) {
    json study = json::parse(study_text, nullptr, false);
    if (study.is_discarded()) return {study_text, {}};   // parse_study names the syntax error
    LocalStudy out{study_text, resolve_mesh_files(study, study_dir, limits)};
    if (!out.meshes.empty()) out.text = study.dump(2) + "\n";
    return out;
}

void attach_meshes(silo::Study& study, const std::vector<MeshContent>& meshes) {
    std::map<std::pair<std::string, silo::MeshUnit>, std::shared_ptr<const std::vector<dem::Triangle>>> parsed;
    for (silo::SiloCase& c : study.cases)
        for (const silo::CaseMesh& m : silo::case_meshes(c)) {
            auto& triangles = parsed[{m.mesh->sha256, m.mesh->unit}];
            if (!triangles) {
                const MeshContent* content = nullptr;
                for (const MeshContent& x : meshes)
                    if (x.sha256 == m.mesh->sha256) content = &x;
                if (!content) throw std::invalid_argument(m.field + ": no mesh " + m.mesh->sha256 + " was given");
                triangles = silo::parse_mesh(content->bytes, m.mesh->unit, "mesh " + m.mesh->sha256);
            }
            m.mesh->triangles = triangles;
        }
}

}  // namespace granary::server
