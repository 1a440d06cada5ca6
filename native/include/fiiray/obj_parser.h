// Wavefront OBJ text to one indexed triangle mesh, in one pass over the bytes.
//
// Read: `v x y z [w ...]` (values past z, such as vertex colours, ignored), `vt u [v [w]]`,
// `vn x y z` and `f` with corners `v`, `v/vt`, `v//vn` or `v/vt/vn`; indices count from 1,
// negative ones back from the last of their kind defined before the face. Polygons are fanned
// into triangles. Every other statement (o, g, s, usemtl, mtllib, l, p, ...) and `#` comments
// are skipped. Spaces, tabs, VT, FF and CR separate values; lines end at LF (at CR in files
// without any LF).
//
// OBJ indexes positions, uvs and normals separately; a renderer wants one index per vertex, so
// unique (v, vt, vn) corners become vertices, numbered in order of first use — unless every
// corner already uses one number for all three and the counts agree (what most exporters
// write), when the file's arrays are kept as they are. An attribute is kept only if every
// corner has one.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fiiray {

struct ObjMesh {
    std::vector<float> positions;  // 3 per vertex
    std::vector<float> uvs;        // 2 per vertex, or empty
    std::vector<float> normals;    // 3 per vertex, or empty
    std::vector<uint32_t> indices;  // 3 per triangle
};

// What is wrong with a file: its 1-based line, and a message in which "{token}" and "{part}"
// stand for the offending text and the bad part of it (bytes as in the file, which the caller
// quotes as its language does); the message itself is ASCII.
struct ObjError {
    int64_t line = 0;
    std::string message;
    std::string token, part;
};

// Parses `text`; on a malformed file fills `error` (its first error) and returns nothing.
// Stretches of lines are parsed on `threads` threads (0: one per few MB, up to every core).
std::optional<ObjMesh> parse_obj(std::string_view text, ObjError& error, int threads = 0);

}  // namespace fiiray
