// Binned SAH build of a binary BVH (subtrees built in parallel), then collapsed to wide nodes.
#include <algorithm>
#include <atomic>
#include <future>
#include <stdexcept>
#include <thread>
#include <immintrin.h>
#include "fiiray/bvh.h"
#include "fiiray/threads.h"

namespace fiiray {
namespace {

constexpr int kBins = 32;
constexpr uint32_t kParallelThreshold = 32 * 1024;
// Beyond this depth splits are median splits, so the tree depth (and traversal stack) stays bounded.
constexpr int kMaxSahDepth = 48;
// Costs relative to one node visit. A leaf is one SIMD packet of up to four primitives, so its
// cost does not grow with its count; this keeps packets full (less memory, fewer visits).
constexpr float kTraversalCost = 1.0f;
constexpr float kPacketCost = 1.0f;
constexpr float kPrimCost = kPacketCost / BvhNode::kMaxLeafSize;

struct BinaryNode {
    Bounds3 bounds;
    uint32_t left = 0, right = 0;  // children when count == 0
    uint32_t first = 0, count = 0;
};

// A primitive's box and index, kept contiguous and partitioned in place so every pass over a
// node's range streams through memory instead of chasing indices.
struct PrimRef {
    Vec3 lo;
    uint32_t id;
    Vec3 hi;
    float center(int axis) const { return 0.5f * (lo[axis] + hi[axis]); }
};

class BinaryBuilder {
public:
    BinaryBuilder(std::span<const Bounds3> prims, int threads)
        : nodes_(2 * prims.size()), refs_(prims.size()), spare_threads_(threads - 1) {
        for (size_t i = 0; i < prims.size(); ++i) refs_[i] = {prims[i].lo, static_cast<uint32_t>(i), prims[i].hi};
    }

    uint32_t build() {
        Range all{0, static_cast<uint32_t>(refs_.size()), {}, {}};
        measure(all);
        return build_range(all, 0);
    }
    const std::vector<BinaryNode>& nodes() const { return nodes_; }
    std::vector<uint32_t> order() const {
        std::vector<uint32_t> order(refs_.size());
        for (size_t i = 0; i < refs_.size(); ++i) order[i] = refs_[i].id;
        return order;
    }

private:
    uint32_t allocate() { return next_node_.fetch_add(1, std::memory_order_relaxed); }

    bool claim_thread() {
        if (spare_threads_.fetch_sub(1) > 0) return true;
        spare_threads_.fetch_add(1);
        return false;
    }

    // A run of refs_ with its primitives' bounds and their centroids' bounds.
    struct Range {
        uint32_t first, count;
        Bounds3 bounds, cbounds;
    };

    void measure(Range& r) const {
        r.bounds = r.cbounds = Bounds3();
        for (uint32_t i = r.first; i < r.first + r.count; ++i) {
            r.bounds.lo = vmin(r.bounds.lo, refs_[i].lo);
            r.bounds.hi = vmax(r.bounds.hi, refs_[i].hi);
            r.cbounds.extend((refs_[i].lo + refs_[i].hi) * 0.5f);
        }
    }

    uint32_t build_range(const Range& range, int depth) {
        uint32_t index = allocate();
        const uint32_t first = range.first, count = range.count;
        nodes_[index].bounds = range.bounds;
        if (count <= 1) return make_leaf(index, first, count);

        Split split;
        if (depth < kMaxSahDepth) split = find_split(first, count, range.bounds, range.cbounds);
        float leaf_cost = kPacketCost * static_cast<float>((count + 3) / 4);
        if (count <= BvhNode::kMaxLeafSize && (split.axis < 0 || leaf_cost <= split.cost))
            return make_leaf(index, first, count);
        Range lower, upper;
        if (split.axis < 0 || !partition(range, split, lower, upper)) {
            uint32_t mid = median_split(first, count, range.cbounds);  // coincident centroids
            lower = {first, mid - first, {}, {}};
            upper = {mid, first + count - mid, {}, {}};
            measure(lower);
            measure(upper);
        }

        uint32_t left, right;
        if (count > kParallelThreshold && claim_thread()) {
            auto task = std::async(std::launch::async, [&] { return build_range(lower, depth + 1); });
            right = build_range(upper, depth + 1);
            left = task.get();
            spare_threads_.fetch_add(1);
        } else {
            left = build_range(lower, depth + 1);
            right = build_range(upper, depth + 1);
        }
        nodes_[index].left = left;
        nodes_[index].right = right;
        return index;
    }

