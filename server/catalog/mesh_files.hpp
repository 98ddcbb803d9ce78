#pragma once
// For trusted local programs only (the granary client, bench tools): a study *file* on this
// machine may name a mesh by a local path, resolved against the study file's folder:
//   "bin_stl": "bin.stl"   or   "bin_stl": {"path": "parts/bin.stl", "unit": "mm"}
// Each file is read (a regular file within the size limit), checked as STL and replaced by its
// reference {"sha256", "unit"}, which is all a server, a database or a worker ever sees.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "catalog/mesh_content.hpp"
#include "silo/study.hpp"

namespace granary::server {

// Replaces every local path form in `study` by its reference and returns the meshes read (each
// content once). Throws ServiceError bad_request (or payload_too_large) naming the field.
std::vector<MeshContent> resolve_mesh_files(nlohmann::json& study, const std::filesystem::path& study_dir,
                                            const MeshLimits& limits = {});

struct LocalStudy {
    std::string text;                  // the study naming meshes by hash (the file's own text if it named none)
    std::vector<MeshContent> meshes;   // to upload (POST /api/meshes) or store (MeshCatalog) first
};
LocalStudy resolve_mesh_files(const std::string& study_text, const std::filesystem::path& study_dir,
                              const MeshLimits& limits = {});

// Attaches the triangles of `meshes` to every case of the study that names them (a local run
// without a worker); std::invalid_argument naming the field for a hash not among them.
void attach_meshes(silo::Study& study, const std::vector<MeshContent>& meshes);

}  // namespace granary::server
