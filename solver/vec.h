#pragma once
// Small vector and quaternion types for the solver's host code. The names and
// free functions mirror GLSL (dot, cross, length, normalize) so that the
// formulas in solver/shared/*.glsl compile unchanged as C++ and as GLSL.
#include <cmath>

namespace sp {

template <class T>
struct Vec3 {
  T x{}, y{}, z{};
  constexpr Vec3() = default;
  constexpr explicit Vec3(T s) : x(s), y(s), z(s) {}
  constexpr Vec3(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
  template <class U>
  constexpr explicit Vec3(const Vec3<U>& o) : x(T(o.x)), y(T(o.y)), z(T(o.z)) {}
  constexpr Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  constexpr Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  constexpr Vec3& operator*=(T s) { x *= s; y *= s; z *= s; return *this; }
  constexpr T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr const T& operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};
template <class T> constexpr Vec3<T> operator+(Vec3<T> a, const Vec3<T>& b) { return a += b; }
template <class T> constexpr Vec3<T> operator-(Vec3<T> a, const Vec3<T>& b) { return a -= b; }
template <class T> constexpr Vec3<T> operator-(const Vec3<T>& a) { return {-a.x, -a.y, -a.z}; }
template <class T> constexpr Vec3<T> operator*(Vec3<T> a, T s) { return a *= s; }
template <class T> constexpr Vec3<T> operator*(T s, Vec3<T> a) { return a *= s; }
template <class T> constexpr Vec3<T> operator/(Vec3<T> a, T s) { return a *= (T(1) / s); }
template <class T> constexpr T dot(const Vec3<T>& a, const Vec3<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T> constexpr Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T> inline T length(const Vec3<T>& a) { return std::sqrt(dot(a, a)); }
template <class T> inline Vec3<T> normalize(const Vec3<T>& a) { return a / length(a); }

/// Quaternion stored as GLSL's vec4 would hold it: (x, y, z) vector part, w scalar.
template <class T>
struct Vec4 {
  T x{}, y{}, z{}, w{};
  constexpr Vec4() = default;
  constexpr explicit Vec4(T s) : x(s), y(s), z(s), w(s) {}
  constexpr Vec4(T x_, T y_, T z_, T w_) : x(x_), y(y_), z(z_), w(w_) {}
  constexpr Vec4(const Vec3<T>& v, T w_) : x(v.x), y(v.y), z(v.z), w(w_) {}
  template <class U>
  constexpr explicit Vec4(const Vec4<U>& o) : x(T(o.x)), y(T(o.y)), z(T(o.z)), w(T(o.w)) {}
  constexpr Vec3<T> xyz() const { return {x, y, z}; }
};
template <class T> constexpr Vec4<T> operator+(const Vec4<T>& a, const Vec4<T>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w}; }
template <class T> constexpr Vec4<T> operator*(const Vec4<T>& a, T s) { return {a.x * s, a.y * s, a.z * s, a.w * s}; }
template <class T> constexpr Vec4<T> operator*(T s, const Vec4<T>& a) { return a * s; }
template <class T> constexpr T dot(const Vec4<T>& a, const Vec4<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w; }
template <class T> inline T length(const Vec4<T>& a) { return std::sqrt(dot(a, a)); }
template <class T> inline Vec4<T> normalize(const Vec4<T>& a) { return a * (T(1) / length(a)); }

using Vec3d = Vec3<double>;
using Vec4d = Vec4<double>;

}  // namespace sp
