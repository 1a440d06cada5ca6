#include "microfacet_albedo.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

constexpr int kStrata = 32;  // per axis of the visible-normal quadrature

const MicrofacetAlbedoTable& table(MicrofacetType type) {
    auto one = [](float) { return 1.0f; };
    if (type == MicrofacetType::GGX) {
        static const MicrofacetAlbedoTable ggx(MicrofacetType::GGX, one);
        return ggx;
    }
    static const MicrofacetAlbedoTable beckmann(MicrofacetType::Beckmann, one);
    return beckmann;
}

// E = expected weight(wo.m) G2 / G1(wo) over the visible normals, wi the mirror direction, by
// the midpoint rule on kStrata^2 points.
float albedo_by_quadrature(MicrofacetType type, const std::function<float(float)>& weight, float alpha, float mu) {
    Microfacet mf(type, alpha, alpha);
    Vec3 wo(std::sqrt(1 - mu * mu), 0, mu);
    double sum = 0;
    float g1 = mf.G1(wo);
    for (int a = 0; a < kStrata; ++a)
        for (int b = 0; b < kStrata; ++b) {
            Vec2 u((a + 0.5f) / kStrata, (b + 0.5f) / kStrata);
            Vec3 m = mf.sample_visible(wo, u);
            Vec3 wi = reflect(wo, m);
            if (wi.z > 0) sum += weight(dot(wo, m)) * mf.G2(wo, wi) / g1;
        }
    return float(sum / (kStrata * kStrata));
}

}  // namespace

MicrofacetAlbedoTable::MicrofacetAlbedoTable(MicrofacetType type, const std::function<float(float)>& weight)
    : grid_([&](float alpha, float mu) { return albedo_by_quadrature(type, weight, alpha, mu); }) {}

float microfacet_albedo(MicrofacetType type, float alpha, float mu) { return table(type).albedo(alpha, mu); }

float microfacet_average_albedo(MicrofacetType type, float alpha) { return table(type).average(alpha); }

Spectrum kulla_conty_lobe(MicrofacetType type, float alpha, float mu_o, float mu_i, const Spectrum& f_avg) {
    float e_avg = microfacet_average_albedo(type, alpha);
    if (!(e_avg < 1 - 1e-6f)) return {};  // a smooth surface loses nothing to return
    Spectrum f_ms = f_avg * f_avg * e_avg / (Spectrum(1.0f) - f_avg * (1 - e_avg));
    float lobe = (1 - microfacet_albedo(type, alpha, mu_o)) * (1 - microfacet_albedo(type, alpha, mu_i)) /
                 (kPi * (1 - e_avg));
    return f_ms * (lobe * mu_i);
}

}  // namespace fiiray
