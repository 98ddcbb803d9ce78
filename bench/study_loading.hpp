#pragma once
// Shared by the bench programs: a study file read as JSON, changed by --set /pointer=value
// overrides (value parsed as JSON, else taken as a string), then parsed and validated. Mesh
// files it names by local path (relative to the study file's folder) are read and attached to
// the cases, as granary run does (server/catalog/mesh_files.hpp).
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "catalog/mesh_files.hpp"
#include "silo/study.hpp"

namespace granary::bench {

inline nlohmann::json parse_set_value(const std::string& text) {
    try {
        return nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception&) {
        return text;
    }
}

// The --set option whose values load_study applies.
inline CLI::Option* add_set_option(CLI::App& app, std::vector<std::string>& sets) {
    return app.add_option("--set", sets, "change the study file before it is parsed (V is JSON, else a string)")
        ->type_name("/POINTER=V");
}

// Throws std::invalid_argument for an unreadable file or a malformed --set, silo::StudyError for
// a bad study.
inline silo::Study load_study(const std::string& path, const std::vector<std::string>& sets) {
    std::ifstream in(path);
    if (!in) throw std::invalid_argument("cannot read " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(ss.str());
    } catch (const nlohmann::json::exception& e) {
        throw silo::StudyError("/", std::string("malformed JSON: ") + e.what());
    }
    for (const std::string& s : sets) {
        const auto eq = s.find('=');
        if (eq == std::string::npos || s.empty() || s[0] != '/')
            throw std::invalid_argument("--set wants /pointer=value, got " + s);
        j[nlohmann::json::json_pointer(s.substr(0, eq))] = parse_set_value(s.substr(eq + 1));
    }
    std::vector<server::MeshContent> meshes;
    try {
        meshes = server::resolve_mesh_files(j, std::filesystem::path(path).parent_path());
    } catch (const server::ServiceError& e) {
        throw silo::StudyError(e.field, e.reason);
    }
    silo::Study study = silo::parse_study(j);
    server::attach_meshes(study, meshes);
    return study;
}

// A case of the study: by name (and replicate, < 0: the first), else by index (< 0: the first).
// Throws std::invalid_argument listing the cases when there is no such case.
inline const silo::SiloCase& pick_case(const silo::Study& study, const std::string& name, int replicate = -1,
                                       int index = -1) {
    if (!name.empty()) {
        for (const silo::SiloCase& k : study.cases)
            if (k.name == name && (replicate < 0 || k.replicate == replicate)) return k;
        std::string names;
        for (const silo::SiloCase& k : study.cases) names += " " + k.name + "#" + std::to_string(k.replicate);
        throw std::invalid_argument("no case " + name + " in the study; cases:" + names);
    }
    const std::size_t k = index < 0 ? 0 : static_cast<std::size_t>(index);
    if (k >= study.cases.size())
        throw std::invalid_argument("--index " + std::to_string(k) + " out of range (" +
                                    std::to_string(study.cases.size()) + " cases)");
    return study.cases[k];
}

}  // namespace granary::bench
