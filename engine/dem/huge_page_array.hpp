#pragma once
// Arrays of megabytes that are allocated afresh at every neighbour rebuild (the packed pair
// kinematics, the carried-over histories) are backed by transparent huge pages (2 MB) where the
// kernel offers them (Linux, THP "madvise" or "always"). A fresh 4 KB page costs a fault on its
// first touch, and on a VM with page-table isolation a fault costs about 12 us: 13 ms to first
// touch 4 MB, against 0.2 ms in huge pages. The pages are also populated in one call at
// allocation, so the 4 KB tail is not faulted in page by page. On the `perf` bench case's
// discharge, huge pages cut the page faults 3.3-fold, and populating them a further 5-fold,
// which halves the system time.
//
// Arrays under 2 MB are not rounded up to a huge page: from 128 KB they get their own mapping of
// 4 KB pages (given back when freed), and below that they come from the heap, as with operator new.
#include <cstddef>
#include <new>
#include <type_traits>

namespace granary::dem {

namespace huge_pages {
void* allocate(std::size_t bytes);               // never null (throws std::bad_alloc)
void release(void* p, std::size_t bytes) noexcept;
}  // namespace huge_pages

// A fixed-size array of trivially constructible T, default-initialised (its contents are
// undefined: whoever uses it fills it).
template <class T>
class HugePageArray {
    static_assert(std::is_trivially_default_constructible_v<T> && std::is_trivially_destructible_v<T>);

public:
    HugePageArray() = default;
    explicit HugePageArray(std::size_t n) : data_(n ? static_cast<T*>(huge_pages::allocate(n * sizeof(T))) : nullptr), size_(n) {}
    HugePageArray(HugePageArray&& o) noexcept : data_(o.data_), size_(o.size_) { o.data_ = nullptr, o.size_ = 0; }
    HugePageArray& operator=(HugePageArray&& o) noexcept {
        if (this != &o) {
            reset();
            data_ = o.data_, size_ = o.size_;
            o.data_ = nullptr, o.size_ = 0;
        }
        return *this;
    }
    HugePageArray(const HugePageArray&) = delete;
    HugePageArray& operator=(const HugePageArray&) = delete;
    ~HugePageArray() { reset(); }

    void reset() noexcept {
        if (data_) huge_pages::release(data_, size_ * sizeof(T));
        data_ = nullptr, size_ = 0;
    }
    std::size_t size() const { return size_; }
    T* get() { return data_; }
    const T* get() const { return data_; }
    T& operator[](std::size_t i) { return data_[i]; }
    const T& operator[](std::size_t i) const { return data_[i]; }

private:
    T* data_ = nullptr;
    std::size_t size_ = 0;
};

}  // namespace granary::dem
