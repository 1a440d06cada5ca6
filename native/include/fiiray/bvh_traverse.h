// Closest-hit and any-hit traversal of a wide BVH, generic over what a leaf holds.
#pragma once
#include <immintrin.h>
#include "fiiray/bvh.h"
#include "fiiray/ray.h"

namespace fiiray {

static_assert(kBvhWidth == 8, "the box test below is written for 8-wide AVX nodes");

struct RayBoxData {
    __m256 o[3], inv_d[3];
    // A zero direction component makes 1/d infinite, and a ray lying exactly in a box's face
    // plane then computes 0 * inf = NaN for that slab; such rays take the NaN-aware test.
    bool has_zero_component = false;
    explicit RayBoxData(const Ray& r) {
        for (int a = 0; a < 3; ++a) {
            o[a] = _mm256_set1_ps(r.o[a]);
            inv_d[a] = _mm256_set1_ps(1.0f / r.d[a]);
            has_zero_component |= r.d[a] == 0;
        }
    }
};

// Entry distances of the child boxes; returns the mask of lanes hit within [0, tmax].
inline int intersect_children(const BvhNode& n, const RayBoxData& r, float tmax, float dist[kBvhWidth]) {
    __m256 tnear = _mm256_setzero_ps();
    __m256 tfar = _mm256_set1_ps(tmax);
    for (int a = 0; a < 3; ++a) {
        __m256 t0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(n.lo[a]), r.o[a]), r.inv_d[a]);
        __m256 t1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(n.hi[a]), r.o[a]), r.inv_d[a]);
        __m256 slab_near = _mm256_min_ps(t0, t1), slab_far = _mm256_max_ps(t0, t1);
        if (r.has_zero_component) {
            // A NaN slab (ray in the face plane) constrains nothing, as in pbrt's box test.
            __m256 nan_slab = _mm256_cmp_ps(t0, t1, _CMP_UNORD_Q);
            slab_near = _mm256_blendv_ps(slab_near, tnear, nan_slab);
            slab_far = _mm256_blendv_ps(slab_far, tfar, nan_slab);
        }
        // max/min return their second operand when one is NaN: the running bound survives.
        tnear = _mm256_max_ps(slab_near, tnear);
        tfar = _mm256_min_ps(slab_far, tfar);
    }
    // Conservative far bound (Ize 2013) so rounding never culls a box the ray touches.
    tfar = _mm256_mul_ps(tfar, _mm256_set1_ps(1.0f + 4 * 0x1p-24f));
    _mm256_storeu_ps(dist, tnear);
    int hit = _mm256_movemask_ps(_mm256_cmp_ps(tnear, tfar, _CMP_LE_OQ));
    __m256i empty = _mm256_cmpeq_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(n.child)),
                                       _mm256_set1_epi32(static_cast<int>(BvhNode::kEmpty)));
    return hit & ~_mm256_movemask_ps(_mm256_castsi256_ps(empty));
}

// Visits leaves front to back. leaf(first, count, tmax&) tests a leaf and may shrink tmax;
// with AnyHit it returns true to stop at the first hit. Takes the ray's box-test data, so that
// traversals of several BVHs by one ray set it up once.
template <bool AnyHit, typename LeafFn>
inline bool traverse_bvh(const Bvh& bvh, const RayBoxData& rb, float& tmax, LeafFn&& leaf) {
    if (bvh.nodes.empty()) return false;
    const BvhNode* nodes = bvh.nodes.data();
    struct Entry {
        uint32_t node;
        float t;
    };
    Entry stack[512];  // the builder bounds the depth, see bvh_build.cpp
    int sp = 0;
    uint32_t current = 0;
    bool found = false;
    for (;;) {
        const BvhNode& n = nodes[current];
        alignas(32) float dist[kBvhWidth];
        int mask = intersect_children(n, rb, tmax, dist);
        // Hit children sorted near to far.
        int order[kBvhWidth], k = 0;
        for (; mask; mask &= mask - 1) {
            int lane = __builtin_ctz(mask);
            int j = k++;
            for (; j > 0 && dist[order[j - 1]] > dist[lane]; --j) order[j] = order[j - 1];
            order[j] = lane;
        }
        // Leaves first, nearest first: a hit shrinks tmax and culls the farther inner children.
        int inner = 0;
        for (int i = 0; i < k; ++i) {
            uint32_t c = n.child[order[i]];
            if (!BvhNode::is_leaf(c)) {
                order[inner++] = order[i];
                continue;
            }
            if (dist[order[i]] > tmax) continue;
            if (leaf(BvhNode::leaf_first(c), BvhNode::leaf_count(c), tmax)) {
                found = true;
                if constexpr (AnyHit) return true;
            }
        }
        // Descend into the nearest inner child directly; push the others far to near.
        int next = -1;
        for (int i = inner - 1; i >= 0; --i) {
            if (dist[order[i]] > tmax) continue;
            if (next >= 0) stack[sp++] = {n.child[next], dist[next]};
            next = order[i];
        }
        if (next >= 0) {
            current = n.child[next];
            continue;
        }
        do {
            if (sp == 0) return found;
            --sp;
        } while (stack[sp].t > tmax);
        current = stack[sp].node;
    }
}

template <bool AnyHit, typename LeafFn>
inline bool traverse_bvh(const Bvh& bvh, const Ray& ray, float& tmax, LeafFn&& leaf) {
    return traverse_bvh<AnyHit>(bvh, RayBoxData(ray), tmax, leaf);
}

}  // namespace fiiray
