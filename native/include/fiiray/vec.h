// Small fixed-size vector and matrix types used throughout the core.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace fiiray {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 0.31830988618379067154f;
constexpr float kInf = __builtin_huge_valf();

struct Vec2 {
    float x = 0, y = 0;
    constexpr Vec2() = default;
    constexpr Vec2(float x_, float y_) : x(x_), y(y_) {}
    Vec2 operator+(Vec2 o) const { return {x + o.x, y + o.y}; }
    Vec2 operator-(Vec2 o) const { return {x - o.x, y - o.y}; }
    Vec2 operator*(float s) const { return {x * s, y * s}; }
};

struct Vec3 {
    float x = 0, y = 0, z = 0;
    constexpr Vec3() = default;
    constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
    constexpr explicit Vec3(float s) : x(s), y(s), z(s) {}
    float operator[](int i) const { return (&x)[i]; }
    float& operator[](int i) { return (&x)[i]; }
    Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
    Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
    Vec3 operator-() const { return {-x, -y, -z}; }
    Vec3 operator*(const Vec3& o) const { return {x * o.x, y * o.y, z * o.z}; }
    Vec3 operator/(const Vec3& o) const { return {x / o.x, y / o.y, z / o.z}; }
    Vec3 operator*(float s) const { return {x * s, y * s, z * s}; }
    Vec3 operator/(float s) const { return *this * (1.0f / s); }
    Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
    Vec3& operator*=(const Vec3& o) { x *= o.x; y *= o.y; z *= o.z; return *this; }
    Vec3& operator*=(float s) { x *= s; y *= s; z *= s; return *this; }
};
inline Vec3 operator*(float s, const Vec3& v) { return v * s; }
inline float dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length_squared(const Vec3& v) { return dot(v, v); }
inline float length(const Vec3& v) { return std::sqrt(dot(v, v)); }
inline Vec3 normalize(const Vec3& v) { return v / length(v); }
inline Vec3 vmin(const Vec3& a, const Vec3& b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
inline Vec3 vmax(const Vec3& a, const Vec3& b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
inline Vec3 vabs(const Vec3& a) { return {std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}; }
inline float max_component(const Vec3& v) { return std::max(v.x, std::max(v.y, v.z)); }
inline int max_dimension(const Vec3& v) { return v.x > v.y ? (v.x > v.z ? 0 : 2) : (v.y > v.z ? 1 : 2); }
inline bool is_finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Radiometric quantities are RGB triples; a separate name keeps intent visible.
using Spectrum = Vec3;
inline float luminance(const Spectrum& s) { return 0.2126f * s.x + 0.7152f * s.y + 0.0722f * s.z; }
inline bool is_black(const Spectrum& s) { return s.x == 0 && s.y == 0 && s.z == 0; }

// Orthonormal basis around a unit normal (Duff et al. 2017, branchless).
struct Frame {
    Vec3 s, t, n;
    Frame() = default;
    explicit Frame(const Vec3& normal) : n(normal) {
        float sign = std::copysign(1.0f, n.z);
        float a = -1.0f / (sign + n.z);
        float b = n.x * n.y * a;
        s = {1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x};
        t = {b, sign + n.y * n.y * a, -n.y};
    }
    // Given orthonormal axes (either handedness).
    Frame(const Vec3& s_, const Vec3& t_, const Vec3& n_) : s(s_), t(t_), n(n_) {}
    Vec3 to_local(const Vec3& v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
    Vec3 to_world(const Vec3& v) const { return s * v.x + t * v.y + n * v.z; }
};

struct Bounds3 {
    Vec3 lo{kInf}, hi{-kInf};
    void extend(const Vec3& p) { lo = vmin(lo, p); hi = vmax(hi, p); }
    void extend(const Bounds3& b) { lo = vmin(lo, b.lo); hi = vmax(hi, b.hi); }
    Vec3 diagonal() const { return hi - lo; }
    Vec3 center() const { return (lo + hi) * 0.5f; }
    bool empty() const { return lo.x > hi.x; }
    float surface_area() const {
        if (empty()) return 0;
        Vec3 d = diagonal();
        return 2 * (d.x * d.y + d.y * d.z + d.z * d.x);
    }
};

// Bound on the relative error of n chained float operations, (n eps) / (1 - n eps), with eps half
// an ulp of 1 (Higham's gamma_n, as used by pbrt's error analysis).
constexpr float gamma_bound(int n) {
    constexpr float eps = 0x1p-24f;
    return (n * eps) / (1 - n * eps);
}

// Affine transform stored as a 3x4 row-major matrix plus its inverse.
struct Transform {
    float m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    float inv[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    Vec3 point(const Vec3& p) const { return apply(m, p, 1.0f); }
    Vec3 vector(const Vec3& v) const { return apply(m, v, 0.0f); }
    Vec3 inv_point(const Vec3& p) const { return apply(inv, p, 1.0f); }
    Vec3 inv_vector(const Vec3& v) const { return apply(inv, v, 0.0f); }
    // Absolute error bounds of point() and inv_point() as computed in float.
    Vec3 point_error(const Vec3& p) const { return apply_abs(m, p) * gamma_bound(3); }
    Vec3 inv_point_error(const Vec3& p) const { return apply_abs(inv, p) * gamma_bound(3); }
    // Normals transform by the inverse transpose.
    Vec3 normal(const Vec3& n) const {
        return {inv[0][0] * n.x + inv[1][0] * n.y + inv[2][0] * n.z,
                inv[0][1] * n.x + inv[1][1] * n.y + inv[2][1] * n.z,
                inv[0][2] * n.x + inv[1][2] * n.y + inv[2][2] * n.z};
    }
    bool is_identity() const {
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c)
                if (m[r][c] != (r == c ? 1.0f : 0.0f)) return false;
        return true;
    }

private:
    static Vec3 apply_abs(const float a[3][4], const Vec3& v) {
        Vec3 r;
        for (int i = 0; i < 3; ++i)
            r[i] = std::fabs(a[i][0] * v.x) + std::fabs(a[i][1] * v.y) + std::fabs(a[i][2] * v.z) + std::fabs(a[i][3]);
        return r;
    }
    static Vec3 apply(const float a[3][4], const Vec3& v, float w) {
        return {a[0][0] * v.x + a[0][1] * v.y + a[0][2] * v.z + a[0][3] * w,
                a[1][0] * v.x + a[1][1] * v.y + a[1][2] * v.z + a[1][3] * w,
                a[2][0] * v.x + a[2][1] * v.y + a[2][2] * v.z + a[2][3] * w};
    }
};

}  // namespace fiiray
