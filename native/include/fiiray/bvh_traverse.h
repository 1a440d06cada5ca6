// Closest-hit and any-hit traversal of a Bvh4, generic over what a leaf holds.
#pragma once
#include <immintrin.h>
#include "fiiray/bvh.h"
#include "fiiray/ray.h"

namespace fiiray {

struct RayBoxData {
    __m128 o[3], inv_d[3];
    explicit RayBoxData(const Ray& r) {
        for (int a = 0; a < 3; ++a) {
            o[a] = _mm_set1_ps(r.o[a]);
            // A zero component gives +-inf; the min/max order below then drops any NaN.
            inv_d[a] = _mm_set1_ps(1.0f / r.d[a]);
        }
    }
};

// Entry distances of the four child boxes; lanes missing within (0, tmax) get +inf.
inline __m128 intersect_children(const Bvh4Node& n, const RayBoxData& r, float tmax, int& mask) {
    __m128 tnear = _mm_setzero_ps();
    __m128 tfar = _mm_set1_ps(tmax);
    for (int a = 0; a < 3; ++a) {
        __m128 t0 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n.lo[a]), r.o[a]), r.inv_d[a]);
        __m128 t1 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n.hi[a]), r.o[a]), r.inv_d[a]);
        tnear = _mm_max_ps(_mm_min_ps(t0, t1), tnear);
        tfar = _mm_min_ps(_mm_max_ps(t0, t1), tfar);
    }
    // Conservative far bound (Ize 2013) so rounding never culls a box the ray touches.
    tfar = _mm_mul_ps(tfar, _mm_set1_ps(1.0f + 4 * 0x1p-24f));
    __m128 hit = _mm_cmple_ps(tnear, tfar);
    mask = _mm_movemask_ps(hit);
    return _mm_blendv_ps(_mm_set1_ps(kInf), tnear, hit);
}

// Visits leaves front to back. leaf(first, count, tmax&) tests a leaf and may shrink tmax;
// with any_hit it returns true to stop at the first hit.
template <bool AnyHit, typename LeafFn>
inline bool traverse_bvh4(const Bvh4& bvh, const Ray& ray, float& tmax, LeafFn&& leaf) {
    if (bvh.nodes.empty()) return false;
    RayBoxData rb(ray);
    struct Entry {
        uint32_t node;
        float t;
    };
    Entry stack[256];  // the builder bounds the depth, see bvh_build.cpp
    int sp = 0;
    stack[sp++] = {0, 0.0f};
    bool found = false;
    while (sp > 0) {
        Entry e = stack[--sp];
        if (e.t > tmax) continue;
        const Bvh4Node& n = bvh.nodes[e.node];
        int mask;
        alignas(16) float dist[4];
        _mm_store_ps(dist, intersect_children(n, rb, tmax, mask));
        // Children hit, sorted far to near so the nearest is popped first.
        int order[4], k = 0;
        for (int lane = 0; lane < 4; ++lane)
            if ((mask & (1 << lane)) && n.child[lane] != Bvh4Node::kEmpty) order[k++] = lane;
        for (int i = 1; i < k; ++i)
            for (int j = i; j > 0 && dist[order[j]] > dist[order[j - 1]]; --j) std::swap(order[j], order[j - 1]);
        for (int i = 0; i < k; ++i) {
            uint32_t c = n.child[order[i]];
            if (Bvh4Node::is_leaf(c)) continue;
            stack[sp++] = {c, dist[order[i]]};
        }
        // Leaves are tested immediately, nearest first; they may shrink tmax for the rest.
        for (int i = k - 1; i >= 0; --i) {
            uint32_t c = n.child[order[i]];
            if (!Bvh4Node::is_leaf(c) || dist[order[i]] > tmax) continue;
            if (leaf(Bvh4Node::leaf_first(c), Bvh4Node::leaf_count(c), tmax)) {
                found = true;
                if constexpr (AnyHit) return true;
            }
        }
    }
    return found;
}

}  // namespace fiiray
