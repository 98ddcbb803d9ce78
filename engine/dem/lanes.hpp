#pragma once
// Number types for the contact kernel, which is written once over a type T:
//   double   one contact (walls, tests, CPUs without AVX2);
//   Pack4    four contacts side by side, one per lane of a 256-bit register (particle pairs).
// Every operation on a Pack4 is the same IEEE operation on each lane as on a double (add,
// multiply, divide and square root are correctly rounded; no fused multiply-add, no
// reassociation), so a contact gets the same bits in either form. The kernel is the seam that
// keeps it so: branches become select(), and Vec3Of spells out Eigen's evaluation order.
#include <cmath>
#include <cstring>

#include "dem/vec3.hpp"

// Packs are passed only between inlined functions, so the ABI note GCC gives for AVX-sized
// arguments in translation units built without AVX does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace granary::dem::lanes {

using Pack4 = double __attribute__((vector_size(32)));    // GCC/Clang vector extension
using Mask4 = decltype(Pack4{} > Pack4{});  // 64-bit integer lanes, all ones where a comparison holds
constexpr int kPackLanes = 4;

[[gnu::always_inline]] inline double sqrt(double a) { return std::sqrt(a); }
[[gnu::always_inline]] inline Pack4 sqrt(Pack4 a) {
    Pack4 r;  // one vsqrtpd (the engine is built with -fno-math-errno)
    for (int l = 0; l < kPackLanes; ++l) r[l] = std::sqrt(a[l]);
    return r;
}
[[gnu::always_inline]] inline double abs(double a) { return std::abs(a); }
[[gnu::always_inline]] inline Pack4 abs(Pack4 a) {  // clears the sign bit, as fabs does
    return reinterpret_cast<Pack4>(reinterpret_cast<Mask4>(a) & 0x7fffffffffffffffL);
}
[[gnu::always_inline]] inline double select(bool c, double a, double b) { return c ? a : b; }
[[gnu::always_inline]] inline Pack4 select(Mask4 c, Pack4 a, Pack4 b) { return c ? a : b; }

// Width-generic access, so one loop body serves both types: T holds width<T> contacts.
template <class T> constexpr int width = 1;
template <> constexpr int width<Pack4> = kPackLanes;

template <class T> [[gnu::always_inline]] inline T load(const double* p);  // width<T> values
template <> [[gnu::always_inline]] inline double load<double>(const double* p) { return *p; }
template <> [[gnu::always_inline]] inline Pack4 load<Pack4>(const double* p) {
    Pack4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
template <class T> [[gnu::always_inline]] inline T broadcast(double a);  // every lane a
template <> [[gnu::always_inline]] inline double broadcast<double>(double a) { return a; }
template <> [[gnu::always_inline]] inline Pack4 broadcast<Pack4>(double a) { return Pack4{a, a, a, a}; }  // keeps -0
[[gnu::always_inline]] inline double lane(double v, int) { return v; }
[[gnu::always_inline]] inline double lane(Pack4 v, int l) { return v[l]; }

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
