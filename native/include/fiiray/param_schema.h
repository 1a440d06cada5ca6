// The parameters each material, camera, light and texture type takes, declared once
// beside its implementation. Factories read their values through these specs (params.h), the
// binding exports them, and the scene loader and docs/scene-format.md are checked against them.
#pragma once
#include <cmath>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>
#include "fiiray/vec.h"

namespace fiiray {

enum class ParamKind {
    Number,
    Integer,
    Colour,             // (r, g, b), each component within the bounds
    Vector,             // a point or direction (x, y, z), finite
    Bool,
    Enum,               // one of `choices`
    MaterialReference,  // an earlier material, by its index in the builder
};
// "number", "integer", "colour", "vector", "bool", "enum", "material_reference".
const char* kind_name(ParamKind kind);

// No default (std::monostate): the parameter is required, or derived as default_doc says.
using ParamDefault = std::variant<std::monostate, bool, double, Vec3, std::string>;

struct ParamSpec {
    std::string name;  // as the builder's parameter dictionaries name it
    ParamKind kind = ParamKind::Number;
    std::string doc;   // one line: what the value means
    ParamDefault fallback;
    double lo = -kInf, hi = kInf;      // inclusive; for colours and vectors, per component
    std::vector<std::string> choices;  // for Enum
    bool required = false;
    std::string xml_name;     // the scene file's element when it differs from name
    std::string default_doc;  // how a missing value is derived, when that is not a constant
    bool texturable = false;  // a number or colour that may also be given as a texture

    // The same parameter written <element> in scene files.
    ParamSpec in_xml_as(std::string element) const;
    // The same parameter with no constant default: when missing, the value is derived (`how`).
    ParamSpec derived(std::string how) const;
    // The same number or colour parameter, which a texture may also give.
    ParamSpec textured() const;
    bool admits(double v) const { return std::isfinite(v) && v >= lo && v <= hi; }
};

ParamSpec number_param(std::string name, double fallback, double lo, double hi, std::string doc);
ParamSpec colour_param(std::string name, float fallback, float lo, float hi, std::string doc);
ParamSpec bool_param(std::string name, bool fallback, std::string doc);
ParamSpec enum_param(std::string name, std::string fallback, std::vector<std::string> choices, std::string doc);
ParamSpec vector_param(std::string name, std::string doc);            // required
ParamSpec material_reference_param(std::string name, std::string doc);  // required

struct TypeSchema {
    std::string category;  // "material", "camera", "light", "environment", "texture"
    std::string type;      // the name scene descriptions use
    std::string doc;       // one line
    std::vector<ParamSpec> params;
};

// A type as the registry holds it: its schema and the factory that reads parameters through it.
template <typename Factory>
struct DeclaredType {
    TypeSchema schema;
    Factory make;
};

// The type called `name` among `types` (all of one category), or a message listing them.
template <typename Factory>
const DeclaredType<Factory>& find_type(const std::vector<const DeclaredType<Factory>*>& types,
                                       const std::string& category, const std::string& name) {
    std::string names;
    for (const DeclaredType<Factory>* t : types) {
        if (t->schema.type == name) return *t;
        names += (names.empty() ? "" : ", ") + t->schema.type;
    }
    throw std::invalid_argument("unknown " + category + " type '" + name + "'; use one of: " + names);
}

// Every declared type of every category, in the order the docs list them.
std::vector<const TypeSchema*> parameter_schema();

}  // namespace fiiray
