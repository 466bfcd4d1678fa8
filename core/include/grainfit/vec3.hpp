#pragma once
// A 3-vector of doubles for the hot loops. Plain aggregate so that arrays of it stay packed
// (24 bytes) and the compiler keeps components in registers.
#include <cmath>

namespace grainfit {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;

  constexpr double& operator[](int k) { return k == 0 ? x : (k == 1 ? y : z); }
  constexpr double operator[](int k) const { return k == 0 ? x : (k == 1 ? y : z); }
  constexpr Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  constexpr Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  constexpr Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
};

constexpr Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
constexpr Vec3 operator*(const Vec3& a, double s) { return {s * a.x, s * a.y, s * a.z}; }
constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
/// Component-wise product (diagonal tensor times vector).
constexpr Vec3 hadamard(const Vec3& a, const Vec3& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
constexpr double norm2(const Vec3& a) { return dot(a, a); }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

/// Symmetric 3x3 tensor, stored as xx, yy, zz, yz, xz, xy.
struct Sym3 {
  double xx = 0, yy = 0, zz = 0, yz = 0, xz = 0, xy = 0;
  constexpr Sym3& operator+=(const Sym3& o) {
    xx += o.xx; yy += o.yy; zz += o.zz; yz += o.yz; xz += o.xz; xy += o.xy;
    return *this;
  }
  constexpr Sym3& operator*=(double s) {
    xx *= s; yy *= s; zz *= s; yz *= s; xz *= s; xy *= s;
    return *this;
  }
  constexpr Vec3 diagonal() const { return {xx, yy, zz}; }
};

}  // namespace grainfit
