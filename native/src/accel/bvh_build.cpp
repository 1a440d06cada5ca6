// Binned SAH build of a binary BVH (subtrees built in parallel), then collapsed to wide nodes.
#include <algorithm>
#include <atomic>
#include <future>
#include <thread>
#include "fiiray/bvh.h"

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

class BinaryBuilder {
public:
    BinaryBuilder(std::span<const Bounds3> prims, int threads)
        : prims_(prims), nodes_(2 * prims.size()), order_(prims.size()), centroids_(prims.size()),
          spare_threads_(threads - 1) {
        for (size_t i = 0; i < prims.size(); ++i) {
            order_[i] = static_cast<uint32_t>(i);
            centroids_[i] = prims[i].center();
        }
    }

    uint32_t build() { return build_range(0, static_cast<uint32_t>(prims_.size()), 0); }
    const std::vector<BinaryNode>& nodes() const { return nodes_; }
    std::vector<uint32_t>& order() { return order_; }

private:
    uint32_t allocate() { return next_node_.fetch_add(1, std::memory_order_relaxed); }

    uint32_t build_range(uint32_t first, uint32_t count, int depth) {
        uint32_t index = allocate();
        BinaryNode& node = nodes_[index];
        Bounds3 bounds, cbounds;
        for (uint32_t i = first; i < first + count; ++i) {
            bounds.extend(prims_[order_[i]]);
            cbounds.extend(centroids_[order_[i]]);
        }
        node.bounds = bounds;
        if (count <= 1) return make_leaf(index, first, count);

        int axis = -1;
        uint32_t mid = first;
        float best_cost = kInf;
        if (depth < kMaxSahDepth) find_split(first, count, bounds, cbounds, axis, mid, best_cost);
        float leaf_cost = kPacketCost * static_cast<float>((count + 3) / 4);
        if (count <= BvhNode::kMaxLeafSize && (axis < 0 || leaf_cost <= best_cost))
            return make_leaf(index, first, count);
        if (axis < 0 || mid == first || mid == first + count) median_split(first, count, cbounds, mid);

        uint32_t left_count = mid - first, right_count = count - left_count;
        uint32_t left, right;
        if (count > kParallelThreshold && spare_threads_.fetch_sub(1) > 0) {
            auto task = std::async(std::launch::async, [&] { return build_range(first, left_count, depth + 1); });
            right = build_range(mid, right_count, depth + 1);
            left = task.get();
            spare_threads_.fetch_add(1);
        } else {
            left = build_range(first, left_count, depth + 1);
            right = build_range(mid, right_count, depth + 1);
        }
        nodes_[index].left = left;
        nodes_[index].right = right;
        return index;
    }

    // Halves the range along the widest centroid axis (or arbitrarily when centroids coincide).
    void median_split(uint32_t first, uint32_t count, const Bounds3& cbounds, uint32_t& mid) {
        int axis = max_dimension(cbounds.diagonal());
        mid = first + count / 2;
        std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                         [&](uint32_t a, uint32_t b) { return centroids_[a][axis] < centroids_[b][axis]; });
    }

    uint32_t make_leaf(uint32_t index, uint32_t first, uint32_t count) {
        nodes_[index].first = first;
        nodes_[index].count = count;
        return index;
    }

    // Chooses the cheapest bin boundary over all axes and partitions the range there.
    void find_split(uint32_t first, uint32_t count, const Bounds3& bounds, const Bounds3& cbounds,
                    int& best_axis,
                    uint32_t& mid, float& best_cost) {
        Vec3 extent = cbounds.diagonal();
        int best_bin = -1;
        for (int axis = 0; axis < 3; ++axis) {
            if (!(extent[axis] > 0)) continue;
            Bounds3 bin_bounds[kBins];
            uint32_t bin_count[kBins] = {};
            float scale = kBins / extent[axis];
            for (uint32_t i = first; i < first + count; ++i) {
                int b = bin_of(centroids_[order_[i]][axis], cbounds.lo[axis], scale);
                bin_count[b]++;
                bin_bounds[b].extend(prims_[order_[i]]);
            }
            float right_area[kBins];
            uint32_t right_n[kBins];
            Bounds3 acc;
            uint32_t n = 0;
            for (int b = kBins - 1; b > 0; --b) {
                acc.extend(bin_bounds[b]);
                n += bin_count[b];
                right_area[b] = acc.surface_area();
                right_n[b] = n;
            }
            acc = Bounds3();
            n = 0;
            for (int b = 1; b < kBins; ++b) {
                acc.extend(bin_bounds[b - 1]);
                n += bin_count[b - 1];
                if (n == 0 || right_n[b] == 0) continue;
                float cost = acc.surface_area() * n + right_area[b] * right_n[b];
                if (cost < best_cost) {
                    best_cost = cost;
                    best_axis = axis;
                    best_bin = b;
                }
            }
        }
        if (best_axis < 0) return;
        best_cost = kTraversalCost + kPrimCost * best_cost / std::max(bounds.surface_area(), 1e-30f);
        float scale = kBins / extent[best_axis];
        float lo = cbounds.lo[best_axis];
        auto it = std::partition(order_.begin() + first, order_.begin() + first + count, [&](uint32_t p) {
            return bin_of(centroids_[p][best_axis], lo, scale) < best_bin;
        });
        mid = static_cast<uint32_t>(it - order_.begin());
    }

    static int bin_of(float c, float lo, float scale) {
        int b = static_cast<int>((c - lo) * scale);
        return std::clamp(b, 0, kBins - 1);
    }

    std::span<const Bounds3> prims_;
    std::vector<BinaryNode> nodes_;
    std::vector<uint32_t> order_;
    std::vector<Vec3> centroids_;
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
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    BinaryBuilder builder(prim_bounds, threads);
    uint32_t root = builder.build();
    bvh.bounds = builder.nodes()[root].bounds;
    bvh.nodes.reserve(prim_bounds.size() / 2 + 1);
    Collapser(builder.nodes(), bvh.nodes).collapse(root);
    bvh.nodes.shrink_to_fit();
    bvh.prim_order = std::move(builder.order());
    return bvh;
}

}  // namespace fiiray
