#pragma once
// Number types for the contact kernel, which is written once over a type T:
//   double   one contact (walls, tests, CPUs without AVX2);
//   Pack4    four contacts side by side, one per lane of a 256-bit register (AVX2);
//   Pack8    eight, one per lane of a 512-bit register (AVX-512).
// Every operation on a pack is the same IEEE operation on each lane as on a double (add,
// multiply, divide and square root are correctly rounded; no fused multiply-add: the engine is
// built with -ffp-contract=off, as AVX-512 has FMA; no reassociation), so a contact gets the
// same bits in any form. The kernel is the seam that
// keeps it so: branches become select(), and Vec3Of spells out Eigen's evaluation order.
#include <cmath>
#include <cstring>
#include <type_traits>

#include "dem/vec3.hpp"

// Packs are passed only between inlined functions, so the ABI note GCC gives for AVX-sized
// arguments in translation units built without AVX does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace granary::dem::lanes {

using Pack4 = double __attribute__((vector_size(32)));    // GCC/Clang vector extension
using Mask4 = decltype(Pack4{} > Pack4{});  // 64-bit integer lanes, all ones where a comparison holds
using Pack8 = double __attribute__((vector_size(64)));
using Mask8 = decltype(Pack8{} > Pack8{});

// Width-generic access, so one loop body serves every type: T holds width<T> contacts.
template <class T> constexpr int width = 1;
template <> constexpr int width<Pack4> = 4;
template <> constexpr int width<Pack8> = 8;
template <class T> constexpr bool is_pack = width<T> > 1;

[[gnu::always_inline]] inline double sqrt(double a) { return std::sqrt(a); }
template <class P, class = std::enable_if_t<is_pack<P>>>
[[gnu::always_inline]] inline P sqrt(P a) {
    P r;  // one vsqrtpd (the engine is built with -fno-math-errno)
    for (int l = 0; l < width<P>; ++l) r[l] = std::sqrt(a[l]);
    return r;
}
[[gnu::always_inline]] inline double abs(double a) { return std::abs(a); }
template <class P, class = std::enable_if_t<is_pack<P>>>
[[gnu::always_inline]] inline P abs(P a) {  // clears the sign bit, as fabs does
    using Mask = decltype(P{} > P{});
    return reinterpret_cast<P>(reinterpret_cast<Mask>(a) & 0x7fffffffffffffffL);
}
[[gnu::always_inline]] inline double select(bool c, double a, double b) { return c ? a : b; }
[[gnu::always_inline]] inline Pack4 select(Mask4 c, Pack4 a, Pack4 b) { return c ? a : b; }
[[gnu::always_inline]] inline Pack8 select(Mask8 c, Pack8 a, Pack8 b) { return c ? a : b; }

template <class T> [[gnu::always_inline]] inline T load(const double* p);  // width<T> values
template <> [[gnu::always_inline]] inline double load<double>(const double* p) { return *p; }
template <> [[gnu::always_inline]] inline Pack4 load<Pack4>(const double* p) {
    Pack4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
template <> [[gnu::always_inline]] inline Pack8 load<Pack8>(const double* p) {
    Pack8 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
template <class T> [[gnu::always_inline]] inline T broadcast(double a);  // every lane a
template <> [[gnu::always_inline]] inline double broadcast<double>(double a) { return a; }
template <> [[gnu::always_inline]] inline Pack4 broadcast<Pack4>(double a) { return Pack4{a, a, a, a}; }  // keeps -0
template <> [[gnu::always_inline]] inline Pack8 broadcast<Pack8>(double a) { return Pack8{a, a, a, a, a, a, a, a}; }
[[gnu::always_inline]] inline double lane(double v, int) { return v; }
[[gnu::always_inline]] inline double lane(Pack4 v, int l) { return v[l]; }
[[gnu::always_inline]] inline double lane(Pack8 v, int l) { return v[l]; }

// A 3-vector of T. Component order of dot products and cross products is Eigen's (a test pins
// it against Eigen::Vector3d), so that T = double reproduces the Eigen expressions bit for bit.
template <class T>
struct Vec3Of {
    T x, y, z;
    static Vec3Of zero() { return {T{}, T{}, T{}}; }
    Vec3Of& operator+=(const Vec3Of& b) { x = x + b.x; y = y + b.y; z = z + b.z; return *this; }
    Vec3Of& operator-=(const Vec3Of& b) { x = x - b.x; y = y - b.y; z = z - b.z; return *this; }
    Vec3Of& operator*=(T s) { x = x * s; y = y * s; z = z * s; return *this; }
};

template <class T> [[gnu::always_inline]] inline Vec3Of<T> operator+(const Vec3Of<T>& a, const Vec3Of<T>& b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T> [[gnu::always_inline]] inline Vec3Of<T> operator-(const Vec3Of<T>& a, const Vec3Of<T>& b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T> [[gnu::always_inline]] inline Vec3Of<T> operator-(const Vec3Of<T>& a) { return {-a.x, -a.y, -a.z}; }
template <class T, class S> [[gnu::always_inline]] inline Vec3Of<T> operator*(S s, const Vec3Of<T>& a) {
    return {s * a.x, s * a.y, s * a.z};
}
template <class T, class S> [[gnu::always_inline]] inline Vec3Of<T> operator*(const Vec3Of<T>& a, S s) {
    return {a.x * s, a.y * s, a.z * s};
}
template <class T, class S> [[gnu::always_inline]] inline Vec3Of<T> operator/(const Vec3Of<T>& a, S s) {
    return {a.x / s, a.y / s, a.z / s};
}
template <class T> [[gnu::always_inline]] inline T dot(const Vec3Of<T>& a, const Vec3Of<T>& b) {
    return (a.x * b.x + a.y * b.y) + a.z * b.z;  // as Eigen (SSE2 build): a packet of x, y, then z
}
template <class T> [[gnu::always_inline]] inline T squared_norm(const Vec3Of<T>& a) { return dot(a, a); }
template <class T> [[gnu::always_inline]] inline T norm(const Vec3Of<T>& a) { return sqrt(squared_norm(a)); }
template <class T> [[gnu::always_inline]] inline Vec3Of<T> cross(const Vec3Of<T>& a, const Vec3Of<T>& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

[[gnu::always_inline]] inline Vec3Of<double> of(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
[[gnu::always_inline]] inline Vec3 eigen(const Vec3Of<double>& v) { return {v.x, v.y, v.z}; }

}  // namespace granary::dem::lanes

#pragma GCC diagnostic pop
