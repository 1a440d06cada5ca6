#include "fiiray/mesh.h"
#include <stdexcept>

namespace fiiray {

Mesh::Mesh(std::vector<Vec3> positions, std::vector<uint32_t> indices, std::vector<Vec3> normals,
           std::vector<Vec2> uvs, int threads, std::vector<Vec3> colors)
    : normals_(std::move(normals)), uvs_(std::move(uvs)), colors_(std::move(colors)) {
    if (indices.size() % 3 != 0) throw std::invalid_argument("index count is not a multiple of 3");
    if (!normals_.empty() && normals_.size() != positions.size())
        throw std::invalid_argument("normals must be given per vertex");
    if (!uvs_.empty() && uvs_.size() != positions.size())
        throw std::invalid_argument("uvs must be given per vertex");
    if (!colors_.empty() && colors_.size() != positions.size())
        throw std::invalid_argument("vertex colours must be given per vertex");
    for (const Vec3& c : colors_)
        if (!(c.x >= 0 && c.y >= 0 && c.z >= 0 && c.x <= 1 && c.y <= 1 && c.z <= 1))
            throw std::invalid_argument("a vertex colour lies outside [0, 1] (or is NaN); colours are reflectances");
    for (const Vec3& p : positions)
        if (!is_finite(p)) throw std::invalid_argument("vertex position is NaN or infinite");
    for (Vec3& n : normals_) {
        float len = length(n);
        // A zero or broken normal would poison shading; fall back to the geometric normal.
        n = (std::isfinite(len) && len > 0) ? n / len : Vec3(0.0f);
    }

    indices_.reserve(indices.size());
    for (size_t t = 0; t < indices.size(); t += 3) {
        uint32_t i0 = indices[t], i1 = indices[t + 1], i2 = indices[t + 2];
        if (i0 >= positions.size() || i1 >= positions.size() || i2 >= positions.size())
            throw std::out_of_range("triangle " + std::to_string(t / 3) + " indexes vertex " +
                                    std::to_string(std::max({i0, i1, i2})) + " but the mesh has " +
                                    std::to_string(positions.size()) + " vertices");
        Vec3 e1 = positions[i1] - positions[i0], e2 = positions[i2] - positions[i0];
        if (i0 == i1 || i1 == i2 || i0 == i2 || !(length_squared(cross(e1, e2)) > 0)) {
            ++dropped_;
            continue;
        }
        indices_.insert(indices_.end(), {i0, i1, i2});
    }

    size_t n = indices_.size() / 3;
    auto vertex = [&](uint32_t prim, int k) { return positions[indices_[3 * prim + k]]; };
    std::vector<Bounds3> bounds(n);
    for (uint32_t t = 0; t < n; ++t)
        for (int k = 0; k < 3; ++k) bounds[t].extend(vertex(t, k));
    bvh_ = build_bvh(bounds, threads);

    // One packet per leaf; the leaf code is rewritten to index the packet.
    packets_.reserve(n / 2 + 1);
    location_.resize(n);
    for (BvhNode& node : bvh_.nodes) {
        for (uint32_t& child : node.child) {
            if (child == BvhNode::kEmpty || !BvhNode::is_leaf(child)) continue;
            uint32_t first = BvhNode::leaf_first(child), count = BvhNode::leaf_count(child);
            TrianglePacket p;
            for (uint32_t lane = 0; lane < 4; ++lane) {
                uint32_t prim = bvh_.prim_order[first + std::min(lane, count - 1)];
                Vec3 a = vertex(prim, 0), b = vertex(prim, 1), c = vertex(prim, 2);
                for (int k = 0; k < 3; ++k) {
                    p.v0[k][lane] = a[k];
                    p.v1[k][lane] = b[k];
                    p.v2[k][lane] = c[k];
                }
                p.prim[lane] = prim;
                if (lane < count) location_[prim] = static_cast<uint32_t>(packets_.size() * 4 + lane);
            }
            child = BvhNode::make_leaf(static_cast<uint32_t>(packets_.size()), count);
            packets_.push_back(p);
        }
    }
    packets_.shrink_to_fit();
    bvh_.prim_order.clear();
    bvh_.prim_order.shrink_to_fit();
    if (normals_.empty() && uvs_.empty() && colors_.empty()) {
        indices_.clear();
        indices_.shrink_to_fit();
    }
}

size_t Mesh::memory_bytes() const {
    return location_.capacity() * 4 + indices_.capacity() * 4 +
           (normals_.capacity() + colors_.capacity()) * sizeof(Vec3) + uvs_.capacity() * sizeof(Vec2) +
           bvh_.memory_bytes() +
           packets_.capacity() * sizeof(TrianglePacket);
}

Vec3 Mesh::shading_normal(uint32_t prim, float b1, float b2) const {
    const uint32_t* i = &indices_[3 * prim];
    Vec3 n = normals_[i[0]] * (1 - b1 - b2) + normals_[i[1]] * b1 + normals_[i[2]] * b2;
    return n;
}

Vec3 Mesh::vertex_color(uint32_t prim, float b1, float b2) const {
    if (colors_.empty()) return Vec3(1.0f);
    const uint32_t* i = &indices_[3 * prim];
    return colors_[i[0]] * (1 - b1 - b2) + colors_[i[1]] * b1 + colors_[i[2]] * b2;
}

void Mesh::triangle_uvs(uint32_t prim, Vec2& a, Vec2& b, Vec2& c) const {
    if (uvs_.empty()) {
        a = {0, 0}, b = {1, 0}, c = {0, 1};
        return;
    }
    const uint32_t* i = &indices_[3 * prim];
    a = uvs_[i[0]], b = uvs_[i[1]], c = uvs_[i[2]];
}

}  // namespace fiiray
