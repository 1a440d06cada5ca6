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
    explicit WatertightRay(const Ray& r) : o(r.o) {
        kz = max_dimension(vabs(r.d));
        kx = kz == 2 ? 0 : kz + 1;
        ky = kx == 2 ? 0 : kx + 1;
        if (r.d[kz] < 0) std::swap(kx, ky);
        sx = r.d[kx] / r.d[kz];
        sy = r.d[ky] / r.d[kz];
        sz = 1.0f / r.d[kz];
    }
};

struct TriangleHit {
    float t;
    float b1, b2;  // barycentrics of vertices 1 and 2
    uint32_t prim;
};

namespace detail {
// Double-precision edge functions for one lane whose float edge test hit exactly zero.
inline void edges_in_double(const WatertightRay& r, const TrianglePacket& p, int lane, float& u, float& v,
                            float& w) {
    auto sheared = [&](const float (*v3)[4], double& x, double& y) {
        double ax = v3[r.kx][lane] - r.o[r.kx], ay = v3[r.ky][lane] - r.o[r.ky], az = v3[r.kz][lane] - r.o[r.kz];
        x = ax - double(r.sx) * az;
        y = ay - double(r.sy) * az;
    };
    double ax, ay, bx, by, cx, cy;
    sheared(p.v0, ax, ay);
    sheared(p.v1, bx, by);
    sheared(p.v2, cx, cy);
    u = float(cx * by - cy * bx);
    v = float(ax * cy - ay * cx);
    w = float(bx * ay - by * ax);
}
}  // namespace detail

// Tests `count` lanes of the packet; on a closer hit than `best.t` updates `best` and returns true.
inline bool intersect_packet(const WatertightRay& r, const TrianglePacket& p, uint32_t count, TriangleHit& best) {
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
    alignas(16) float tt[4], b1[4], b2[4];
    _mm_store_ps(tt, _mm_mul_ps(t_scaled, inv_det));
    _mm_store_ps(b1, _mm_mul_ps(v, inv_det));
    _mm_store_ps(b2, _mm_mul_ps(w, inv_det));
    bool hit = false;
    for (int lane = 0; lane < 4; ++lane) {
        if ((mask & (1 << lane)) && tt[lane] < best.t) {
            best = {tt[lane], b1[lane], b2[lane], p.prim[lane]};
            hit = true;
        }
    }
    return hit;
}

}  // namespace fiiray
