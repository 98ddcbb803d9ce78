#pragma once
// Wall meshes of a study (schema/study-format.md, "Meshes"): where a study file may name one,
// and their content parsed into a case. Knows nothing of where the bytes come from: the server
// stores them by SHA-256, a worker fetches and checks them, a local tool reads the user's file.
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/mesh_wall.hpp"
#include "dem/stl_reader.hpp"
#include "silo/silo_case.hpp"

namespace granary::silo {

// Calls visit(value, pointer) on every mesh field a study file holds: /geometry/bin_stl and
// /geometry/hopper_stl, the same under each /cases/N, and each value of a matrix axis over
// either ("/matrix/~1geometry~1bin_stl/2"). visit may replace the value. Parts that are not
// the shape parse_study expects are left for parse_study to refuse.
using MeshFieldVisitor = std::function<void(nlohmann::json& value, const std::string& pointer)>;
void for_each_mesh_field(nlohmann::json& study_file, const MeshFieldVisitor& visit);

// The meshes a case names (bin, then hopper), with the field each is at ("geometry.bin_stl").
struct CaseMesh {
    MeshRef* mesh;
    std::string field;
};
std::vector<CaseMesh> case_meshes(SiloCase& c);

// Mesh content: the STL's triangles, bounded by `limits`, converted to metres. Throws
// std::runtime_error saying what is wrong in general terms (dem::parse_stl), never quoting the
// bytes; refuses a file without triangles.
std::shared_ptr<const std::vector<dem::Triangle>> parse_mesh(std::string_view stl_bytes, MeshUnit unit,
                                                             const std::string& name,
                                                             const dem::StlLimits& limits = {});

}  // namespace granary::silo
