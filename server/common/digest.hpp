#pragma once
// Hashes and secrets: SHA-256 of study files (provenance, idempotency) and random lease tokens.
#include <string>
#include <string_view>

#include "common/sha256.hpp"   // sha256_hex

namespace granary::server {

std::string random_hex(std::size_t bytes);   // from the OS's CSPRNG
// Compares secrets in time independent of where they differ.
bool constant_time_equal(std::string_view a, std::string_view b);

}  // namespace granary::server
