#include "fiiray/obj_parser.h"
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include "fiiray/threads.h"

namespace fiiray {
namespace {


bool is_space(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r'; }

// The whitespace-separated tokens of one line, in order.
class Tokens {
public:
    explicit Tokens(std::string_view line) : rest_(line) {}
    bool next(std::string_view& token) {
        size_t i = 0;
        while (i < rest_.size() && is_space(rest_[i])) ++i;
        if (i == rest_.size()) return false;
        size_t j = i;
        while (j < rest_.size() && !is_space(rest_[j])) ++j;
        token = rest_.substr(i, j - i);
        rest_ = rest_.substr(j);
        return true;
    }

private:
    std::string_view rest_;
};

// The whole token as a number (double) or a whole number (int64_t); a leading '+' is taken, as
// C's strtod takes it.
template <typename T>
bool parse_token(std::string_view token, T& out) {
    if (!token.empty() && token[0] == '+') token.remove_prefix(1);
    if (token.empty() || token[0] == '+') return false;
    auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
    return ec == std::errc() && end == token.data() + token.size();
}

ObjError obj_error(int64_t line, std::string message, std::string_view token, std::string_view part) {
    return {line + 1, std::move(message), std::string(token), std::string(part)};
}

std::string shortest(float v) {
    char buffer[32];
    auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
    return ec == std::errc() ? std::string(buffer, end) : "?";
}

// The parts of a face corner as written: v, and vt / vn where given.
struct CornerText {
    std::string_view v, vt, vn;
    bool has_vt = false, has_vn = false;
};

// False for forms other than v, v/vt, v//vn, v/vt/vn.
bool split_corner(std::string_view token, CornerText& out) {
    size_t first = token.find('/');
    if (first == std::string_view::npos) {
        out.v = token;
        return !token.empty();
    }
    size_t second = token.find('/', first + 1);
    if (token.find('/', second == std::string_view::npos ? token.size() : second + 1) != std::string_view::npos)
        return false;  // three or more slashes
    out.v = token.substr(0, first);
    if (second == std::string_view::npos) {
        out.vt = token.substr(first + 1);
        out.has_vt = true;
        return !out.v.empty() && !out.vt.empty();
    }
    out.vt = token.substr(first + 1, second - first - 1);
    out.vn = token.substr(second + 1);
    out.has_vt = !out.vt.empty();
    out.has_vn = true;
    return !out.v.empty() && !out.vn.empty();
}

// Open addressing over (v, vt, vn) corners: numbers each distinct corner in order of first use.
class CornerTable {
public:
    explicit CornerTable(size_t expected) {
        size_t capacity = 16;
        while (capacity < expected * 2) capacity <<= 1;
        slots_.assign(capacity, Slot{});
    }
    // The corner's vertex number, and whether it is new.
    std::pair<uint32_t, bool> insert(int32_t v, int32_t vt, int32_t vn) {
        uint64_t h = uint64_t(uint32_t(v)) * 0x9E3779B97F4A7C15ull ^ uint64_t(uint32_t(vt)) * 0xC2B2AE3D27D4EB4Full ^
                     uint64_t(uint32_t(vn)) * 0x165667B19E3779F9ull;
        h ^= h >> 29;
        size_t mask = slots_.size() - 1;
        for (size_t i = h & mask;; i = (i + 1) & mask) {
            Slot& s = slots_[i];
            if (s.vertex == kEmpty) {
                s = {v, vt, vn, count_};
                return {count_++, true};
            }
            if (s.v == v && s.vt == vt && s.vn == vn) return {s.vertex, false};
        }
    }

private:
    static constexpr uint32_t kEmpty = std::numeric_limits<uint32_t>::max();
    struct Slot {
        int32_t v = 0, vt = 0, vn = 0;
        uint32_t vertex = kEmpty;
    };
    std::vector<Slot> slots_;
    uint32_t count_ = 0;
};

// Index encodings of a stretch's corners: an absolute index (written positive) as itself, 0-based;
// one written negative relative to the stretch's start, until the stretches before it are
// counted; 0 as written.
constexpr int64_t kRelative = int64_t(1) << 40;
constexpr int64_t kZero = std::numeric_limits<int64_t>::min();

// What one stretch of whole lines holds, parsed on its own (so stretches parse in parallel).
struct Stretch {
    std::vector<float> positions, uvs, normals;
    std::vector<int64_t> v, vt, vn;  // per face corner, encoded as above (vt, vn: kZero if absent)
    bool all_vt = true, all_vn = true;
    std::vector<uint32_t> face_first;  // each face's first corner, within the stretch
    std::vector<int64_t> face_line;    // 0-based, within the stretch
    std::vector<size_t> face_offset;   // where the face's line starts in the whole text
    int64_t lines = 0;
    std::optional<ObjError> error;  // its line within the stretch (1-based)
};

class StretchParser {
public:
    StretchParser(std::string_view text, size_t begin, size_t end, char eol, Stretch& out)
        : text_(text), begin_(begin), end_(end), eol_(eol), out_(out) {}

    void run() {
        int64_t line = 0;
        for (size_t start = begin_; start < end_; ++line) {
            const char* found = static_cast<const char*>(std::memchr(text_.data() + start, eol_, end_ - start));
            size_t end = found ? size_t(found - text_.data()) : end_;
            if (!statement(text_.substr(start, end - start), line, start)) return;
            start = end + 1;
        }
        out_.lines = line;
    }

private:
    bool fail(int64_t line, std::string message, std::string_view token = {}, std::string_view part = {}) {
        out_.error = obj_error(line, std::move(message), token, part);
        return false;
    }

    bool statement(std::string_view line_text, int64_t line, size_t offset) {
        std::string_view content = line_text;
        if (eol_ == '\n' && !content.empty() && content.back() == '\r') content.remove_suffix(1);
        if (!content.empty() && content.back() == '\\')
            return fail(line, "a line ending in '\\' (line continuation) is not supported; join the lines");
        size_t hash = content.find('#');
        if (hash != std::string_view::npos) content = content.substr(0, hash);
        Tokens tokens(content);
        std::string_view keyword;
        if (!tokens.next(keyword)) return true;
        if (keyword == "v") return vector(tokens, line, "v", 3, 3, out_.positions);
        if (keyword == "vt") return vector(tokens, line, "vt", 1, 2, out_.uvs);
        if (keyword == "vn") return vector(tokens, line, "vn", 3, 3, out_.normals);
        if (keyword == "f") return face(tokens, line, offset);
        return true;
    }

    // The first `width` numbers of the statement (missing ones 0), after at least `least`.
    bool vector(Tokens& tokens, int64_t line, const char* keyword, int least, int width, std::vector<float>& out) {
        float values[3] = {0, 0, 0};
        int count = 0;
        for (std::string_view token; tokens.next(token); ++count) {
            double v;
            if (!parse_token(token, v)) return fail(line, "{token} is not a number", token);
            if (count < width) values[count] = float(v);
        }
        if (count < least)
            return fail(line, std::string("'") + keyword + "' needs at least " + std::to_string(least) +
                                  " numbers, found " + std::to_string(count));
        std::string shown = "(";
        bool finite = true;
        for (int c = 0; c < width; ++c) {
            finite = finite && std::isfinite(values[c]);
            shown += (c ? ", " : "") + shortest(values[c]);
        }
        if (!finite)
            return fail(line, std::string("'") + keyword + "' " + shown +
                                  ") is NaN or infinite; fix the program that wrote the file");
        out.insert(out.end(), values, values + width);
        return true;
    }

    static int64_t encode(int64_t index, size_t defined) {
        if (index > 0) return index - 1;
        if (index == 0 || index < -kRelative / 2) return kZero;  // far out of range either way
        return int64_t(defined) + index - kRelative;
    }

    bool face(Tokens& tokens, int64_t line, size_t offset) {
        size_t first = out_.v.size();
        for (std::string_view token; tokens.next(token);) {
            CornerText c;
            if (!split_corner(token, c))
                return fail(line, "face corner {token} is not v, v/vt, v//vn or v/vt/vn", token);
            int64_t raw[3] = {0, 0, 0};
            std::string_view parts[3] = {c.v, c.vt, c.vn};
            bool given[3] = {true, c.has_vt, c.has_vn};
            for (int k = 0; k < 3; ++k)
                if (given[k] && !parse_token(parts[k], raw[k]))
                    return fail(line, "face corner {token} has {part}, not a whole number", token, parts[k]);
            out_.v.push_back(encode(raw[0], out_.positions.size() / 3));
            out_.vt.push_back(c.has_vt ? encode(raw[1], out_.uvs.size() / 2) : kZero);
            out_.vn.push_back(c.has_vn ? encode(raw[2], out_.normals.size() / 3) : kZero);
            out_.all_vt = out_.all_vt && c.has_vt;
            out_.all_vn = out_.all_vn && c.has_vn;
        }
        size_t size = out_.v.size() - first;
        if (size < 3)
            return fail(line, "the face has " + std::to_string(size) + " vertices; a face needs at least 3");
        out_.face_first.push_back(uint32_t(first));
        out_.face_line.push_back(line);
        out_.face_offset.push_back(offset);
        return true;
    }

    std::string_view text_;
    size_t begin_, end_;
    char eol_;
    Stretch& out_;
};

// Stretches of whole lines, about equal in bytes; small files stay one.
std::vector<std::pair<size_t, size_t>> split_lines(std::string_view text, char eol, int stretches) {
    std::vector<std::pair<size_t, size_t>> out;
    size_t begin = 0;
    for (int k = 1; k < stretches && begin < text.size(); ++k) {
        size_t cut = std::max(begin, text.size() * size_t(k) / size_t(stretches));
        size_t found = text.find(eol, cut);
        if (found == std::string_view::npos) break;
        out.emplace_back(begin, found + 1);
        begin = found + 1;
    }
    out.emplace_back(begin, text.size());
    return out;
}

class Parser {
public:
    Parser(std::string_view text, ObjError& error) : text_(text), error_(error) {
        eol_ = text.find('\n') != std::string_view::npos || text.find('\r') == std::string_view::npos ? '\n' : '\r';
    }

    std::optional<ObjMesh> run(int threads) {
        // Below a few MB a thread costs more than it saves.
        constexpr size_t kBytesPerThread = size_t(4) << 20;
        int stretches = threads > 0 ? threads : int(std::min<size_t>(resolve_threads(0), text_.size() / kBytesPerThread + 1));
        std::vector<std::pair<size_t, size_t>> ranges = split_lines(text_, eol_, std::max(1, stretches));
        std::vector<Stretch> parts(ranges.size());
        std::vector<std::thread> workers;
        for (size_t k = 1; k < ranges.size(); ++k)
            workers.emplace_back([&, k] { StretchParser(text_, ranges[k].first, ranges[k].second, eol_, parts[k]).run(); });
        StretchParser(text_, ranges[0].first, ranges[0].second, eol_, parts[0]).run();
        for (std::thread& w : workers) w.join();
        if (!merge(parts)) return std::nullopt;
        return finish();
    }

private:
    bool fail(int64_t line, std::string message, std::string_view token = {}, std::string_view part = {}) {
        error_ = obj_error(line, std::move(message), token, part);
        return false;
    }

    // Joins the stretches in order: relative indices become absolute, lines count from the top.
    // The first stretch with an error reports it, at its line in the file.
    bool merge(std::vector<Stretch>& parts) {
        int64_t lines = 0;
        size_t counts[3] = {0, 0, 0};
        for (Stretch& part : parts) {
            if (part.error) {
                error_ = std::move(*part.error);
                error_.line += lines;
                return false;
            }
            auto append = [](std::vector<int64_t>& to, const std::vector<int64_t>& from, size_t before) {
                for (int64_t x : from)
                    to.push_back(x == kZero ? kZero : x >= 0 ? x : x + kRelative + int64_t(before));
            };
            uint32_t corner_base = uint32_t(v_.size());
            append(v_, part.v, counts[0]);
            append(vt_, part.vt, counts[1]);
            append(vn_, part.vn, counts[2]);
            all_vt_ = all_vt_ && part.all_vt;
            all_vn_ = all_vn_ && part.all_vn;
            for (size_t f = 0; f < part.face_first.size(); ++f) {
                face_first_.push_back(corner_base + part.face_first[f]);
                face_line_.push_back(part.face_line[f] + lines);
                face_offset_.push_back(part.face_offset[f]);
            }
            counts[0] += part.positions.size() / 3;
            counts[1] += part.uvs.size() / 2;
            counts[2] += part.normals.size() / 3;
            positions_.insert(positions_.end(), part.positions.begin(), part.positions.end());
            uvs_.insert(uvs_.end(), part.uvs.begin(), part.uvs.end());
            normals_.insert(normals_.end(), part.normals.begin(), part.normals.end());
            lines += part.lines;
            part = Stretch();  // its memory back before the next one is copied
        }
        return true;
    }

    // The first corner whose index names no entry (`total` of them), as an error.
    bool check(const std::vector<int64_t>& indices, size_t total, int kind) {
        for (size_t i = 0; i < indices.size(); ++i)
            if (indices[i] < 0 || size_t(indices[i]) >= total || indices[i] > std::numeric_limits<int32_t>::max())
                return index_error(i, total, kind);
        return true;
    }

    // Error path only: reads the corner's face again for the text, the index as written and how
    // many entries of its kind came before the face.
    bool index_error(size_t corner, size_t total, int kind) {
        size_t face = size_t(std::upper_bound(face_first_.begin(), face_first_.end(), uint32_t(corner)) -
                             face_first_.begin()) - 1;
        static const char* keywords[3] = {"v", "vt", "vn"};
        size_t before = 0;
        for (size_t start = 0; start < face_offset_[face];) {
            const char* found = static_cast<const char*>(std::memchr(text_.data() + start, eol_, text_.size() - start));
            size_t end = found ? size_t(found - text_.data()) : text_.size();
            std::string_view line = text_.substr(start, end - start);
            Tokens t(line.substr(0, std::min(line.find('#'), line.size())));
            std::string_view keyword;
            if (t.next(keyword) && keyword == keywords[kind]) ++before;
            start = end + 1;
        }
        std::string_view rest = text_.substr(face_offset_[face]);
        std::string_view line = rest.substr(0, std::min(rest.find(eol_), rest.size()));
        Tokens t(line.substr(0, std::min(line.find('#'), line.size())));
        std::string_view token;
        t.next(token);  // the keyword
        for (size_t k = face_first_[face]; k <= corner; ++k) t.next(token);
        CornerText c;
        split_corner(token, c);
        int64_t value = 0;
        parse_token(kind == 0 ? c.v : kind == 1 ? c.vt : c.vn, value);
        std::string reason = value == 0 ? "index 0 is not valid: OBJ indices count from 1"
                                        : "index " + std::to_string(value) + " refers to no '" + keywords[kind] +
                                              "' line: the file has " + std::to_string(total) + " (" +
                                              std::to_string(before) + " before this face)";
        return fail(face_line_[face], "face corner {token}: " + reason, token);
    }

    std::optional<ObjMesh> finish() {
        const size_t nv = positions_.size() / 3, nt = uvs_.size() / 2, nn = normals_.size() / 3;
        const bool keep_vt = !v_.empty() && all_vt_, keep_vn = !v_.empty() && all_vn_;
        if (!check(v_, nv, 0) || (keep_vt && !check(vt_, nt, 1)) || (keep_vn && !check(vn_, nn, 2)))
            return std::nullopt;
        ObjMesh mesh;
        std::vector<uint32_t> vertex(v_.size());
        bool indexed = (!keep_vt || nt == nv) && (!keep_vn || nn == nv);
        for (size_t i = 0; indexed && i < v_.size(); ++i)
            indexed = (!keep_vt || vt_[i] == v_[i]) && (!keep_vn || vn_[i] == v_[i]);
        if (indexed) {
            // Every corner uses one number for all its attributes: the arrays are per vertex.
            for (size_t i = 0; i < v_.size(); ++i) vertex[i] = uint32_t(v_[i]);
            mesh.positions = std::move(positions_);
            if (keep_vt) mesh.uvs = std::move(uvs_);
            if (keep_vn) mesh.normals = std::move(normals_);
        } else {
            CornerTable table(v_.size());
            for (size_t i = 0; i < v_.size(); ++i) {
                int64_t vt = keep_vt ? vt_[i] : 0, vn = keep_vn ? vn_[i] : 0;
                auto [index, added] = table.insert(int32_t(v_[i]), int32_t(vt), int32_t(vn));
                vertex[i] = index;
                if (!added) continue;
                mesh.positions.insert(mesh.positions.end(), &positions_[size_t(v_[i]) * 3], &positions_[size_t(v_[i]) * 3] + 3);
                if (keep_vt) mesh.uvs.insert(mesh.uvs.end(), &uvs_[size_t(vt) * 2], &uvs_[size_t(vt) * 2] + 2);
                if (keep_vn) mesh.normals.insert(mesh.normals.end(), &normals_[size_t(vn) * 3], &normals_[size_t(vn) * 3] + 3);
            }
        }
        // Fans keep the polygon's winding: (c0, c1, c2), (c0, c2, c3), ...
        mesh.indices.reserve((v_.size() - 2 * face_first_.size()) * 3);
        for (size_t f = 0; f < face_first_.size(); ++f) {
            size_t first = face_first_[f], last = f + 1 < face_first_.size() ? face_first_[f + 1] : v_.size();
            for (size_t k = first + 1; k + 1 < last; ++k)
                mesh.indices.insert(mesh.indices.end(), {vertex[first], vertex[k], vertex[k + 1]});
        }
        return mesh;
    }

    std::string_view text_;
    ObjError& error_;
    char eol_;
    std::vector<float> positions_, uvs_, normals_;
    std::vector<int64_t> v_, vt_, vn_;  // per face corner, 0-based; negative: names nothing
    bool all_vt_ = true, all_vn_ = true;
    std::vector<uint32_t> face_first_;  // each face's first corner
    std::vector<int64_t> face_line_;    // 0-based
    std::vector<size_t> face_offset_;   // where its line starts
};

}  // namespace

std::optional<ObjMesh> parse_obj(std::string_view text, ObjError& error, int threads) {
    return Parser(text, error).run(threads);
}

}  // namespace fiiray
