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

float box_area(const Bounds3& box) {
    Vec3 d = box.diagonal();
    return 2 * (d.x * d.y + d.y * d.z + d.z * d.x);
}

// The split cost of a group (pbrt-v4's surface area orientation heuristic, without the constant).
float group_cost(const LightBounds& b, float regularise) {
    return b.phi * orientation_measure(b) * box_area(b.box) * regularise;
}

// The bounds of a group of lights as the split search forms them: the cone as angles, turned
// into cosines only for the groups a split keeps.
struct Group {
    Bounds3 box;
    float phi = 0;
    DirectionCone cone;
    float cos_theta_e = 1, theta_e = 0;
    bool two_sided = false;

    float cost(float regularise) const {
        return phi * orientation_measure(cone.theta, theta_e) * box_area(box) * regularise;
    }
    LightBounds bounds() const {
        return {box, phi, cone.w, cone.theta >= kPi ? -1.0f : std::cos(cone.theta), cos_theta_e, two_sided};
    }
};

Group unite(const Group& a, const Group& b) {
    if (a.phi == 0) return b;
    if (b.phi == 0) return a;
    Group u = a;
    u.box.extend(b.box);
    u.phi += b.phi;
    u.cone = union_cones(a.cone, b.cone);
    u.cos_theta_e = std::min(a.cos_theta_e, b.cos_theta_e);
    u.theta_e = std::max(a.theta_e, b.theta_e);
    u.two_sided = a.two_sided || b.two_sided;
    return u;
}

// The bounds of the lights in each of kBuckets slices of [lo, lo + extent) along `axis`. A
// bucket's cone is centred on its lights' power-weighted mean axis and just wide enough for
// every light's own cone: as valid as the union of cone pairs, and far cheaper to form.
template <class Item>
void fill_buckets(const Item* items, int count, int axis, float lo, float extent, Group* buckets) {
    auto bucket_of = [&](const Item& item) {
        return std::min(kBuckets - 1, int(kBuckets * ((item.centroid[axis] - lo) / extent)));
    };
    Vec3 axis_sum[kBuckets];
    for (int i = 0; i < count; ++i) {
        const LightBounds& lb = items[i].bounds;
        const int k = bucket_of(items[i]);
        Group& bucket = buckets[k];
        axis_sum[k] += lb.w * lb.phi;
        if (bucket.phi == 0) bucket.box = lb.box;
        else bucket.box.extend(lb.box);
        bucket.phi += lb.phi;
        bucket.cos_theta_e = std::min(bucket.cos_theta_e, lb.cos_theta_e);
        bucket.two_sided = bucket.two_sided || lb.two_sided;
    }
    float theta[kBuckets] = {};
    for (int k = 0; k < kBuckets; ++k) {
        float len = length(axis_sum[k]);
        if (len > 1e-6f * buckets[k].phi) buckets[k].cone.w = axis_sum[k] / len;
        else theta[k] = kPi;  // the normals cancel out: any direction
    }
    for (int i = 0; i < count; ++i) {
        const int k = bucket_of(items[i]);
        if (theta[k] >= kPi) continue;
        theta[k] = std::max(theta[k], approximate_acos(dot(items[i].bounds.w, buckets[k].cone.w)) + items[i].theta_o);
    }
    for (int k = 0; k < kBuckets; ++k) {
        // Widened by the approximation's error, so the cone still holds every light's.
        buckets[k].cone.theta = std::min(theta[k] + kAcosError, kPi);
        buckets[k].theta_e = approximate_acos(buckets[k].cos_theta_e);
    }
}

// std::stable_partition of items[begin, end), through one scratch buffer per building thread
// rather than one allocated per node. Returns the first item that is not `below`.
template <class Item, class Pred>
int stable_partition(std::vector<Item>& items, int begin, int end, const Pred& below, std::vector<Item>& rest) {
    rest.clear();
    int mid = begin;
    for (int i = begin; i < end; ++i) {
        if (below(items[size_t(i)])) items[size_t(mid++)] = items[size_t(i)];
        else rest.push_back(items[size_t(i)]);
    }
    std::copy(rest.begin(), rest.end(), items.begin() + mid);
    return mid;
}

}  // namespace

