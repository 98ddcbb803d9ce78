#include "version.hpp"

namespace granary {

const char* granary_version() { return GRANARY_VERSION; }
const char* granary_commit() { return GRANARY_GIT_HASH; }

}  // namespace granary
