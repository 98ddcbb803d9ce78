#pragma once
// The version of this build: the project's release number and the git commit it was built from
// (12 hex digits, "unknown" outside a git checkout). Results record the commit as their engine
// version (provenance).
namespace granary {

const char* granary_version();   // e.g. "0.1.0"
const char* granary_commit();    // e.g. "9f5246c1a2b3"

}  // namespace granary
