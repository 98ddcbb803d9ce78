#pragma once
// Minimal binary (de)serialisation for checkpoints: trivially copyable values and vectors
// of them (plain data; Eigen fixed-size vectors are plain doubles in memory), with a tag per section so a mismatched file fails loudly instead of silently.
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace granary::dem {

class BinaryWriter {
public:
    explicit BinaryWriter(std::ostream& out) : out_(out) {}
    template <class T>
    void value(const T& v) {
        out_.write(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    template <class T>
    void vector(const std::vector<T>& v) {
        value<std::uint64_t>(v.size());
        if (!v.empty()) out_.write(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
    }
    void string(const std::string& s) {
        value<std::uint64_t>(s.size());
        out_.write(s.data(), static_cast<std::streamsize>(s.size()));
    }
    void tag(const char (&t)[5]) { out_.write(t, 4); }

private:
    std::ostream& out_;
};

class BinaryReader {
public:
    explicit BinaryReader(std::istream& in) : in_(in) {}
    template <class T>
    void value(T& v) {
        in_.read(reinterpret_cast<char*>(&v), sizeof(T));
        check();
    }
    template <class T>
    T value() {
        T v;
        value(v);
        return v;
    }
    template <class T>
    void vector(std::vector<T>& v) {
        const auto n = value<std::uint64_t>();
        if (n > (1ULL << 34) / sizeof(T)) throw std::runtime_error("checkpoint: corrupt vector size");
        v.resize(n);
        if (n) in_.read(reinterpret_cast<char*>(v.data()), sizeof(T) * n);
        check();
    }
    std::string string() {
        const auto n = value<std::uint64_t>();
        if (n > (1ULL << 30)) throw std::runtime_error("checkpoint: corrupt string size");
        std::string s(n, '\0');
        in_.read(s.data(), static_cast<std::streamsize>(n));
        check();
        return s;
    }
    void tag(const char (&t)[5]) {
        char got[4];
        in_.read(got, 4);
        check();
        if (std::string(got, 4) != std::string(t, 4))
            throw std::runtime_error(std::string("checkpoint: expected section ") + t);
    }

private:
    void check() {
        if (!in_) throw std::runtime_error("checkpoint: truncated file");
    }
    std::istream& in_;
};

}  // namespace granary::dem
