#include "fiiray/params.h"
#include <cmath>
#include <sstream>

namespace fiiray {
namespace {

std::string range_text(const ParamSpec& spec) {
    if (std::isinf(spec.lo) && std::isinf(spec.hi)) return "it must be finite";
    std::ostringstream out;
    out << "it must lie in [" << spec.lo << ", " << spec.hi << "]";
    return out.str();
}

}  // namespace

const ParamValue* ParamMap::find(const std::string& name) const {
    known_.insert(name);
    auto it = values_.find(name);
    return it == values_.end() ? nullptr : &it->second;
}

const ParamValue* ParamMap::given(const ParamSpec& spec) const {
    const ParamValue* v = find(spec.name);
    if (!v && spec.required) throw std::invalid_argument(owner_ + ": parameter '" + spec.name + "' is required");
    return v;
}

void ParamMap::refuse_texture(const ParamSpec& spec, const ParamValue& v) const {
    if (std::holds_alternative<TexturePtr>(v))
        throw std::invalid_argument(owner_ + ": parameter '" + spec.name + "' cannot be a texture; give a constant");
}

double ParamMap::checked_number(const ParamSpec& spec, const ParamValue& v) const {
    refuse_texture(spec, v);
    const double* d = std::get_if<double>(&v);
    if (!d) throw std::invalid_argument(owner_ + ": parameter '" + spec.name + "' must be a number");
    if (!spec.admits(*d)) {
        std::ostringstream msg;
        msg << owner_ << ": parameter '" << spec.name << "' is " << *d << "; " << range_text(spec);
        throw std::invalid_argument(msg.str());
    }
    return *d;
}

double ParamMap::number(const ParamSpec& spec) const {
    if (const ParamValue* v = given(spec)) return checked_number(spec, *v);
    return std::get<double>(spec.fallback);
}

std::optional<double> ParamMap::number_if_given(const ParamSpec& spec) const {
    if (const ParamValue* v = given(spec)) return checked_number(spec, *v);
    return std::nullopt;
}

Vec3 ParamMap::colour(const ParamSpec& spec) const {
    const ParamValue* v = given(spec);
    if (!v) return std::get<Vec3>(spec.fallback);
    refuse_texture(spec, *v);
    Vec3 c;
    if (const double* d = std::get_if<double>(v)) c = Vec3(static_cast<float>(*d));
    else if (const Vec3* p = std::get_if<Vec3>(v)) c = *p;
    else
        throw std::invalid_argument(owner_ + ": parameter '" + spec.name + "' must be an " +
                                    (spec.kind == ParamKind::Vector ? "(x, y, z)" : "(r, g, b)") + " triple");
    for (int i = 0; i < 3; ++i) {
        if (!spec.admits(c[i])) {
            std::ostringstream msg;
            msg << owner_ << ": parameter '" << spec.name << "' has component " << c[i] << "; "
                << range_text(spec);
            throw std::invalid_argument(msg.str());
        }
    }
    return c;
}

bool ParamMap::flag(const ParamSpec& spec) const {
    const ParamValue* v = given(spec);
    if (!v) return std::get<bool>(spec.fallback);
    const bool* b = std::get_if<bool>(v);
    if (!b) throw std::invalid_argument(owner_ + ": parameter '" + spec.name + "' must be true or false");
    return *b;
}

std::vector<TexturePtr> ParamMap::textures() const {
    std::vector<TexturePtr> out;
    for (const auto& [name, value] : values_)
        if (const TexturePtr* t = std::get_if<TexturePtr>(&value)) out.push_back(*t);
    return out;
}

std::string ParamMap::choice(const ParamSpec& spec) const {
    const ParamValue* v = given(spec);
    if (!v) return std::get<std::string>(spec.fallback);
    const std::string* s = std::get_if<std::string>(v);
    std::string names;
    for (const std::string& c : spec.choices) {
        if (s && *s == c) return c;
        names += (names.empty() ? "" : ", ") + c;
    }
    throw std::invalid_argument(owner_ + ": parameter '" + spec.name + "' " +
                                (s ? "is '" + *s + "'" : std::string("must be a name")) + "; use one of: " + names);
}

const TexturePtr* ParamMap::texture_given(const ParamSpec& spec, Spectrum lo, Spectrum hi) const {
    const ParamValue* v = given(spec);
    const TexturePtr* t = v ? std::get_if<TexturePtr>(v) : nullptr;
    if (!t) return nullptr;
    if (!spec.texturable) refuse_texture(spec, *v);
    for (int i = 0; i < 3; ++i) {
        if (lo[i] < spec.lo || hi[i] > spec.hi || !std::isfinite(lo[i]) || !std::isfinite(hi[i])) {
            std::ostringstream msg;
            msg << owner_ << ": the texture given as '" << spec.name << "' has values in [" << lo[i] << ", "
                << hi[i] << "]; " << range_text(spec) << " (scale the texture, or give a constant)";
            throw std::invalid_argument(msg.str());
        }
    }
    return t;
}

SpectrumInput ParamMap::colour_input(const ParamSpec& spec) const {
    const ParamValue* v = find(spec.name);
    if (const TexturePtr* t = v ? std::get_if<TexturePtr>(v) : nullptr)
        return SpectrumInput(*texture_given(spec, (*t)->min_value(), (*t)->max_value()));
    return SpectrumInput(colour(spec));
}

FloatInput ParamMap::number_input(const ParamSpec& spec) const {
    const ParamValue* v = find(spec.name);
    if (const TexturePtr* t = v ? std::get_if<TexturePtr>(v) : nullptr) {
        // Luminance has positive weights, so it is bounded by the luminances of the bounds.
        Spectrum lo(luminance((*t)->min_value())), hi(luminance((*t)->max_value()));
        return FloatInput(*texture_given(spec, lo, hi));
    }
    return FloatInput(static_cast<float>(number(spec)));
}

size_t ParamMap::material_index(const ParamSpec& spec, size_t count) const {
    const double* d = std::get_if<double>(given(spec));
    if (!d || !(*d >= 0 && *d < static_cast<double>(count)) || *d != std::floor(*d))
        throw std::invalid_argument(owner_ + ": parameter '" + spec.name + "' must name an earlier material");
    return static_cast<size_t>(*d);
}

double ParamMap::number(const std::string& name, double fallback, double lo, double hi) const {
    return number(number_param(name, fallback, lo, hi, ""));
}

Vec3 ParamMap::color(const std::string& name, Vec3 fallback, float lo, float hi) const {
    ParamSpec spec = colour_param(name, 0.0f, lo, hi, "");
    spec.fallback = fallback;
    return colour(spec);
}

void ParamMap::unknown(const std::string& name, const std::string& known) const {
    throw std::invalid_argument(owner_ + ": unknown parameter '" + name + "'; known parameters: " +
                                (known.empty() ? "none" : known));
}

void ParamMap::reject_unknown(const TypeSchema& schema) const {
    for (const auto& [name, value] : values_) {
        bool declared = false;
        std::string list;
        for (const ParamSpec& p : schema.params) {
            declared = declared || p.name == name;
            list += (list.empty() ? "" : ", ") + p.name;
        }
        if (!declared) unknown(name, list);
    }
}

void ParamMap::reject_unknown() const {
    for (const auto& [name, value] : values_) {
        if (known_.count(name)) continue;
        std::string list;
        for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
        unknown(name, list);
    }
}

}  // namespace fiiray
