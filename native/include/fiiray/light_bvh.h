// A bounding volume hierarchy over the lights that have bounds (Conty Estevez & Kulla 2018;
// pbrt-v4's BVHLightSampler): a light is chosen by descending from the root, picking each child
// in proportion to its estimated contribution at the shading point, so nearby, bright lights
// facing the point are chosen most. A leaf holds a few lights that splitting would not tell
// apart (the two triangles of a quad lamp), chosen among by power. Built once per scene,
// deterministically: the top levels build their two subtrees on two threads, into separate
// arrays spliced in order, so the tree is the same however many threads there are.
#pragma once
#include <cstdint>
#include <vector>
#include "fiiray/light_bounds.h"

namespace fiiray {

class LightBvh {
public:
    LightBvh() = default;
    // `bounds[i]` of light `lights[i]`; lights of zero power are left out.
    LightBvh(const std::vector<LightBounds>& bounds, const std::vector<int>& lights);

    bool empty() const { return nodes_.empty(); }
    // A light for (p, n) and its probability; light -1 when no light can contribute there.
    int sample(const Vec3& p, const Vec3& n, double u, float& pmf, double& u_rest) const;
    // The probability sample() gives `light` at (p, n); zero for lights not in the tree.
    float pmf(const Vec3& p, const Vec3& n, int light) const;
    size_t memory_bytes() const;

private:
    struct Node {
        LightBounds bounds;
        int32_t second_child = -1;  // interior: index of the second child (the first follows)
        int32_t first = 0, count = 0;  // leaf: its lights in leaf_lights_ (count > 0)
    };
    struct Trail {
        uint64_t bits = 0;  // the path from the root: bit i set = second child at depth i
        int32_t depth = -1;
        float share = 0;    // the light's share of its leaf's power
    };
    // A light as the build sees it, with what every level reads of it worked out once. Items
    // are partitioned in place, so each level reads its lights in memory order.
    struct BuildItem {
        LightBounds bounds;
        Vec3 centroid;
        float theta_o;  // the angle of bounds.cos_theta_o
        int light;
    };
    struct Build {
        std::vector<BuildItem> items;
    };
    // Nodes and leaf lights of a (sub)tree as it is built; indices are its own.
    struct Tree {
        std::vector<Node> nodes;
        std::vector<int> leaf_lights;
        std::vector<double> leaf_cdf;
    };
    // `known`: the bounds of the lights in [begin, end), when the caller has them. Returns the
    // subtree's root, an index into `out`.
    // `scratch`: the building thread's buffer for partitioning.
    int build(Build& b, Tree& out, std::vector<BuildItem>& scratch, int begin, int end, uint64_t bits, int depth,
              const LightBounds* known);
    int make_leaf(Build& b, Tree& out, int begin, int end, const LightBounds& bounds, uint64_t bits, int depth);
    // Appends `sub` to `out`, renumbering its indices; returns where its root `root` landed.
    static int splice(Tree& out, Tree&& sub, int root);
    // Probability of reaching node `child` from its parent, whose other child is `sibling`.
    static double branch_probability(const Node& child, const Node& sibling, const Vec3& p, const Vec3& n);

    std::vector<Node> nodes_;
    std::vector<int> leaf_lights_;
    std::vector<double> leaf_cdf_;  // per leaf light: power share summed within its leaf
    std::vector<Trail> trails_;     // by light index
};

}  // namespace fiiray
