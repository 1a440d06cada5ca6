// Watertight ray-triangle intersection (Woop, Benthin & Wald, JCGT 2013), four triangles at once.
//
// The ray is sheared so it runs along +z from the origin; edge functions are then evaluated in
// 2D, and exactly-zero edge values are recomputed in double precision. Shared edges and vertices
// are therefore never missed by both neighbouring triangles.
#pragma once
#include <immintrin.h>
#include "fiiray/mesh.h"
#include "fiiray/ray.h"

namespace fiiray {

struct WatertightRay {
    Vec3 o;
    int kx, ky, kz;
    float sx, sy, sz;
    float abs_dz;  // |d[kz]|, to bound errors in unscaled z
    explicit WatertightRay(const Ray& r) : o(r.o) {
        kz = max_dimension(vabs(r.d));
        kx = kz == 2 ? 0 : kz + 1;
        ky = kx == 2 ? 0 : kx + 1;
        if (r.d[kz] < 0) std::swap(kx, ky);
        sx = r.d[kx] / r.d[kz];
        sy = r.d[ky] / r.d[kz];
        sz = 1.0f / r.d[kz];
        abs_dz = std::fabs(r.d[kz]);
    }
};

struct TriangleHit {
    float t;
    float b1, b2;  // barycentrics of vertices 1 and 2
    uint32_t prim;
};

namespace detail {
// Sheared 2D coordinates of one lane's vertex, exactly as the SIMD path computes them in float.
inline void sheared(const WatertightRay& r, const float (*v3)[4], int lane, float& x, float& y) {
    float az = v3[r.kz][lane] - r.o[r.kz];
    x = (v3[r.kx][lane] - r.o[r.kx]) - r.sx * az;
    y = (v3[r.ky][lane] - r.o[r.ky]) - r.sy * az;
}

// Edge functions of one lane recomputed in double from the float sheared coordinates (whose
// products are then exact), for lanes whose float edge test gave exactly zero.
inline void edges_in_double(const WatertightRay& r, const TrianglePacket& p, int lane, float& u, float& v,
                            float& w) {
    float ax, ay, bx, by, cx, cy;
    sheared(r, p.v0, lane, ax, ay);
    sheared(r, p.v1, lane, bx, by);
    sheared(r, p.v2, lane, cx, cy);
    u = float(double(cx) * by - double(cy) * bx);
    v = float(double(ax) * cy - double(ay) * cx);
    w = float(double(bx) * ay - double(by) * ax);
}

// The hit distance of one lane in double precision with its own (far tighter) error bound, for
// lanes whose float t is too small to be certainly positive. Returns a negative value when even
// the double computation cannot tell t from zero.
inline double refined_t(const WatertightRay& r, const TrianglePacket& p, int lane) {
    double x[3], y[3], z[3];
    const float (*verts[3])[4] = {p.v0, p.v1, p.v2};
    for (int k = 0; k < 3; ++k) {
        double az = double(verts[k][r.kz][lane]) - r.o[r.kz];
        x[k] = (double(verts[k][r.kx][lane]) - r.o[r.kx]) - double(r.sx) * az;
        y[k] = (double(verts[k][r.ky][lane]) - r.o[r.ky]) - double(r.sy) * az;
        z[k] = double(r.sz) * az;
    }
    double e0 = x[2] * y[1] - y[2] * x[1], e1 = x[0] * y[2] - y[0] * x[2], e2 = x[1] * y[0] - y[1] * x[0];
    double det = e0 + e1 + e2;
    if (det == 0) return -1;
    double t = (e0 * z[0] + e1 * z[1] + e2 * z[2]) / det;
    auto g = [](int n) { return n * 0x1p-53 / (1 - n * 0x1p-53); };
    auto max3 = [](double a, double b, double c) { return std::max(std::fabs(a), std::max(std::fabs(b), std::fabs(c))); };
    double max_z = max3(z[0], z[1], z[2]), max_x = max3(x[0], x[1], x[2]), max_y = max3(y[0], y[1], y[2]);
    double max_zu = max_z * r.abs_dz * (1 + 0x1p-50);
    double max_e = max3(e0, e1, e2);
    // The float inputs (vertices, origin, shear) are exact here; only the double operations err.
    double dx = g(5) * (max_x + max_zu), dy = g(5) * (max_y + max_zu), dz = g(3) * max_z;
    double de = 2 * (g(2) * max_x * max_y + dy * max_x + dx * max_y);
    double dt = 3 * (g(3) * max_e * max_z + de * max_z + dz * max_e) / std::fabs(det);
    return t > dt ? t : -1;
}
}  // namespace detail

// Hits every candidate counts (unmasked surfaces).
struct AcceptEveryHit {
    bool operator()(const TriangleHit&) const { return true; }
};

// Tests `count` lanes of the packet; on a closer hit than `best.t` that `accept` takes (alpha
// masks refuse hits where the surface is cut away) updates `best` and returns true.
template <typename Accept = AcceptEveryHit>
inline bool intersect_packet(const WatertightRay& r, const TrianglePacket& p, uint32_t count, TriangleHit& best,
                             const Accept& accept = {}) {
    const __m128 ox = _mm_set1_ps(r.o[r.kx]), oy = _mm_set1_ps(r.o[r.ky]), oz = _mm_set1_ps(r.o[r.kz]);
    const __m128 sx = _mm_set1_ps(r.sx), sy = _mm_set1_ps(r.sy), sz = _mm_set1_ps(r.sz);
    auto load = [&](const float (*v3)[4], __m128& x, __m128& y, __m128& z) {
        __m128 az = _mm_sub_ps(_mm_load_ps(v3[r.kz]), oz);
        x = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(v3[r.kx]), ox), _mm_mul_ps(sx, az));
        y = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(v3[r.ky]), oy), _mm_mul_ps(sy, az));
        z = _mm_mul_ps(sz, az);
    };
    __m128 ax, ay, az, bx, by, bz, cx, cy, cz;
    load(p.v0, ax, ay, az);
    load(p.v1, bx, by, bz);
    load(p.v2, cx, cy, cz);
    __m128 u = _mm_sub_ps(_mm_mul_ps(cx, by), _mm_mul_ps(cy, bx));
    __m128 v = _mm_sub_ps(_mm_mul_ps(ax, cy), _mm_mul_ps(ay, cx));
    __m128 w = _mm_sub_ps(_mm_mul_ps(bx, ay), _mm_mul_ps(by, ax));

    const __m128 zero = _mm_setzero_ps();
    int zero_mask = _mm_movemask_ps(_mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(u, zero), _mm_cmpeq_ps(v, zero)),
                                              _mm_cmpeq_ps(w, zero)));
    zero_mask &= (1 << count) - 1;
    if (zero_mask) {
        alignas(16) float uu[4], vv[4], ww[4];
        _mm_store_ps(uu, u);
        _mm_store_ps(vv, v);
        _mm_store_ps(ww, w);
        for (int lane = 0; lane < 4; ++lane)
            if (zero_mask & (1 << lane)) detail::edges_in_double(r, p, lane, uu[lane], vv[lane], ww[lane]);
        u = _mm_load_ps(uu);
        v = _mm_load_ps(vv);
        w = _mm_load_ps(ww);
    }
    __m128 any_neg = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(u, zero), _mm_cmplt_ps(v, zero)), _mm_cmplt_ps(w, zero));
    __m128 any_pos = _mm_or_ps(_mm_or_ps(_mm_cmpgt_ps(u, zero), _mm_cmpgt_ps(v, zero)), _mm_cmpgt_ps(w, zero));
    __m128 det = _mm_add_ps(_mm_add_ps(u, v), w);
    __m128 t_scaled = _mm_add_ps(_mm_add_ps(_mm_mul_ps(u, az), _mm_mul_ps(v, bz)), _mm_mul_ps(w, cz));
    // Compare t * det against (0, tmax * det) with det's sign folded in, avoiding the division.
    const __m128 sign_bit = _mm_set1_ps(-0.0f);
    __m128 det_sign = _mm_and_ps(det, sign_bit);
    __m128 t_signed = _mm_xor_ps(t_scaled, det_sign);
    __m128 abs_det = _mm_andnot_ps(sign_bit, det);
    __m128 valid = _mm_andnot_ps(_mm_and_ps(any_neg, any_pos), _mm_cmpneq_ps(det, zero));
    valid = _mm_and_ps(valid, _mm_cmpgt_ps(t_signed, zero));
    valid = _mm_and_ps(valid, _mm_cmplt_ps(t_signed, _mm_mul_ps(_mm_set1_ps(best.t), abs_det)));
    int mask = _mm_movemask_ps(valid) & ((1 << count) - 1);
    if (!mask) return false;

    __m128 inv_det = _mm_div_ps(_mm_set1_ps(1.0f), det);
    __m128 t = _mm_mul_ps(t_scaled, inv_det);
    // Reject hits whose t is not certainly positive given the rounding of the computation above
    // (pbrt-v4's conservative bound): a ray leaving a surface never hits it again at t ~ 0.
    auto vmax3 = [](__m128 a, __m128 b, __m128 c) { return _mm_max_ps(a, _mm_max_ps(b, c)); };
    auto vabs = [&](__m128 x) { return _mm_andnot_ps(sign_bit, x); };
    __m128 max_z = vmax3(vabs(az), vabs(bz), vabs(cz));
    __m128 max_x = vmax3(vabs(ax), vabs(bx), vabs(cx));
    __m128 max_y = vmax3(vabs(ay), vabs(by), vabs(cy));
    __m128 max_e = vmax3(vabs(u), vabs(v), vabs(w));
    const __m128 g2 = _mm_set1_ps(gamma_bound(2)), g3 = _mm_set1_ps(gamma_bound(3)), g5 = _mm_set1_ps(gamma_bound(5));
    __m128 delta_z = _mm_mul_ps(g3, max_z);
    // The shear adds sx * z with |sx| <= 1, so the unscaled z bounds its error (pbrt uses the scaled
    // z, which is only an upper bound for unit-length directions: instanced rays are not).
    __m128 max_z_unscaled = _mm_mul_ps(max_z, _mm_set1_ps(r.abs_dz * (1 + 0x1p-22f)));
    __m128 delta_x = _mm_mul_ps(g5, _mm_add_ps(max_x, max_z_unscaled));
    __m128 delta_y = _mm_mul_ps(g5, _mm_add_ps(max_y, max_z_unscaled));
    __m128 delta_e = _mm_mul_ps(_mm_set1_ps(2.0f), _mm_add_ps(_mm_mul_ps(g2, _mm_mul_ps(max_x, max_y)),
                                                              _mm_add_ps(_mm_mul_ps(delta_y, max_x), _mm_mul_ps(delta_x, max_y))));
    __m128 delta_t = _mm_mul_ps(_mm_set1_ps(3.0f),
                                _mm_mul_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_mul_ps(g3, max_e), max_z), _mm_mul_ps(delta_e, max_z)),
                                                      _mm_mul_ps(delta_z, max_e)),
                                           vabs(inv_det)));
    alignas(16) float tt[4], b1[4], b2[4];
    _mm_store_ps(tt, t);
    // Lanes whose float t is not certainly positive get one double-precision look (rare: hits
    // right next to the ray origin, or on slivers whose float edge functions carry large errors).
    int uncertain = mask & ~_mm_movemask_ps(_mm_cmpgt_ps(t, delta_t));
    for (; uncertain; uncertain &= uncertain - 1) {
        int lane = __builtin_ctz(uncertain);
        double td = detail::refined_t(r, p, lane);
        if (td > 0 && td < best.t) tt[lane] = static_cast<float>(td);
        else mask &= ~(1 << lane);
    }
    if (!mask) return false;
    _mm_store_ps(b1, _mm_mul_ps(v, inv_det));
    _mm_store_ps(b2, _mm_mul_ps(w, inv_det));
    bool hit = false;
    for (int lane = 0; lane < 4; ++lane) {
        TriangleHit candidate{tt[lane], b1[lane], b2[lane], p.prim[lane]};
        if ((mask & (1 << lane)) && tt[lane] < best.t && accept(candidate)) {
            best = candidate;
            hit = true;
        }
    }
    return hit;
}

}  // namespace fiiray
