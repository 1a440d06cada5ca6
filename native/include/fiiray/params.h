// Named parameters of a material or camera, as the scene description gives them, read through
// the type's declared specs (param_schema.h), so every unknown name or out-of-range value
// becomes a clear message and defaults and ranges are written only in the declarations.
#pragma once
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>
#include "fiiray/param_schema.h"
#include "fiiray/texture.h"
#include "fiiray/vec.h"

namespace fiiray {

using ParamValue = std::variant<bool, double, Vec3, TexturePtr, std::string>;

class ParamMap {
public:
    explicit ParamMap(std::string owner) : owner_(std::move(owner)) {}
    void set(const std::string& name, ParamValue v) { values_[name] = v; }
    bool has(const std::string& name) const { return values_.count(name) != 0; }

    // Values of declared parameters: the given one, checked against the spec, or its default.
    double number(const ParamSpec& spec) const;
    std::optional<double> number_if_given(const ParamSpec& spec) const;  // for derived defaults
    Vec3 colour(const ParamSpec& spec) const;
    Vec3 vector(const ParamSpec& spec) const { return colour(spec); }  // the same checks
    bool flag(const ParamSpec& spec) const;
    std::string choice(const ParamSpec& spec) const;  // one of an Enum spec's choices
    // Parameters declared texturable: a constant, or a texture whose values lie in the range.
    SpectrumInput colour_input(const ParamSpec& spec) const;
    FloatInput number_input(const ParamSpec& spec) const;
    // The index of one of the `count` materials built before this one.
    size_t material_index(const ParamSpec& spec, size_t count) const;
    // The textures among the values (a scene keeps those its materials use).
    std::vector<TexturePtr> textures() const;
    // Throws naming the first parameter the schema does not declare, and the ones it does.
    void reject_unknown(const TypeSchema& schema) const;

    // Parameters declared where they are read (render settings, and types that do not declare a
    // schema yet): fallback, inclusive range, checked as a declared spec would be.
    double number(const std::string& name, double fallback, double lo, double hi) const;
    Vec3 color(const std::string& name, Vec3 fallback, float lo = 0, float hi = kInf) const;
    // Throws naming the first parameter nobody asked for by name, and the ones asked for.
    void reject_unknown() const;

private:
    const ParamValue* find(const std::string& name) const;
    const ParamValue* given(const ParamSpec& spec) const;  // nullptr: use the default
    double checked_number(const ParamSpec& spec, const ParamValue& v) const;
    void refuse_texture(const ParamSpec& spec, const ParamValue& v) const;
    const TexturePtr* texture_given(const ParamSpec& spec, Spectrum lo, Spectrum hi) const;
    [[noreturn]] void unknown(const std::string& name, const std::string& known) const;
    std::string owner_;
    std::map<std::string, ParamValue> values_;
    mutable std::set<std::string> known_;
};

}  // namespace fiiray
