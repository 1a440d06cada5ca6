#include "fiiray/param_schema.h"
#include "fiiray/camera.h"
#include "fiiray/light_types.h"
#include "fiiray/sky.h"
#include "fiiray/material_types.h"
#include "fiiray/texture_types.h"

namespace fiiray {

const char* kind_name(ParamKind kind) {
    switch (kind) {
        case ParamKind::Number: return "number";
        case ParamKind::Integer: return "integer";
        case ParamKind::Colour: return "colour";
        case ParamKind::Vector: return "vector";
        case ParamKind::Bool: return "bool";
        case ParamKind::Enum: return "enum";
        case ParamKind::MaterialReference: return "material_reference";
    }
    return "unknown";
}

ParamSpec ParamSpec::in_xml_as(std::string element) const {
    ParamSpec p = *this;
    p.xml_name = std::move(element);
    return p;
}

ParamSpec ParamSpec::derived(std::string how) const {
    ParamSpec p = *this;
    p.fallback = std::monostate{};
    p.default_doc = std::move(how);
    return p;
}

ParamSpec ParamSpec::textured() const {
    ParamSpec p = *this;
    p.texturable = true;
    return p;
}

namespace {

ParamSpec spec_of(std::string name, ParamKind kind, std::string doc) {
    ParamSpec p;
    p.name = std::move(name);
    p.kind = kind;
    p.doc = std::move(doc);
    return p;
}

}  // namespace

ParamSpec number_param(std::string name, double fallback, double lo, double hi, std::string doc) {
    ParamSpec p = spec_of(std::move(name), ParamKind::Number, std::move(doc));
    p.fallback = fallback;
    p.lo = lo;
    p.hi = hi;
    return p;
}

ParamSpec colour_param(std::string name, float fallback, float lo, float hi, std::string doc) {
    ParamSpec p = spec_of(std::move(name), ParamKind::Colour, std::move(doc));
    p.fallback = Vec3(fallback);
    p.lo = lo;
    p.hi = hi;
    return p;
}

ParamSpec bool_param(std::string name, bool fallback, std::string doc) {
    ParamSpec p = spec_of(std::move(name), ParamKind::Bool, std::move(doc));
    p.fallback = fallback;
    return p;
}

ParamSpec enum_param(std::string name, std::string fallback, std::vector<std::string> choices, std::string doc) {
    ParamSpec p = spec_of(std::move(name), ParamKind::Enum, std::move(doc));
    p.fallback = std::move(fallback);
    p.choices = std::move(choices);
    return p;
}

ParamSpec vector_param(std::string name, std::string doc) {
    ParamSpec p = spec_of(std::move(name), ParamKind::Vector, std::move(doc));
    p.required = true;
    return p;
}

ParamSpec material_reference_param(std::string name, std::string doc) {
    ParamSpec p = spec_of(std::move(name), ParamKind::MaterialReference, std::move(doc));
    p.required = true;
    return p;
}

namespace {

template <typename Factory>
void add_schemas(std::vector<const TypeSchema*>& out, const std::vector<const DeclaredType<Factory>*>& types) {
    for (const DeclaredType<Factory>* t : types) out.push_back(&t->schema);
}

}  // namespace

std::vector<const TypeSchema*> parameter_schema() {
    std::vector<const TypeSchema*> all;
    add_schemas(all, material_types());
    add_schemas(all, camera_types());
    add_schemas(all, light_types());
    add_schemas(all, texture_types());
    all.push_back(&sky_schema());
    return all;
}

}  // namespace fiiray
