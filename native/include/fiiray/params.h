// Named parameters of a material or camera, as the scene description gives them, with checks
// that turn every unknown name or out-of-range value into a clear message.
#pragma once
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <variant>
#include "fiiray/vec.h"

namespace fiiray {

using ParamValue = std::variant<bool, double, Vec3>;

class ParamMap {
public:
    explicit ParamMap(std::string owner) : owner_(std::move(owner)) {}
    void set(const std::string& name, ParamValue v) { values_[name] = v; }

    double number(const std::string& name, double fallback, double lo, double hi) const;
    Vec3 color(const std::string& name, Vec3 fallback, float lo = 0, float hi = kInf) const;
    bool flag(const std::string& name, bool fallback) const;
    bool has(const std::string& name) const { return values_.count(name) != 0; }
    // Throws naming the first parameter nobody asked for, and the ones that exist.
    void reject_unknown() const;

private:
    const ParamValue* find(const std::string& name) const;
    std::string owner_;
    std::map<std::string, ParamValue> values_;
    mutable std::set<std::string> known_;
};

}  // namespace fiiray
