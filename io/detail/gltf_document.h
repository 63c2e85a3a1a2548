// A glTF file as its JSON and the bytes of its buffers: what keyfit reads from any glTF and writes
// back with only its animations changed. Nothing is decoded that keyfit does not use (meshes,
// images, extensions pass through as JSON and bytes), so a valid file keyfit reads is written
// back valid. Private to io/: the public model is io/gltf.h.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace keyfit::detail {

struct GltfDocument {
  nlohmann::json json;               // the whole document, as read
  std::vector<std::string> buffers;  // each buffer's bytes (the .glb BIN chunk, data: or a file)
  std::string path;                  // what errors name
  // Per buffer view, the bytes it took compressed (EXT_meshopt_compression, decoded as the file
  // is read: the document no longer has the extension); 0 for a view that was not.
  std::vector<std::size_t> compressed_view_bytes;
};

// Throws ParseError "path: where: what" (a malformed file).
[[noreturn]] void Fail(const GltfDocument& d, const std::string& where, const std::string& what);
// Throws UnsupportedError "path: where: unsupported: what" (valid, but not what keyfit carries).
[[noreturn]] void Unsupported(const GltfDocument& d, const std::string& where,
                              const std::string& what);

// The bytes of an external resource named by a relative URI (already percent-decoded); throws
// IoError when it cannot be read.
using ResourceReader = std::function<std::string(const std::string& uri)>;

// Parses .glb (magic "glTF") or .gltf bytes and resolves every buffer (the BIN chunk, data: URIs,
// files through `read`). Checks the document's shape where keyfit relies on it: arrays are
// arrays, objects objects; asset.version "2.x"; extensionsRequired all known to pass through.
// EXT_meshopt_compression's views are decoded into their fallback buffers and the extension
// removed from the document.
GltfDocument ParseGltfDocument(const std::string& bytes, const std::string& path,
                               const ResourceReader& read);
// Reads a file, with external resources beside it.
GltfDocument ReadGltfDocument(const std::string& path);

// The array document[key] (empty when absent).
const nlohmann::json& Array(const GltfDocument& d, const char* key);
// An integer member of `o` (fallback when absent); fails unless it is an integer in [lo, hi].
long long Integer(const GltfDocument& d, const nlohmann::json& o, const char* key,
                  long long fallback, const std::string& where, long long lo = 0,
                  long long hi = (1LL << 53));
// A number member (fallback when absent); fails unless finite.
double Number(const GltfDocument& d, const nlohmann::json& o, const char* key, double fallback,
              const std::string& where);
// A string member ("" when absent); fails unless a string.
std::string String(const GltfDocument& d, const nlohmann::json& o, const char* key,
                   const std::string& where);

enum class AccessorType { kScalar, kVec3, kVec4, kMat4 };

// Accessor `index` as doubles, `components` of its type per element, element after element.
// Float, or (allow_normalized) normalized integers mapped as the specification says; byteStride
// and sparse accessors honoured; no bufferView means zeros. Fails naming `where` and the accessor
// for anything out of range or of the wrong type. *count receives the element count.
std::vector<double> ReadAccessor(const GltfDocument& d, long long index, AccessorType type,
                                 bool allow_normalized, const std::string& where,
                                 std::size_t* count);
// The bytes of an accessor as the file stores them (its elements' size, component type), for
// counting: 0 when it is not a valid index.
std::size_t AccessorBytes(const GltfDocument& d, long long index);

// A .glb of `json` (serialized compactly) and `bin` (the BIN chunk; none when empty).
std::string SerializeGlb(const nlohmann::json& json, const std::string& bin);
// `json` as .gltf text.
std::string SerializeGltf(const nlohmann::json& json);
// bytes as a data: URI (application/octet-stream, base64).
std::string DataUri(const std::string& bytes);

}  // namespace keyfit::detail
