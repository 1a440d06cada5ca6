// A triangle mesh with its own bottom-level BVH. Stored once however many instances use it.
#pragma once
#include <cstdint>
#include <string>
#include <vector>
#include "fiiray/bvh.h"
#include "fiiray/vec.h"

namespace fiiray {

// Four triangles in structure-of-arrays form, the unit the SIMD intersector tests at once.
struct alignas(16) TrianglePacket {
    float v0[3][4], v1[3][4], v2[3][4];
    uint32_t prim[4];  // triangle index in the mesh; lanes past the leaf's count repeat lane 0
};

class Mesh {
public:
    // indices: 3 per triangle. normals, uvs and colours (linear RGB in [0, 1]) are empty or one
    // per vertex. Degenerate triangles (zero area or repeated indices) are dropped;
    // dropped_triangles() tells.
    Mesh(std::vector<Vec3> positions, std::vector<uint32_t> indices, std::vector<Vec3> normals,
         std::vector<Vec2> uvs, int threads, std::vector<Vec3> colors = {});

    size_t triangle_count() const { return location_.size(); }
    size_t dropped_triangles() const { return dropped_; }
    bool has_normals() const { return !normals_.empty(); }
    bool has_uvs() const { return !uvs_.empty(); }
    bool has_colors() const { return !colors_.empty(); }
    const Bounds3& bounds() const { return bvh_.bounds; }
    const Bvh& bvh() const { return bvh_; }
    const std::vector<TrianglePacket>& packets() const { return packets_; }
    size_t memory_bytes() const;

    void triangle(uint32_t prim, Vec3& a, Vec3& b, Vec3& c) const {
        const TrianglePacket& p = packets_[location_[prim] >> 2];
        uint32_t lane = location_[prim] & 3u;
        a = {p.v0[0][lane], p.v0[1][lane], p.v0[2][lane]};
        b = {p.v1[0][lane], p.v1[1][lane], p.v1[2][lane]};
        c = {p.v2[0][lane], p.v2[1][lane], p.v2[2][lane]};
    }
    // Interpolated shading normal at barycentrics (b1, b2) of vertices 1 and 2.
    Vec3 shading_normal(uint32_t prim, float b1, float b2) const;
    // The uvs of a triangle's corners; without uvs, (0,0), (1,0), (0,1): uv is then (b1, b2).
    void triangle_uvs(uint32_t prim, Vec2& a, Vec2& b, Vec2& c) const;
    // Interpolated vertex colour at barycentrics (b1, b2); white without colours.
    Vec3 vertex_color(uint32_t prim, float b1, float b2) const;

private:
    // Vertex positions live only in the packets; indices are kept only to interpolate normals
    // and uvs. This keeps a mesh well under 100 bytes per triangle.
    std::vector<uint32_t> location_;  // per triangle: packet index * 4 + lane
    std::vector<uint32_t> indices_;   // 3 per triangle, when normals, uvs or colours exist
    std::vector<Vec3> normals_;
    std::vector<Vec2> uvs_;
    std::vector<Vec3> colors_;
    Bvh bvh_;  // leaf children index packets_
    std::vector<TrianglePacket> packets_;
    size_t dropped_ = 0;
};

}  // namespace fiiray
