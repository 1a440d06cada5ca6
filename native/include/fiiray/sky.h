// A physical sky: single scattering of sunlight by air molecules (Rayleigh) and aerosols (Mie)
// in a spherical atmosphere of exponentially thinning density, seen from the ground (Nishita et
// al. 1993, "Display of the Earth taking into account atmospheric scattering"; the constants of
// Bruneton & Neyret 2008). It becomes two lights: the sky, computed into a lat-long map and
// importance-sampled like any environment image, and the sun, a directional light with the
// sun's angular size whose irradiance is what reaches the ground through the atmosphere.
#pragma once
#include <memory>
#include <vector>
#include "fiiray/light.h"
#include "fiiray/param_schema.h"
#include "fiiray/params.h"

namespace fiiray {

struct SkyDesc {
    Vec3 to_sun{0, 0, 1};     // unit, from the ground toward the sun
    float air_density = 1;     // multiplies the Rayleigh scattering of a clear sky
    float dust_density = 1;    // multiplies the Mie scattering (haze, turbidity)
    Spectrum ground_albedo{0.3f};
    Spectrum sun_irradiance{1.0f};  // above the atmosphere, on a surface facing the sun
    float sun_diameter_degrees = 0.545f;
    int width = 512;  // of the generated map (height is half)
};

// The sky's schema ("environment" category, type "sky") and its reading from parameters.
const TypeSchema& sky_schema();
SkyDesc read_sky(const ParamMap& params);

// The sky map (height rows of width linear RGB texels, row 0 up, Blender's lat-long layout)
// without the sun, and the sun's irradiance at the ground (zero below the horizon).
std::vector<float> sky_radiance_map(const SkyDesc& sky, Spectrum& sun_at_ground);

// Both lights of the sky: the environment map, then the sun when it is above the horizon.
std::vector<std::shared_ptr<Light>> make_sky_lights(const SkyDesc& sky);

}  // namespace fiiray
