#include "fiiray/light.h"
#include "fiiray/sampling.h"

namespace fiiray {

Ray infinity_disk_ray(const Vec3& center, float radius, const Vec3& wi, Vec2 u) {
    Vec2 d = sample_concentric_disk(u);
    Frame frame(wi);
    Vec3 origin = center + (wi + frame.s * d.x + frame.t * d.y) * radius;
    return {origin, -wi, kInf};
}

}  // namespace fiiray
