// common/sha256.hpp: the SHA-256 every content hash of the service and of local tools uses.
#include <gtest/gtest.h>

#include <openssl/evp.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <stdexcept>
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

// Fed in pieces of every size from 1 to 130 bytes (so that updates start and end anywhere in a
// block), the digest is the one of the whole.
TEST(Sha256, GivesTheSameDigestFedInPiecesOfAnySize) {
    std::mt19937 random(11);
    std::string data(1000, '\0');
    for (char& c : data) c = static_cast<char>(random());
    const std::string whole = granary::server::sha256_hex(data);
    for (std::size_t piece = 1; piece <= 130; ++piece) {
        granary::server::Sha256 hash;
        for (std::size_t at = 0; at < data.size(); at += piece) hash.update(std::string_view(data).substr(at, piece));
        EXPECT_EQ(hash.hex(), whole) << "pieces of " << piece << " bytes";
    }
}

// A file larger than the 1 MiB chunks it is read in: its digest and size, and a clear error for
// a file that is not there.
TEST(Sha256, HashesAFileInChunksAndNamesAFileItCannotRead) {
    const std::string path = testing::TempDir() + "sha256_of_file.bin";
    std::string data((std::size_t{1} << 20) * 2 + 12345, '\0');
    std::mt19937 random(3);
    for (char& c : data) c = static_cast<char>(random());
    {
        std::ofstream out(path, std::ios::binary);
        out.write(data.data(), static_cast<std::streamsize>(data.size()));
    }
    const granary::server::FileDigest d = granary::server::sha256_of_file(path);
    EXPECT_EQ(d.sha256, openssl_sha256_hex(data));
    EXPECT_EQ(d.size_bytes, data.size());
    std::remove(path.c_str());
    try {
        granary::server::sha256_of_file(path);
        FAIL() << "a missing file was hashed";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
}
