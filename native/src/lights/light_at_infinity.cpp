#include "fiiray/light_at_infinity.h"
#include "fiiray/sampling.h"

namespace fiiray {

Ray LightAtInfinity::disk_ray(const Vec3& wi, Vec2 u) const {
    Vec2 d = sample_concentric_disk(u);
    Frame frame(wi);
    Vec3 origin = center_ + (wi + frame.s * d.x + frame.t * d.y) * radius_;
    return {origin, -wi, kInf};
}

}  // namespace fiiray
