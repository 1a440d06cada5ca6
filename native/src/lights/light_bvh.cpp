#include "fiiray/light_bvh.h"
#include <algorithm>

namespace fiiray {
namespace {

constexpr int kBuckets = 12;
// Below this depth splits halve the lights instead of minimising the cost, so that no trail
// needs more than its 64 bits (a depth of 40 + log2 of 2^24 lights).
constexpr int kCostSplitDepth = 40;

// The split cost of a group (pbrt-v4's surface area orientation heuristic, without the constant).
float group_cost(const LightBounds& b, const Vec3& diagonal_of_parent, int axis) {
    Vec3 d = b.box.diagonal();
    float area = 2 * (d.x * d.y + d.y * d.z + d.z * d.x);
    float longest = max_component(diagonal_of_parent);
    // Thin boxes split badly along their short axes: the regularisation pbrt uses.
    float regularise = diagonal_of_parent[axis] > 0 ? longest / diagonal_of_parent[axis] : 0.0f;
    return b.phi * orientation_measure(b) * area * regularise;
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
    nodes_.reserve(2 * b.bounds.size());
    build(b, 0, int(b.order.size()), 0, 0);
}

int LightBvh::build(Build& b, int begin, int end, uint64_t bits, int depth) {
    int index = int(nodes_.size());
    nodes_.push_back({});
    if (end - begin == 1) {
        int k = b.order[size_t(begin)];
        nodes_[size_t(index)].bounds = b.bounds[size_t(k)];
        nodes_[size_t(index)].light = b.lights[size_t(k)];
        trails_[size_t(b.lights[size_t(k)])] = {bits, depth};
        return index;
    }
    LightBounds node_bounds;
    Bounds3 centroids;
    for (int i = begin; i < end; ++i) {
        const LightBounds& lb = b.bounds[size_t(b.order[size_t(i)])];
        node_bounds = union_bounds(node_bounds, lb);
        centroids.extend(lb.box.center());
    }
    Vec3 diagonal = node_bounds.box.diagonal();

    // The cheapest bucket boundary over the three axes.
    float best_cost = kInf;
    int best_axis = -1, best_bucket = -1;
    for (int axis = 0; axis < 3 && depth < kCostSplitDepth; ++axis) {
        float lo = centroids.lo[axis], extent = centroids.hi[axis] - lo;
        if (!(extent > 0)) continue;
        LightBounds buckets[kBuckets];
        for (int i = begin; i < end; ++i) {
            const LightBounds& lb = b.bounds[size_t(b.order[size_t(i)])];
            int k = std::min(kBuckets - 1, int(kBuckets * ((lb.box.center()[axis] - lo) / extent)));
            buckets[k] = union_bounds(buckets[k], lb);
        }
        for (int split = 0; split < kBuckets - 1; ++split) {
            LightBounds below, above;
            for (int k = 0; k <= split; ++k) below = union_bounds(below, buckets[k]);
            for (int k = split + 1; k < kBuckets; ++k) above = union_bounds(above, buckets[k]);
            if (below.phi == 0 || above.phi == 0) continue;
            float cost = group_cost(below, diagonal, axis) + group_cost(above, diagonal, axis);
            if (cost < best_cost) {
                best_cost = cost;
                best_axis = axis;
                best_bucket = split;
            }
        }
    }

    int mid;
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
        if (mid == begin || mid == end) mid = (begin + end) / 2;
    }
    build(b, begin, mid, bits, depth + 1);
    int second = build(b, mid, end, bits | (uint64_t(1) << depth), depth + 1);
    nodes_[size_t(index)].bounds = node_bounds;
    nodes_[size_t(index)].second_child = second;
    return index;
}

int LightBvh::sample(const Vec3& p, const Vec3& n, double u, float& pmf, double& u_rest) const {
    pmf = 0;
    if (nodes_.empty()) return -1;
    double prob = 1;
    int node = 0;
    for (;;) {
        const Node& nd = nodes_[size_t(node)];
        if (nd.light >= 0) {
            // A single light at the root is chosen whatever its importance, as a power sampler would.
            if (node != 0 && !(nd.bounds.importance(p, n) > 0)) return -1;
            pmf = float(prob);
            u_rest = u;
            return nd.light;
        }
        float a = nodes_[size_t(node + 1)].bounds.importance(p, n);
        float b = nodes_[size_t(nd.second_child)].bounds.importance(p, n);
        if (!(a + b > 0)) return -1;
        double pa = double(a) / (double(a) + double(b));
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
}

float LightBvh::pmf(const Vec3& p, const Vec3& n, int light) const {
    if (light < 0 || size_t(light) >= trails_.size() || trails_[size_t(light)].depth < 0) return 0;
    const Trail& trail = trails_[size_t(light)];
    double prob = 1;
    int node = 0;
    for (int depth = 0; depth < trail.depth; ++depth) {
        const Node& nd = nodes_[size_t(node)];
        float a = nodes_[size_t(node + 1)].bounds.importance(p, n);
        float b = nodes_[size_t(nd.second_child)].bounds.importance(p, n);
        if (!(a + b > 0)) return 0;
        bool second = (trail.bits >> depth) & 1;
        prob *= double(second ? b : a) / (double(a) + double(b));
        node = second ? nd.second_child : node + 1;
    }
    if (node != 0 && !(nodes_[size_t(node)].bounds.importance(p, n) > 0)) return 0;
    return float(prob);
}

}  // namespace fiiray
