// The renderable scene: meshes, instances (two-level BVH), materials, lights, camera, environment.
// Immutable once built and safe to share between threads.
#pragma once
#include <memory>
#include <vector>
#include "fiiray/camera.h"
#include "fiiray/light.h"
#include "fiiray/material.h"
#include "fiiray/mesh.h"

namespace fiiray {

struct Instance {
    uint32_t mesh;
    uint32_t material;
    Transform transform;
    bool identity = true;  // skips the ray transform entirely
    int light = -1;        // index into the scene's area lights when the material emits
};

// A closest hit, before shading data is computed.
struct Hit {
    float t = kInf;
    float b1 = 0, b2 = 0;
    uint32_t prim = 0;
    uint32_t instance = 0;
};

// Everything an integrator needs at a surface point, in world space.
struct SurfaceInteraction {
    Vec3 p;
    Vec3 p_error;  // absolute error bound of p, for offsetting spawned rays
    Vec3 ng;     // geometric normal (unit; winding order gives the front side)
    Frame shading;  // shading frame around the (interpolated) shading normal, on ng's side
    Vec2 uv;
    const Material* material = nullptr;
    int light = -1;
};

struct SceneFeatures {
    bool area_lights = false, instancing = false, transforms = false, vertex_normals = false, uvs = false,
         delta_bsdfs = false, environment = false;
};

class Scene {
public:
    Scene(std::vector<std::shared_ptr<const Mesh>> meshes, std::vector<Instance> instances,
          std::vector<Material> materials, CameraDesc camera, Spectrum environment, int threads);

    bool intersect(const Ray& ray, Hit& hit) const;
    bool occluded(const Ray& ray) const;
    SurfaceInteraction interaction(const Ray& ray, const Hit& hit) const;

    const LightSampler& lights() const { return lights_; }
    const CameraDesc& camera() const { return camera_; }
    const Spectrum& environment() const { return environment_; }
    const SceneFeatures& features() const { return features_; }
    const Bounds3& bounds() const { return tlas_.bounds; }
    const std::vector<std::shared_ptr<const Mesh>>& meshes() const { return meshes_; }
    const std::vector<Instance>& instances() const { return instances_; }
    const std::vector<Material>& materials() const { return materials_; }
    size_t triangle_count() const;  // counting every instance
    size_t memory_bytes() const;

private:
    template <bool AnyHit>
    bool trace(const Ray& ray, Hit& hit) const;

    std::vector<std::shared_ptr<const Mesh>> meshes_;
    std::vector<Instance> instances_;
    std::vector<Material> materials_;
    CameraDesc camera_;
    Spectrum environment_;
    Bvh tlas_;                     // over traced_
    std::vector<uint32_t> traced_;  // indices of the instances with geometry
    LightSampler lights_;
    SceneFeatures features_;
};

}  // namespace fiiray
