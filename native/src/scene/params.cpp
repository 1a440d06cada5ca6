#include "fiiray/params.h"
#include <sstream>

namespace fiiray {

const ParamValue* ParamMap::find(const std::string& name) const {
    known_.insert(name);
    auto it = values_.find(name);
    return it == values_.end() ? nullptr : &it->second;
}

double ParamMap::number(const std::string& name, double fallback, double lo, double hi) const {
    const ParamValue* v = find(name);
    if (!v) return fallback;
    const double* d = std::get_if<double>(v);
    if (!d) throw std::invalid_argument(owner_ + ": parameter '" + name + "' must be a number");
    if (!(*d >= lo && *d <= hi)) {
        std::ostringstream msg;
        msg << owner_ << ": parameter '" << name << "' is " << *d << "; it must lie in [" << lo << ", " << hi << "]";
        throw std::invalid_argument(msg.str());
    }
    return *d;
}

Vec3 ParamMap::color(const std::string& name, Vec3 fallback, float lo, float hi) const {
    const ParamValue* v = find(name);
    if (!v) return fallback;
    Vec3 c;
    if (const double* d = std::get_if<double>(v)) c = Vec3(static_cast<float>(*d));
    else if (const Vec3* p = std::get_if<Vec3>(v)) c = *p;
    else throw std::invalid_argument(owner_ + ": parameter '" + name + "' must be an (r, g, b) triple");
    for (int i = 0; i < 3; ++i) {
        if (!(c[i] >= lo && c[i] <= hi)) {
            std::ostringstream msg;
            msg << owner_ << ": parameter '" << name << "' has component " << c[i] << "; components must lie in ["
                << lo << ", " << hi << "]";
            throw std::invalid_argument(msg.str());
        }
    }
    return c;
}

bool ParamMap::flag(const std::string& name, bool fallback) const {
    const ParamValue* v = find(name);
    if (!v) return fallback;
    const bool* b = std::get_if<bool>(v);
    if (!b) throw std::invalid_argument(owner_ + ": parameter '" + name + "' must be true or false");
    return *b;
}

void ParamMap::reject_unknown() const {
    for (const auto& [name, value] : values_) {
        if (known_.count(name)) continue;
        std::string list;
        for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
        throw std::invalid_argument(owner_ + ": unknown parameter '" + name + "'; known parameters: " +
                                    (list.empty() ? "none" : list));
    }
}

}  // namespace fiiray