    // Halves the range along the widest centroid axis (or arbitrarily when centroids coincide).
    uint32_t median_split(uint32_t first, uint32_t count, const Bounds3& cbounds) {
        int axis = max_dimension(cbounds.diagonal());
        uint32_t mid = first + count / 2;
        std::nth_element(refs_.begin() + first, refs_.begin() + mid, refs_.begin() + first + count,
                         [&](const PrimRef& a, const PrimRef& b) { return a.center(axis) < b.center(axis); });
        return mid;
    }

    uint32_t make_leaf(uint32_t index, uint32_t first, uint32_t count) {
        nodes_[index].first = first;
        nodes_[index].count = count;
        return index;
    }

    struct Split {
        int axis = -1;
        int bin = 0;
        float cost = kInf;
    };

    // Bins every primitive on all three axes in one pass and picks the cheapest bin boundary.
    Split find_split(uint32_t first, uint32_t count, const Bounds3& bounds, const Bounds3& cbounds) {
        Vec3 extent = cbounds.diagonal();
        Vec3 scale;
        for (int a = 0; a < 3; ++a) scale[a] = extent[a] > 0 ? kBins / extent[a] : 0.0f;
        // The hot loop of the build: boxes as SSE registers, all three axes binned at once.
        __m128 bin_lo[3][kBins], bin_hi[3][kBins];
        for (auto& axis : bin_lo)
            for (__m128& v : axis) v = _mm_set1_ps(kInf);
        for (auto& axis : bin_hi)
            for (__m128& v : axis) v = _mm_set1_ps(-kInf);
        uint32_t bin_count[3][kBins] = {};
        const __m128 c_lo = _mm_setr_ps(cbounds.lo.x, cbounds.lo.y, cbounds.lo.z, 0);
        const __m128 c_scale = _mm_setr_ps(scale.x, scale.y, scale.z, 0);
        const __m128i max_bin = _mm_set1_epi32(kBins - 1);
        for (uint32_t i = first; i < first + count; ++i) {
            const PrimRef& r = refs_[i];
            __m128 lo = _mm_loadu_ps(&r.lo.x), hi = _mm_setr_ps(r.hi.x, r.hi.y, r.hi.z, 0);
            __m128 center = _mm_mul_ps(_mm_add_ps(lo, hi), _mm_set1_ps(0.5f));
            __m128i bins = _mm_cvttps_epi32(_mm_mul_ps(_mm_sub_ps(center, c_lo), c_scale));
            bins = _mm_min_epi32(_mm_max_epi32(bins, _mm_setzero_si128()), max_bin);
            alignas(16) int b[4];
            _mm_store_si128(reinterpret_cast<__m128i*>(b), bins);
            for (int a = 0; a < 3; ++a) {
                bin_count[a][b[a]]++;
                bin_lo[a][b[a]] = _mm_min_ps(bin_lo[a][b[a]], lo);
                bin_hi[a][b[a]] = _mm_max_ps(bin_hi[a][b[a]], hi);
            }
        }
        Bounds3 bin_bounds[3][kBins];
        for (int a = 0; a < 3; ++a) {
            for (int k = 0; k < kBins; ++k) {
                alignas(16) float l[4], h[4];
                _mm_store_ps(l, bin_lo[a][k]);
                _mm_store_ps(h, bin_hi[a][k]);
                bin_bounds[a][k] = {{l[0], l[1], l[2]}, {h[0], h[1], h[2]}};
            }
        }
        Split best;
        for (int a = 0; a < 3; ++a) {
            if (!(extent[a] > 0)) continue;
            float right_area[kBins];
            uint32_t right_n[kBins];
            Bounds3 acc;
            uint32_t n = 0;
            for (int b = kBins - 1; b > 0; --b) {
                acc.extend(bin_bounds[a][b]);
                n += bin_count[a][b];
                right_area[b] = acc.surface_area();
                right_n[b] = n;
            }
            acc = Bounds3();
            n = 0;
            for (int b = 1; b < kBins; ++b) {
                acc.extend(bin_bounds[a][b - 1]);
                n += bin_count[a][b - 1];
                if (n == 0 || right_n[b] == 0) continue;
                float cost = acc.surface_area() * n + right_area[b] * right_n[b];
                if (cost < best.cost) best = {a, b, cost};
            }
        }
        if (best.axis >= 0) best.cost = kTraversalCost + kPrimCost * best.cost / std::max(bounds.surface_area(), 1e-30f);
        return best;
    }

