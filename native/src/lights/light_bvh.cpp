#include "fiiray/light_bvh.h"
#include <algorithm>
#include <thread>

namespace fiiray {
namespace {

constexpr int kBuckets = 12;
// Below this depth splits halve the lights instead of minimising the cost, so that no trail
// needs more than its 64 bits (a depth of 40 + log2 of 2^24 lights).
constexpr int kCostSplitDepth = 40;
// Leaves may hold this many lights when no split is estimated to separate them better.
constexpr int kMaxLeafLights = 8;
// Nodes of more lights than this try splits along one axis only.
constexpr int kAllAxesLights = 256;
// Nodes this shallow and this large build their second subtree on a thread of its own.
constexpr int kParallelDepth = 2;
constexpr int kParallelLights = 8192;

// The split cost of a group (pbrt-v4's surface area orientation heuristic, without the constant).
float group_cost(const LightBounds& b, float regularise) {
    Vec3 d = b.box.diagonal();
    float area = 2 * (d.x * d.y + d.y * d.z + d.z * d.x);
    return b.phi * orientation_measure(b) * area * regularise;
}

// The bounds of the lights in each of kBuckets slices of [lo, lo + extent) along `axis`. A
// bucket's cone is centred on its lights' power-weighted mean axis and just wide enough for
// every light's own cone: as valid as the union of cone pairs, and far cheaper to form.
void fill_buckets(const std::vector<LightBounds>& bounds, const std::vector<int>& order, int begin, int end,
                  int axis, float lo, float extent, LightBounds* buckets) {
    auto bucket_of = [&](const LightBounds& lb) {
        return std::min(kBuckets - 1, int(kBuckets * ((lb.box.center()[axis] - lo) / extent)));
    };
    Vec3 axis_sum[kBuckets];
    for (int i = begin; i < end; ++i) {
        const LightBounds& lb = bounds[size_t(order[size_t(i)])];
        LightBounds& bucket = buckets[bucket_of(lb)];
        axis_sum[bucket_of(lb)] += lb.w * lb.phi;
        if (bucket.phi == 0) {
            bucket = lb;
            continue;
        }
        bucket.box.extend(lb.box);
        bucket.phi += lb.phi;
        bucket.cos_theta_e = std::min(bucket.cos_theta_e, lb.cos_theta_e);
        bucket.two_sided = bucket.two_sided || lb.two_sided;
    }
    float theta[kBuckets] = {};
    for (int k = 0; k < kBuckets; ++k) {
        float len = length(axis_sum[k]);
        if (len > 1e-6f * buckets[k].phi) buckets[k].w = axis_sum[k] / len;
        else theta[k] = kPi;  // the normals cancel out: any direction
    }
    for (int i = begin; i < end; ++i) {
        const LightBounds& lb = bounds[size_t(order[size_t(i)])];
        int k = bucket_of(lb);
        if (theta[k] >= kPi) continue;
        float own = lb.cos_theta_o >= 1 ? 0.0f : approximate_acos(lb.cos_theta_o);
        theta[k] = std::max(theta[k], approximate_acos(dot(lb.w, buckets[k].w)) + own);
    }
    for (int k = 0; k < kBuckets; ++k) {
        if (buckets[k].phi == 0) continue;
        // Widened by the approximation's error, so the cone still holds every light's.
        float t = theta[k] + kAcosError;
        buckets[k].cos_theta_o = t >= kPi ? -1.0f : std::cos(t);
    }
}

}  // namespace

LightBvh::LightBvh(const std::vector<LightBounds>& bounds, const std::vector<int>& lights) {
    Build b;
    int max_light = -1;
    for (size_t i = 0; i < bounds.size(); ++i) {
        max_light = std::max(max_light, lights[i]);
        if (!(bounds[i].phi > 0)) continue;
        b.order.push_back(int(b.bounds.size()));
        b.bounds.push_back(bounds[i]);
        b.lights.push_back(lights[i]);
    }
    trails_.assign(size_t(max_light + 1), Trail{});
    if (b.bounds.empty()) return;
    Tree tree;
    tree.nodes.reserve(2 * b.bounds.size());
    build(b, tree, 0, int(b.order.size()), 0, 0, nullptr);
    nodes_ = std::move(tree.nodes);
    leaf_lights_ = std::move(tree.leaf_lights);
    leaf_cdf_ = std::move(tree.leaf_cdf);
}

int LightBvh::splice(Tree& out, Tree&& sub, int root) {
    const int node_offset = int(out.nodes.size()), light_offset = int(out.leaf_lights.size());
    for (Node& n : sub.nodes) {
        if (n.count == 0) n.second_child += node_offset;
        else n.first += light_offset;
        out.nodes.push_back(n);
    }
    out.leaf_lights.insert(out.leaf_lights.end(), sub.leaf_lights.begin(), sub.leaf_lights.end());
    out.leaf_cdf.insert(out.leaf_cdf.end(), sub.leaf_cdf.begin(), sub.leaf_cdf.end());
    return root + node_offset;
}

int LightBvh::make_leaf(Build& b, Tree& out, int begin, int end, const LightBounds& bounds, uint64_t bits,
                        int depth) {
    Node leaf;
    leaf.bounds = bounds;
    leaf.first = int(out.leaf_lights.size());
    leaf.count = end - begin;
    double total = 0;
    for (int i = begin; i < end; ++i) total += b.bounds[size_t(b.order[size_t(i)])].phi;
    double running = 0;
    for (int i = begin; i < end; ++i) {
        int k = b.order[size_t(i)];
        double phi = b.bounds[size_t(k)].phi;
        running += phi;
        out.leaf_lights.push_back(b.lights[size_t(k)]);
        out.leaf_cdf.push_back(i + 1 == end ? 1.0 : running / total);
        // Each light is in one leaf: threads building other subtrees write other entries.
        trails_[size_t(b.lights[size_t(k)])] = {bits, depth, float(phi / total)};
    }
    out.nodes.push_back(leaf);
    return int(out.nodes.size() - 1);
}

int LightBvh::build(Build& b, Tree& out, int begin, int end, uint64_t bits, int depth, const LightBounds* known) {
    // The bounds of the node's lights: known from the parent's split when it split by buckets.
    LightBounds node_bounds;
    Bounds3 centroids;
    for (int i = begin; i < end; ++i) {
        const LightBounds& lb = b.bounds[size_t(b.order[size_t(i)])];
        if (!known) node_bounds = union_bounds(node_bounds, lb);
        centroids.extend(lb.box.center());
    }
    if (known) node_bounds = *known;
    if (end - begin == 1) return make_leaf(b, out, begin, end, node_bounds, bits, depth);
    Vec3 diagonal = node_bounds.box.diagonal();
    float longest = max_component(diagonal);

    // The cheapest bucket boundary over the three axes, from sweeps over the buckets' bounds.
    float best_cost = kInf;
    int best_axis = -1, best_bucket = -1;
    LightBounds best_below, best_above;
    // Large nodes try only the axis along which their lights spread most (it is almost always
    // the best there, and filling the buckets is most of the build's time).
    const int widest = max_dimension(centroids.diagonal());
    for (int axis = 0; axis < 3 && depth < kCostSplitDepth; ++axis) {
        if (end - begin > kAllAxesLights && axis != widest) continue;
        float lo = centroids.lo[axis], extent = centroids.hi[axis] - lo;
        if (!(extent > 0)) continue;
        LightBounds buckets[kBuckets];
        fill_buckets(b.bounds, b.order, begin, end, axis, lo, extent, buckets);
        LightBounds below[kBuckets], above[kBuckets];
        below[0] = buckets[0];
        for (int k = 1; k < kBuckets; ++k) below[k] = union_bounds(below[k - 1], buckets[k]);
        above[kBuckets - 1] = buckets[kBuckets - 1];
        for (int k = kBuckets - 2; k >= 0; --k) above[k] = union_bounds(above[k + 1], buckets[k]);
        // Thin boxes split badly along their short axes: the regularisation pbrt uses.
        float regularise = diagonal[axis] > 0 ? longest / diagonal[axis] : 0.0f;
        for (int split = 0; split < kBuckets - 1; ++split) {
            if (below[split].phi == 0 || above[split + 1].phi == 0) continue;
            float cost = group_cost(below[split], regularise) + group_cost(above[split + 1], regularise);
            if (cost < best_cost) {
                best_cost = cost;
                best_axis = axis;
                best_bucket = split;
                best_below = below[split];
                best_above = above[split + 1];
            }
        }
    }
    // A few lights that no split separates better than keeping them together form a leaf.
    if (end - begin <= kMaxLeafLights && (best_axis < 0 || best_cost >= group_cost(node_bounds, 1.0f)))
        return make_leaf(b, out, begin, end, node_bounds, bits, depth);

    int mid;
    bool by_buckets = false;
    if (best_axis < 0) {
        // Every centroid in one place, or deep in the tree: halve, in the order lights came.
        mid = (begin + end) / 2;
    } else {
        float lo = centroids.lo[best_axis], extent = centroids.hi[best_axis] - lo;
        auto below = [&](int k) {
            float c = b.bounds[size_t(k)].box.center()[best_axis];
            return std::min(kBuckets - 1, int(kBuckets * ((c - lo) / extent))) <= best_bucket;
        };
        mid = int(std::stable_partition(b.order.begin() + begin, b.order.begin() + end, below) - b.order.begin());
        by_buckets = mid != begin && mid != end;
        if (!by_buckets) mid = (begin + end) / 2;
    }
    int index = int(out.nodes.size());
    out.nodes.push_back({});
    const LightBounds* below = by_buckets ? &best_below : nullptr;
    const LightBounds* above = by_buckets ? &best_above : nullptr;
    const uint64_t second_bits = bits | (uint64_t(1) << depth);
    int second;
    if (depth < kParallelDepth && end - begin >= kParallelLights && std::thread::hardware_concurrency() > 1) {
        // The two halves of `order` are disjoint, so the subtrees build side by side.
        Tree second_tree;
        int second_root = 0;
        std::thread worker([&] { second_root = build(b, second_tree, mid, end, second_bits, depth + 1, above); });
        build(b, out, begin, mid, bits, depth + 1, below);
        worker.join();
        second = splice(out, std::move(second_tree), second_root);
    } else {
        build(b, out, begin, mid, bits, depth + 1, below);
        second = build(b, out, mid, end, second_bits, depth + 1, above);
    }
    out.nodes[size_t(index)].bounds = node_bounds;
    out.nodes[size_t(index)].second_child = second;
    return index;
}

double LightBvh::branch_probability(const Node& child, const Node& sibling, const Vec3& p, const Vec3& n) {
    double a = child.bounds.importance(p, n), b = sibling.bounds.importance(p, n);
    return a + b > 0 ? a / (a + b) : 0.0;
}

int LightBvh::sample(const Vec3& p, const Vec3& n, double u, float& pmf, double& u_rest) const {
    pmf = 0;
    if (nodes_.empty()) return -1;
    double prob = 1;
    int node = 0;
    while (nodes_[size_t(node)].count == 0) {
        const Node& nd = nodes_[size_t(node)];
        double a = nodes_[size_t(node + 1)].bounds.importance(p, n);
        double b = nodes_[size_t(nd.second_child)].bounds.importance(p, n);
        if (!(a + b > 0)) return -1;
        double pa = a / (a + b);
        if (u < pa) {
            u = std::min(u / pa, std::nextafter(1.0, 0.0));
            prob *= pa;
            node = node + 1;
        } else {
            u = std::min((u - pa) / (1 - pa), std::nextafter(1.0, 0.0));
            prob *= 1 - pa;
            node = nd.second_child;
        }
    }
    // Within the leaf, by power.
    const Node& leaf = nodes_[size_t(node)];
    auto first = leaf_cdf_.begin() + leaf.first, last = first + leaf.count;
    auto it = std::min(std::upper_bound(first, last, u), last - 1);
    double lo = it == first ? 0.0 : *(it - 1);
    double share = *it - lo;
    u_rest = std::clamp((u - lo) / share, 0.0, std::nextafter(1.0, 0.0));
    pmf = float(prob * share);
    return leaf_lights_[size_t(leaf.first + (it - first))];
}

float LightBvh::pmf(const Vec3& p, const Vec3& n, int light) const {
    if (light < 0 || size_t(light) >= trails_.size() || trails_[size_t(light)].depth < 0) return 0;
    const Trail& trail = trails_[size_t(light)];
    double prob = 1;
    int node = 0;
    for (int depth = 0; depth < trail.depth; ++depth) {
        const Node& nd = nodes_[size_t(node)];
        bool second = (trail.bits >> depth) & 1;
        int next = second ? nd.second_child : node + 1, other = second ? node + 1 : nd.second_child;
        prob *= branch_probability(nodes_[size_t(next)], nodes_[size_t(other)], p, n);
        if (!(prob > 0)) return 0;
        node = next;
    }
    return float(prob * trail.share);
}

size_t LightBvh::memory_bytes() const {
    return nodes_.size() * sizeof(Node) + leaf_lights_.size() * (sizeof(int) + sizeof(double)) +
           trails_.size() * sizeof(Trail);
}

}  // namespace fiiray
