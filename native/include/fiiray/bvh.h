// Wide bounding volume hierarchy: a binned-SAH binary build collapsed into 8-wide nodes whose
// child boxes are stored as AVX lanes. Leaves hold up to four primitives (one SSE packet).
#pragma once
#include <cstdint>
#include <span>
#include <vector>
#include "fiiray/vec.h"

namespace fiiray {

constexpr int kBvhWidth = 8;

struct alignas(32) BvhNode {
    // Child boxes, one SIMD lane per child; empty lanes have lo = +inf, hi = -inf.
    float lo[3][kBvhWidth];
    float hi[3][kBvhWidth];
    // Inner child: node index. Leaf child: kLeafBit | (first << 3) | count. Empty: kEmpty.
    alignas(32) uint32_t child[kBvhWidth];

    static constexpr uint32_t kLeafBit = 0x80000000u;
    static constexpr uint32_t kEmpty = 0xFFFFFFFFu;
    static constexpr uint32_t kMaxLeafSize = 4;
    static bool is_leaf(uint32_t c) { return (c & kLeafBit) != 0; }
    static uint32_t leaf_first(uint32_t c) { return (c & ~kLeafBit) >> 3; }
    static uint32_t leaf_count(uint32_t c) { return c & 7u; }
    static uint32_t make_leaf(uint32_t first, uint32_t count) { return kLeafBit | (first << 3) | count; }
};

struct Bvh {
    std::vector<BvhNode> nodes;      // nodes[0] is the root (if any primitive exists)
    std::vector<uint32_t> prim_order;  // leaves index ranges of this array
    Bounds3 bounds;
    // When the whole tree is a single leaf the root node holds it in lane 0.
    size_t memory_bytes() const { return nodes.size() * sizeof(BvhNode) + prim_order.size() * 4; }
};

// Builds over primitive bounds; `threads` = 0 uses every core.
Bvh build_bvh(std::span<const Bounds3> prim_bounds, int threads);

}  // namespace fiiray