    // Partitions at the split, measuring both sides as it goes (saves a pass per level).
    // Returns false when one side would be empty.
    bool partition(const Range& range, const Split& split, Range& lower, Range& upper) {
        int a = split.axis;
        float lo = range.cbounds.lo[a], scale = kBins / range.cbounds.diagonal()[a];
        auto below = [&](const PrimRef& r) { return bin_of(r.center(a), lo, scale) < split.bin; };
        auto add = [](Range& side, const PrimRef& r) {
            side.bounds.lo = vmin(side.bounds.lo, r.lo);
            side.bounds.hi = vmax(side.bounds.hi, r.hi);
            side.cbounds.extend((r.lo + r.hi) * 0.5f);
        };
        lower = {range.first, 0, {}, {}};
        upper = {0, 0, {}, {}};
        uint32_t i = range.first, j = range.first + range.count;
        while (true) {
            while (i < j && below(refs_[i])) add(lower, refs_[i++]);
            while (i < j && !below(refs_[j - 1])) add(upper, refs_[--j]);
            if (i >= j) break;
            std::swap(refs_[i], refs_[j - 1]);
        }
        lower.count = i - range.first;
        upper.first = i;
        upper.count = range.first + range.count - i;
        return lower.count > 0 && upper.count > 0;
    }

    static int bin_of(float c, float lo, float scale) {
        int b = static_cast<int>((c - lo) * scale);
        return std::clamp(b, 0, kBins - 1);
    }

    std::vector<BinaryNode> nodes_;
    std::vector<PrimRef> refs_;
    std::atomic<uint32_t> next_node_{0};
    std::atomic<int> spare_threads_;
};

class Collapser {
public:
    Collapser(const std::vector<BinaryNode>& bin, std::vector<BvhNode>& out) : bin_(bin), out_(out) {}

    uint32_t collapse(uint32_t b) {
        uint32_t index = static_cast<uint32_t>(out_.size());
        out_.emplace_back();
        uint32_t kids[kBvhWidth];
        int n = gather(b, kids);
        BvhNode node;
        for (int lane = 0; lane < kBvhWidth; ++lane) {
            for (int a = 0; a < 3; ++a) {
                node.lo[a][lane] = kInf;
                node.hi[a][lane] = -kInf;
            }
            node.child[lane] = BvhNode::kEmpty;
        }
        for (int lane = 0; lane < n; ++lane) {
            const BinaryNode& k = bin_[kids[lane]];
            for (int a = 0; a < 3; ++a) {
                node.lo[a][lane] = k.bounds.lo[a];
                node.hi[a][lane] = k.bounds.hi[a];
            }
            node.child[lane] = k.count > 0 ? BvhNode::make_leaf(k.first, k.count) : collapse(kids[lane]);
        }
        out_[index] = node;
        return index;
    }

private:
    // Opens the largest inner descendants until the node's lanes are full.
    int gather(uint32_t b, uint32_t kids[kBvhWidth]) {
        int n = 0;
        if (bin_[b].count > 0) {
            kids[n++] = b;
            return n;
        }
        kids[n++] = bin_[b].left;
        kids[n++] = bin_[b].right;
        while (n < kBvhWidth) {
            int best = -1;
            float best_area = -1;
            for (int i = 0; i < n; ++i) {
                const BinaryNode& k = bin_[kids[i]];
                if (k.count == 0 && k.bounds.surface_area() > best_area) {
                    best_area = k.bounds.surface_area();
                    best = i;
                }
            }
            if (best < 0) break;
            uint32_t opened = kids[best];
            kids[best] = bin_[opened].left;
            kids[n++] = bin_[opened].right;
        }
        return n;
    }

    const std::vector<BinaryNode>& bin_;
    std::vector<BvhNode>& out_;
};

}  // namespace

Bvh build_bvh(std::span<const Bounds3> prim_bounds, int threads) {
    Bvh bvh;
    if (prim_bounds.empty()) return bvh;
    // Leaf codes hold the first primitive in 28 bits, and the traversal stack assumes this depth.
    if (prim_bounds.size() >= (size_t(1) << 28))
        throw std::length_error("a BVH holds fewer than 2^28 primitives; split the mesh");
    threads = resolve_threads(threads);
    BinaryBuilder builder(prim_bounds, threads);
    uint32_t root = builder.build();
    bvh.bounds = builder.nodes()[root].bounds;
    bvh.nodes.reserve(prim_bounds.size() / 2 + 1);
    Collapser(builder.nodes(), bvh.nodes).collapse(root);
    bvh.nodes.shrink_to_fit();
    bvh.prim_order = builder.order();
    return bvh;
}

}  // namespace fiiray
