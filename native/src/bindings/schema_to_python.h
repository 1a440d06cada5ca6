// The native parameter schema as plain Python lists and dicts, for the scene loader, the docs
// generator and tools that ask what exists (see fiiray.schema for the format).
#pragma once
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <cmath>
#include <type_traits>
#include <variant>
#include "fiiray/param_schema.h"

namespace fiiray {

inline pybind11::object schema_default_to_python(const ParamDefault& value) {
    namespace py = pybind11;
    return std::visit(
        [](const auto& v) -> py::object {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, std::monostate>) return py::none();
            else if constexpr (std::is_same_v<T, Vec3>) return py::make_tuple(v.x, v.y, v.z);
            else return py::cast(v);
        },
        value);
}

// Unbounded ends are None, so the result is also valid JSON.
inline pybind11::object schema_bound_to_python(double bound) {
    return std::isinf(bound) ? pybind11::none() : pybind11::object(pybind11::float_(bound));
}

inline pybind11::list schema_to_python() {
    namespace py = pybind11;
    py::list types;
    for (const TypeSchema* t : parameter_schema()) {
        py::list params;
        for (const ParamSpec& p : t->params) {
            py::dict d;
            d["name"] = p.name;
            d["xml_name"] = p.xml_name.empty() ? p.name : p.xml_name;
            d["kind"] = kind_name(p.kind);
            d["doc"] = p.doc;
            d["default"] = schema_default_to_python(p.fallback);
            d["default_doc"] = p.default_doc;
            d["required"] = p.required;
            d["low"] = schema_bound_to_python(p.lo);
            d["high"] = schema_bound_to_python(p.hi);
            d["choices"] = py::cast(p.choices);
            d["texturable"] = p.texturable;
            params.append(d);
        }
        py::dict d;
        d["category"] = t->category;
        d["type"] = t->type;
        d["doc"] = t->doc;
        d["params"] = params;
        types.append(d);
    }
    return types;
}

}  // namespace fiiray
