#pragma once
// The command-line helpers under the server's names; the parser itself is command_line.hpp
// (CLI11, shared by every Granary program).
#include "command_line.hpp"

namespace granary::server {

using cli::env;
using cli::to_args;
using cli::UsageError;

}  // namespace granary::server
