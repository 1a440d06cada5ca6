// Opaque BSDFs reflect on whichever side they are seen from: mirror both directions into the
// upper hemisphere when wo is below the surface.
#pragma once
#include "fiiray/bsdf.h"

namespace fiiray {

inline void flip_to_upper(Vec3& wo, Vec3& wi) {
    if (wo.z < 0) {
        wo.z = -wo.z;
        wi.z = -wi.z;
    }
}

}  // namespace fiiray
