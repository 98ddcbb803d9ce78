#include "dem/huge_page_array.hpp"

#include <cstdint>
#include <utility>

#include <gtest/gtest.h>

namespace granary::dem {
namespace {

struct Record {  // the size of the packed pair kinematics
    double values[12];
};

// Fill every element, then read every one back: each size class (empty, heap, mapped with a
// rounded-up last extent, mapped in whole extents) holds what is written to it.
void expect_holds_every_element(std::size_t n) {
    HugePageArray<Record> a(n);
    ASSERT_EQ(a.size(), n);
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 12; ++c) a[i].values[c] = static_cast<double>(i * 12 + c);
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 12; ++c) ASSERT_EQ(a[i].values[c], static_cast<double>(i * 12 + c)) << i;
}

TEST(HugePageArray, HoldsEveryElementAtEverySize) {
    for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}, (std::size_t{2} << 20) / sizeof(Record) - 1,
                          (std::size_t{2} << 20) / sizeof(Record), std::size_t{31755}, std::size_t{100003}})
        expect_holds_every_element(n);
}

#if defined(__linux__)  // (elsewhere the heap serves every size)
TEST(HugePageArray, LargeArraysStartOnAHugePageBoundary) {
    HugePageArray<Record> a(31755);  // 3 MB
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a.get()) % (std::uintptr_t{2} << 20), 0u);
}

// From 128 KB up, an array is its own mapping (page-aligned), not a heap block (which starts past
// the heap's chunk header): released, its pages go back to the kernel instead of staying in a
// heap that a later, larger array cannot reuse.
TEST(HugePageArray, MidSizedArraysHaveTheirOwnPages) {
    HugePageArray<Record> a((std::size_t{1} << 20) / sizeof(Record));  // 1 MB
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a.get()) % 4096, 0u);
}
#endif

TEST(HugePageArray, MoveTransfersOwnershipAndEmptiesTheSource) {
    HugePageArray<Record> a(40000);
    a[39999].values[0] = 7.0;
    Record* data = a.get();
    HugePageArray<Record> b(std::move(a));
    EXPECT_EQ(b.get(), data);
    EXPECT_EQ(b[39999].values[0], 7.0);
    EXPECT_EQ(a.size(), 0u);
    EXPECT_EQ(a.get(), nullptr);
    HugePageArray<Record> c(10);
    c = std::move(b);
    EXPECT_EQ(c.size(), 40000u);
    EXPECT_EQ(c[39999].values[0], 7.0);
    c.reset();
    EXPECT_EQ(c.size(), 0u);
}

}  // namespace
}  // namespace granary::dem