LightBvh::LightBvh(const std::vector<LightBounds>& bounds, const std::vector<int>& lights) {
    Build b;
    int max_light = -1;
    for (size_t i = 0; i < bounds.size(); ++i) {
        max_light = std::max(max_light, lights[i]);
        const LightBounds& lb = bounds[i];
        if (!(lb.phi > 0)) continue;
        b.items.push_back({lb, lb.box.center(), lb.cos_theta_o >= 1 ? 0.0f : approximate_acos(lb.cos_theta_o), lights[i]});
    }
    trails_.assign(size_t(max_light + 1), Trail{});
    if (b.items.empty()) return;
    Tree tree;
    tree.nodes.reserve(2 * b.items.size());
    std::vector<BuildItem> scratch;
    build(b, tree, scratch, 0, int(b.items.size()), 0, 0, nullptr);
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
    for (int i = begin; i < end; ++i) total += b.items[size_t(i)].bounds.phi;
    double running = 0;
    for (int i = begin; i < end; ++i) {
        const BuildItem& item = b.items[size_t(i)];
        double phi = item.bounds.phi;
        running += phi;
        out.leaf_lights.push_back(item.light);
        out.leaf_cdf.push_back(i + 1 == end ? 1.0 : running / total);
        // Each light is in one leaf: threads building other subtrees write other entries.
        trails_[size_t(item.light)] = {bits, depth, float(phi / total)};
    }
    out.nodes.push_back(leaf);
    return int(out.nodes.size() - 1);
}

int LightBvh::build(Build& b, Tree& out, std::vector<BuildItem>& scratch, int begin, int end, uint64_t bits,
                    int depth, const LightBounds* known) {
    // The bounds of the node's lights: known from the parent's split when it split by buckets.
    LightBounds node_bounds;
    Bounds3 centroids;
    for (int i = begin; i < end; ++i) {
        const BuildItem& item = b.items[size_t(i)];
        if (!known) node_bounds = union_bounds(node_bounds, item.bounds);
        centroids.extend(item.centroid);
    }
    if (known) node_bounds = *known;
    if (end - begin == 1) return make_leaf(b, out, begin, end, node_bounds, bits, depth);
    Vec3 diagonal = node_bounds.box.diagonal();
    float longest = max_component(diagonal);

    // The cheapest bucket boundary over the three axes, from sweeps over the buckets' bounds.
    float best_cost = kInf;
    int best_axis = -1, best_bucket = -1;
    Group best_below, best_above;
    // Large nodes try only the axis along which their lights spread most (it is almost always
    // the best there, and filling the buckets is most of the build's time).
    const int widest = max_dimension(centroids.diagonal());
    for (int axis = 0; axis < 3 && depth < kCostSplitDepth; ++axis) {
        if (end - begin > kAllAxesLights && axis != widest) continue;
        float lo = centroids.lo[axis], extent = centroids.hi[axis] - lo;
        if (!(extent > 0)) continue;
        Group buckets[kBuckets];
        fill_buckets(b.items.data() + begin, end - begin, axis, lo, extent, buckets);
        Group below[kBuckets], above[kBuckets];
        below[0] = buckets[0];
        for (int k = 1; k < kBuckets; ++k) below[k] = unite(below[k - 1], buckets[k]);
        above[kBuckets - 1] = buckets[kBuckets - 1];
        for (int k = kBuckets - 2; k >= 0; --k) above[k] = unite(above[k + 1], buckets[k]);
        // Thin boxes split badly along their short axes: the regularisation pbrt uses.
        float regularise = diagonal[axis] > 0 ? longest / diagonal[axis] : 0.0f;
        for (int split = 0; split < kBuckets - 1; ++split) {
            // After an empty bucket a split separates the same lights as the one before it.
            if (split > 0 && buckets[split].phi == 0) continue;
            if (below[split].phi == 0 || above[split + 1].phi == 0) continue;
            float cost = below[split].cost(regularise) + above[split + 1].cost(regularise);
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
        auto below = [&](const BuildItem& item) {
            float c = item.centroid[best_axis];
            return std::min(kBuckets - 1, int(kBuckets * ((c - lo) / extent))) <= best_bucket;
        };
        mid = stable_partition(b.items, begin, end, below, scratch);
        by_buckets = mid != begin && mid != end;
        if (!by_buckets) mid = (begin + end) / 2;
    }
    int index = int(out.nodes.size());
    out.nodes.push_back({});
    const LightBounds below_bounds = best_below.bounds(), above_bounds = best_above.bounds();
    const LightBounds* below = by_buckets ? &below_bounds : nullptr;
    const LightBounds* above = by_buckets ? &above_bounds : nullptr;
    const uint64_t second_bits = bits | (uint64_t(1) << depth);
    int second;
    if (depth < kParallelDepth && end - begin >= kParallelLights && std::thread::hardware_concurrency() > 1) {
        // The two halves of `items` are disjoint, so the subtrees build side by side.
        Tree second_tree;
        int second_root = 0;
        std::thread worker([&] {
            std::vector<BuildItem> own_scratch;
            second_root = build(b, second_tree, own_scratch, mid, end, second_bits, depth + 1, above);
        });
        build(b, out, scratch, begin, mid, bits, depth + 1, below);
        worker.join();
        second = splice(out, std::move(second_tree), second_root);
    } else {
        build(b, out, scratch, begin, mid, bits, depth + 1, below);
        second = build(b, out, scratch, mid, end, second_bits, depth + 1, above);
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
