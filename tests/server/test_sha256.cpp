// common/sha256.hpp: the SHA-256 every content hash of the service and of local tools uses.
#include <gtest/gtest.h>

#include <openssl/evp.h>

#include <random>
#include <string>

#include "common/sha256.hpp"

namespace {

std::string openssl_sha256_hex(const std::string& data) {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    EXPECT_EQ(EVP_Digest(data.data(), data.size(), digest, &size, EVP_sha256(), nullptr), 1);
    static const char digits[] = "0123456789abcdef";
    std::string hex;
    for (unsigned int i = 0; i < size; ++i) hex += {digits[digest[i] >> 4], digits[digest[i] & 0xf]};
    return hex;
}

}  // namespace

TEST(Sha256, GivesTheFipsExampleDigests) {
    using granary::server::sha256_hex;
    EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),   // two blocks of padding
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    EXPECT_EQ(sha256_hex(std::string(1'000'000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Every length around the block and padding boundaries (55, 56, 64 bytes and their multiples),
// random bytes, against libcrypto's SHA-256.
TEST(Sha256, AgreesWithLibcryptoAtEveryLengthUpTo300Bytes) {
    std::mt19937 random(7);
    for (std::size_t n = 0; n <= 300; ++n) {
        std::string data(n, '\0');
        for (char& c : data) c = static_cast<char>(random());
        EXPECT_EQ(granary::server::sha256_hex(data), openssl_sha256_hex(data)) << n << " bytes";
    }
}
