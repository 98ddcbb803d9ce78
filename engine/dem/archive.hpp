#pragma once
// One serialisation routine per owner of state, for both directions: an owner's
// transfer(Archive&) lists its fields once, and the archive writes them (saving) or reads them
// back into place (loading), so save and load cannot drift apart. The bytes are those of
// BinaryWriter / BinaryReader (binary_io.hpp).
#include <cstdint>
#include <istream>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "dem/binary_io.hpp"

namespace granary::dem {

class Archive {
public:
    explicit Archive(std::ostream& out) { writer_.emplace(out); }
    explicit Archive(std::istream& in) { reader_.emplace(in); }
    Archive(const Archive&) = delete;
    Archive& operator=(const Archive&) = delete;

    bool loading() const { return reader_.has_value(); }

    // A trivially copyable value, or a vector of them.
    template <class T>
    void transfer(T& v) {
        // (Eigen's fixed-size vectors are plain doubles, but not trivially copyable by the trait.)
        static_assert(std::is_trivially_destructible_v<T> && !std::is_pointer_v<T>, "a value is transferred as its bytes");
        if (loading()) reader_->value(v);
        else writer_->value(v);
    }
    template <class T>
    void transfer(std::vector<T>& v) {
        if (loading()) reader_->vector(v);
        else writer_->vector(v);
    }
    void transfer(std::string& s) {
        if (loading()) s = reader_->string();
        else writer_->string(s);
    }
    // The length of a container whose elements are transferred one by one after it: saving,
    // `n` is written; loading, it is read (at most `limit`, else the file is corrupt: `what`).
    std::size_t size(std::size_t n, std::uint64_t limit, const char* what) {
        std::uint64_t count = n;
        transfer(count);
        if (loading() && count > limit) throw std::runtime_error(std::string("checkpoint: corrupt ") + what);
        return static_cast<std::size_t>(count);
    }
    // A section tag: written, or checked.
    void tag(const char (&t)[5]) {
        if (loading()) reader_->tag(t);
        else writer_->tag(t);
    }

private:
    std::optional<BinaryWriter> writer_;
    std::optional<BinaryReader> reader_;
};

}  // namespace granary::dem
