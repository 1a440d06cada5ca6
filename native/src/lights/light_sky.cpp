#include "fiiray/sky.h"
#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <thread>
#include "fiiray/light_types.h"
#include "fiiray/lights.h"
#include "fiiray/threads.h"

namespace fiiray {
namespace {

// Earth and its atmosphere (metres), scattering coefficients at sea level for the red, green
// and blue primaries' wavelengths (680, 550, 440 nm), scale heights, and the Mie asymmetry.
constexpr double kGroundRadius = 6360e3;
constexpr double kTopRadius = 6420e3;
constexpr double kViewerHeight = 1.0;
constexpr double kRayleighScale = 8000, kMieScale = 1200;
const double kRayleigh[3] = {5.8e-6, 13.5e-6, 33.1e-6};
constexpr double kMie = 21e-6, kMieExtinction = kMie / 0.9;
constexpr double kMieG = 0.76;
constexpr int kViewSteps = 48;

struct D3 {
    double x, y, z;
};
D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
D3 operator*(D3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// Distance along unit d from p to the sphere of radius r around the planet's centre (p inside
// it), or -1 when the ray does not meet it going forward.
double exit_distance(D3 p, D3 d, double r) {
    double b = dot(p, d), c = dot(p, p) - r * r;
    double disc = b * b - c;
    if (disc < 0) return -1;
    double s = std::sqrt(disc);
    double t = -b + s;
    return t > 0 ? t : -1;
}
bool hits_ground(D3 p, D3 d) {
    double b = dot(p, d), c = dot(p, p) - kGroundRadius * kGroundRadius;
    double disc = b * b - c;
    return disc >= 0 && -b - std::sqrt(disc) > 0;
}

struct Densities {
    double rayleigh = 0, mie = 0;  // optical depth at unit density coefficient, metres
};

// Optical depths (in metres of sea-level air and aerosol) from p toward the top along d.
Densities optical_depth(D3 p, D3 d, int steps) {
    Densities out;
    double length = exit_distance(p, d, kTopRadius);
    if (length <= 0) return out;
    double ds = length / steps;
    for (int i = 0; i < steps; ++i) {
        D3 q = p + d * ((i + 0.5) * ds);
        double h = std::sqrt(dot(q, q)) - kGroundRadius;
        out.rayleigh += std::exp(-h / kRayleighScale) * ds;
        out.mie += std::exp(-h / kMieScale) * ds;
    }
    return out;
}

struct Colour {
    double c[3] = {0, 0, 0};
};

Colour transmittance(const Densities& depth, const SkyDesc& sky) {
    Colour t;
    for (int k = 0; k < 3; ++k)
        t.c[k] = std::exp(-(sky.air_density * kRayleigh[k] * depth.rayleigh +
                            sky.dust_density * kMieExtinction * depth.mie));
    return t;
}

// Optical depths from a point toward the sun, by its altitude and the cosine of the sun's zenith
// angle there (the atmosphere is spherically symmetric), tabulated once per sky.
class SunDepthTable {
public:
    SunDepthTable() {
        for (int i = 0; i < kHeights; ++i)
            for (int j = 0; j < kCosines; ++j) {
                double h = height(i), mu = -1 + 2.0 * j / (kCosines - 1);
                D3 p{0, 0, kGroundRadius + h}, d{std::sqrt(std::max(0.0, 1 - mu * mu)), 0, mu};
                // Blocked by the planet: a depth no light gets through.
                Densities depth = hits_ground(p, d) ? Densities{1e9, 1e9} : optical_depth(p, d, 64);
                table_[size_t(i) * kCosines + size_t(j)] = depth;
            }
    }

    Densities at(double h, double mu) const {
        double fi = std::sqrt(std::clamp(h / (kTopRadius - kGroundRadius), 0.0, 1.0)) * (kHeights - 1);
        double fj = (std::clamp(mu, -1.0, 1.0) + 1) / 2 * (kCosines - 1);
        int i = std::min(int(fi), kHeights - 2), j = std::min(int(fj), kCosines - 2);
        double ti = fi - i, tj = fj - j;
        Densities out;
        for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b) {
                double w = (a ? ti : 1 - ti) * (b ? tj : 1 - tj);
                const Densities& d = table_[size_t(i + a) * kCosines + size_t(j + b)];
                out.rayleigh += w * d.rayleigh;
                out.mie += w * d.mie;
            }
        return out;
    }

private:
    static constexpr int kHeights = 64, kCosines = 256;
    // Heights spaced by their square root: the density changes fastest near the ground.
    static double height(int i) {
        double u = double(i) / (kHeights - 1);
        return u * u * (kTopRadius - kGroundRadius);
    }
    std::vector<Densities> table_ = std::vector<Densities>(size_t(kHeights) * kCosines);
};

// Single-scattered sunlight arriving at the viewer along -d (d: from the viewer outward).
Colour sky_radiance(D3 d, D3 sun, const SkyDesc& sky, const SunDepthTable& sun_depth) {
    Colour out;
    const D3 eye{0, 0, kGroundRadius + kViewerHeight};
    double length = exit_distance(eye, d, kTopRadius);
    if (length <= 0) return out;
    double mu = dot(d, sun);
    double phase_r = 3 / (16 * M_PI) * (1 + mu * mu);
    double g2 = kMieG * kMieG;
    // Cornette-Shanks, the Henyey-Greenstein variant with the Rayleigh-like (1 + mu^2) term.
    double phase_m = 3 / (8 * M_PI) * (1 - g2) * (1 + mu * mu) /
                     ((2 + g2) * std::pow(1 + g2 - 2 * kMieG * mu, 1.5));
    double ds = length / kViewSteps;
    Densities view;
    for (int i = 0; i < kViewSteps; ++i) {
        D3 q = eye + d * ((i + 0.5) * ds);
        double r = std::sqrt(dot(q, q));
        double h = r - kGroundRadius;
        double dr = std::exp(-h / kRayleighScale) * ds, dm = std::exp(-h / kMieScale) * ds;
        view.rayleigh += 0.5 * dr;
        view.mie += 0.5 * dm;
        Densities to_sun = sun_depth.at(h, dot(q, sun) / r);
        Densities total{view.rayleigh + to_sun.rayleigh, view.mie + to_sun.mie};
        Colour t = transmittance(total, sky);
        for (int k = 0; k < 3; ++k)
            out.c[k] += t.c[k] * (sky.air_density * kRayleigh[k] * dr * phase_r +
                                  sky.dust_density * kMie * dm * phase_m);
        view.rayleigh += 0.5 * dr;
        view.mie += 0.5 * dm;
    }
    for (int k = 0; k < 3; ++k) out.c[k] *= sky.sun_irradiance[k];
    return out;
}

constexpr float kDeg = kPi / 180;

}  // namespace

const TypeSchema& sky_schema() {
    static const TypeSchema schema{
        "environment",
        "sky",
        "a physical sky and sun: single scattering in an atmosphere of air and dust",
        {number_param("sunElevation", 30.0, -90.0, 90.0, "the sun's height above the horizon, degrees"),
         number_param("sunAzimuth", 0.0, -360.0, 360.0, "the sun's direction: degrees from +x toward +y"),
         optional_vector_param("sunDirection", "toward the sun (instead of elevation and azimuth)",
                               "from sunElevation and sunAzimuth"),
         number_param("airDensity", 1.0, 0.0, 10.0, "air molecules relative to a clear day (Rayleigh: blue sky)"),
         number_param("dustDensity", 1.0, 0.0, 50.0, "aerosols relative to a clear day (Mie: haze, like turbidity)"),
         colour_param("groundAlbedo", 0.3f, 0.0f, 1.0f, "reflectance of the ground below the horizon"),
         colour_param("intensity", 1.0f, 0.0f, 1e9f, "the sun's irradiance above the atmosphere, W/m^2 per channel"),
         number_param("sunSize", 0.545, 0.0, 20.0, "the sun disk's angular diameter, degrees (0: a delta direction)"),
         number_param("resolution", 512, 16, 8192, "width of the computed sky map in texels")}};
    return schema;
}

SkyDesc read_sky(const ParamMap& p) {
    const auto& s = sky_schema().params;
    SkyDesc sky;
    if (p.has("sunDirection")) {
        if (p.has("sunElevation") || p.has("sunAzimuth"))
            throw std::invalid_argument("sky: give sunDirection or sunElevation/sunAzimuth, not both");
        Vec3 d = p.vector(s[2]);
        if (!(length(d) > 0)) throw std::invalid_argument("sky: sunDirection is zero");
        sky.to_sun = normalize(d);
    } else {
        float el = float(p.number(s[0])) * kDeg, az = float(p.number(s[1])) * kDeg;
        sky.to_sun = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    }
    sky.air_density = float(p.number(s[3]));
    sky.dust_density = float(p.number(s[4]));
    sky.ground_albedo = p.colour(s[5]);
    sky.sun_irradiance = p.colour(s[6]);
    sky.sun_diameter_degrees = float(p.number(s[7]));
    double width = p.number(s[8]);
    if (width != std::floor(width) || int(width) % 2 != 0)
        throw std::invalid_argument("sky: resolution must be an even whole number");
    sky.width = int(width);
    p.reject_unknown(sky_schema());
    return sky;
}

std::vector<float> sky_radiance_map(const SkyDesc& sky, Spectrum& sun_at_ground) {
    const int w = sky.width, h = sky.width / 2;
    const D3 sun{sky.to_sun.x, sky.to_sun.y, sky.to_sun.z};
    std::vector<float> rgb(size_t(w) * size_t(h) * 3, 0.0f);
    // The sky above the horizon, and the irradiance it gives the ground (for the ground's own
    // radiance below the horizon: one bounce, albedo / pi times what falls on it).
    const SunDepthTable sun_depth;
    const int sky_rows = h / 2;  // rows above the horizon (h is even)
    std::vector<Colour> row_irradiance(static_cast<size_t>(sky_rows));
    auto sky_row = [&](int y) {
        double theta = M_PI * (y + 0.5) / h;
        double solid_angle = (2 * M_PI / w) * (M_PI / h) * std::sin(theta);
        for (int x = 0; x < w; ++x) {
            double phi = M_PI * (1 - 2 * (x + 0.5) / w);
            D3 d{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
            Colour l = sky_radiance(d, sun, sky, sun_depth);
            float* t = &rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
            for (int k = 0; k < 3; ++k) {
                t[k] = float(l.c[k]);
                row_irradiance[size_t(y)].c[k] += l.c[k] * std::cos(theta) * solid_angle;
            }
        }
    };
    // Rows in parallel; each thread writes only its own rows, so the map is the same however
    // many threads computed it.
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    for (int t = 0; t < std::min(resolve_threads(0), sky_rows); ++t)
        pool.emplace_back([&] {
            for (int y = next++; y < sky_rows; y = next++) sky_row(y);
        });
    for (std::thread& th : pool) th.join();
    Colour ground_irradiance;
    for (const Colour& r : row_irradiance)
        for (int k = 0; k < 3; ++k) ground_irradiance.c[k] += r.c[k];
    const D3 eye{0, 0, kGroundRadius + kViewerHeight};
    Colour sun_t = transmittance(optical_depth(eye, sun, 256), sky);
    bool sun_up = sky.to_sun.z > 0 && !hits_ground(eye, sun);
    for (int k = 0; k < 3; ++k) {
        sun_at_ground[k] = sun_up ? float(sun_t.c[k] * sky.sun_irradiance[k]) : 0.0f;
        ground_irradiance.c[k] += sun_at_ground[k] * std::max(0.0f, sky.to_sun.z);
    }
    for (int y = sky_rows; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            float* t = &rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
            for (int k = 0; k < 3; ++k) t[k] = float(sky.ground_albedo[k] * ground_irradiance.c[k] / M_PI);
        }
    }
    return rgb;
}

std::vector<std::shared_ptr<Light>> make_sky_lights(const SkyDesc& sky) {
    Spectrum sun;
    auto texels = std::make_shared<const std::vector<float>>(sky_radiance_map(sky, sun));
    std::vector<std::shared_ptr<Light>> lights;
    bool lit = std::any_of(texels->begin(), texels->end(), [](float v) { return v > 0; });
    if (lit) lights.push_back(make_image_environment(texels, sky.width, sky.width / 2, 1.0f, Transform()));
    if (!is_black(sun)) {
        ParamMap p("sun");
        p.set("direction", -sky.to_sun);
        p.set("irradiance", sun);
        p.set("angle", double(sky.sun_diameter_degrees));
        lights.push_back(directional_light().make(p));
    }
    return lights;
}

}  // namespace fiiray
