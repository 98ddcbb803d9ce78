#pragma once
// What a run's result depends on besides its case: the engine build. A cached run (a second
// diagnosis of the same study reusing runs) is reused only under the same identity.

namespace granary::silo {

// "granary <project version> physics <16 hex>": the hex digits are a SHA-256 of the sources of
// the layers that turn a case into a result (engine/dem, engine/silo, engine/analysis, whole
// files), engine/CMakeLists.txt, the compiler and its flags (engine/physics_identity.cmake).
// Any edit there gives a new identity, one that cannot change a result included; docs, the
// server, the client and the diagnosis layer do not.
const char* engine_build_identity();

}  // namespace granary::silo
