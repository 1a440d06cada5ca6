#include "fiiray/microfacet.h"
#include <algorithm>

namespace fiiray {
namespace {

constexpr double kSqrtPi = 1.77245385090551602730;

// Inverse of erf on (-1, 1): Winitzki's closed-form approximation (2008) refined by Newton steps.
double erf_inverse(double v) {
    v = std::clamp(v, -1 + 1e-12, 1 - 1e-12);
    constexpr double a = 0.147;
    double ln = std::log((1 - v) * (1 + v));
    double t = 2 / (3.14159265358979323846 * a) + ln / 2;
    double x = std::copysign(std::sqrt(std::sqrt(t * t - ln / a) - t), v);
    for (int i = 0; i < 3; ++i) x -= (std::erf(x) - v) / (2 / kSqrtPi * std::exp(-x * x));
    return x;
}

// Slopes (x, y) of the visible normals of the alpha = 1 Beckmann surface seen from
// (sin_t, 0, cos_t). Their density is proportional to max(0, 1 - x tan_t) exp(-x^2 - y^2): y is
// an independent Gaussian, x has the CDF (sqrt(pi)/2)(1 + erf x) + (tan_t/2) exp(-x^2) up to
// x = cot_t, inverted by Newton steps kept inside a shrinking bracket (the CDF is monotone there).
Vec2 beckmann_visible_slopes(double cos_t, double sin_t, Vec2 u) {
    double tan_t = sin_t / cos_t;
    auto cdf = [&](double x) { return 0.5 * kSqrtPi * (1 + std::erf(x)) + 0.5 * tan_t * std::exp(-x * x); };
    double lo = -10, hi = tan_t > 0.1 ? 1 / tan_t : 10;  // beyond |x| = 10 the density is below 1e-43
    double target = std::clamp(double(u.x), 1e-9, 1 - 1e-9) * cdf(hi);
    double x = std::clamp(erf_inverse(2 * double(u.x) - 1), lo, hi);
    for (int i = 0; i < 64; ++i) {
        double f = cdf(x) - target;
        (f > 0 ? hi : lo) = x;
        double slope = (1 - tan_t * x) * std::exp(-x * x);
        double next = x - f / slope;
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        bool done = std::fabs(next - x) < 1e-9;
        x = next;
        if (done) break;
    }
    return {float(x), float(erf_inverse(2 * double(u.y) - 1))};
}

}  // namespace

float Microfacet::alpha_tan2(const Vec3& w) const {
    float xy = (ax_ * w.x) * (ax_ * w.x) + (ay_ * w.y) * (ay_ * w.y);
    if (xy == 0) return 0;
    float z2 = w.z * w.z;
    return z2 > 0 ? xy / z2 : kInf;
}

float Microfacet::D(const Vec3& m) const {
    if (!(m.z > 0)) return 0;
    float sx = m.x / ax_, sy = m.y / ay_;
    if (type_ == MicrofacetType::GGX) {
        float e = sx * sx + sy * sy + m.z * m.z;
        return 1 / (kPi * ax_ * ay_ * e * e);
    }
    float cos2 = m.z * m.z;
    float exponent = (sx * sx + sy * sy) / cos2;
    if (!(exponent < 80)) return 0;  // exp underflows; also keeps 0 / 0 away at 90 degrees
    return std::exp(-exponent) / (kPi * ax_ * ay_ * cos2 * cos2);
}

float Microfacet::lambda(const Vec3& w) const {
    float t = alpha_tan2(w);
    if (t == 0) return 0;
    if (!(t < kInf)) return kInf;
    if (type_ == MicrofacetType::GGX) return t / (2 * (1 + std::sqrt(1 + t)));
    double a = 1 / std::sqrt(double(t));
    if (a > 6) return 0;  // both terms below 1e-17
    return float(0.5 * (std::exp(-a * a) / (a * kSqrtPi) - std::erfc(a)));
}

float Microfacet::visible_pdf(const Vec3& w, const Vec3& m) const {
    float wm = dot(w, m);
    if (w.z == 0 || wm * w.z <= 0) return 0;
    return G1(w) * std::fabs(wm) * D(m) / std::fabs(w.z);
}

Vec3 Microfacet::sample_visible(const Vec3& w_in, Vec2 u) const {
    Vec3 w = w_in.z < 0 ? -w_in : w_in;
    Vec3 ws = Vec3(ax_ * w.x, ay_ * w.y, w.z);
    float len = length(ws);
    if (!(len > 0)) return {0, 0, 1};
    ws = ws / len;
    Vec3 m;
    if (type_ == MicrofacetType::GGX) {
        // The visible normals of the stretched hemisphere are the sum of the view direction and a
        // uniform point on the spherical cap below it.
        float phi = 2 * kPi * u.x;
        float z = (1 - u.y) * (1 + ws.z) - ws.z;
        float s = std::sqrt(std::clamp(1 - z * z, 0.0f, 1.0f));
        Vec3 h = Vec3(s * std::cos(phi), s * std::sin(phi), z) + ws;
        m = Vec3(ax_ * h.x, ay_ * h.y, std::max(h.z, 0.0f));
    } else {
        double sin_t = std::hypot(double(ws.x), double(ws.y));
        double cos_t = std::max(double(ws.z), 1e-7);
        Vec2 s = beckmann_visible_slopes(cos_t, sin_t, u);
        float cos_p = sin_t > 0 ? float(ws.x / sin_t) : 1, sin_p = sin_t > 0 ? float(ws.y / sin_t) : 0;
        float sx = (cos_p * s.x - sin_p * s.y) * ax_, sy = (sin_p * s.x + cos_p * s.y) * ay_;
        m = Vec3(-sx, -sy, 1);
    }
    float lm = length(m);
    return lm > 0 ? m / lm : Vec3(0, 0, 1);
}

Vec3 Microfacet::sample_full(Vec2 u) const {
    float phi = 2 * kPi * u.y, alpha2 = ax_ * ax_;
    if (ax_ != ay_) {
        // tan(phi) = (alpha_y / alpha_x) tan(2 pi u), in the same quadrant; then the roughness
        // along phi.
        phi = std::atan2(ay_ * std::sin(phi), ax_ * std::cos(phi));
        float c = std::cos(phi) / ax_, s = std::sin(phi) / ay_;
        alpha2 = 1 / (c * c + s * s);
    }
    float ux = std::min(u.x, 0x1.fffffep-1f);
    float tan2 = type_ == MicrofacetType::GGX ? alpha2 * ux / (1 - ux) : -alpha2 * std::log1p(-ux);
    float cos_t = 1 / std::sqrt(1 + tan2);
    float sin_t = std::sqrt(tan2) * cos_t;
    return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}

}  // namespace fiiray
