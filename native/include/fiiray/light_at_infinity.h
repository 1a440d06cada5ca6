// What lights at infinity (environments, directional lights) share: their light paths start on
// a disk of the scene's bounding sphere, facing the way they travel, and their shadow rays aim
// at a point beyond everything in the scene.
#pragma once
#include "fiiray/light.h"

namespace fiiray {

class LightAtInfinity : public Light {
public:
    using Light::Light;
    void preprocess(const Vec3& scene_center, float scene_radius) override {
        center_ = scene_center;
        radius_ = scene_radius;
    }

protected:
    // Area density of the start disk, and the ray through its point u for light arriving from
    // unit direction wi.
    float disk_pdf() const { return 1.0f / (kPi * radius_ * radius_); }
    Ray disk_ray(const Vec3& wi, Vec2 u) const;
    // A point standing in for the light in direction wi.
    Vec3 far_point(const Vec3& wi) const { return center_ + wi * (4 * radius_); }
    float scene_radius() const { return radius_; }

private:
    Vec3 center_;
    float radius_ = 1;
};

}  // namespace fiiray
