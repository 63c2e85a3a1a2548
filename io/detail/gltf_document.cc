#include "io/detail/gltf_document.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include "io/detail/meshopt.h"
#include "io/error.h"

namespace keyfit::detail {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;

// Extensions that may be required and still pass through untouched: they concern meshes,
// textures and materials, never the node transforms or the animation data keyfit rewrites.
constexpr const char* kMeshopt = "EXT_meshopt_compression";

const std::set<std::string> kPassThroughRequired = {
    "KHR_draco_mesh_compression", "KHR_mesh_quantization",
    "KHR_texture_basisu",         "EXT_texture_webp",
    "KHR_texture_transform",      "KHR_materials_unlit",
    "EXT_mesh_gpu_instancing",    "KHR_materials_pbrSpecularGlossiness"};

std::uint32_t U32(const std::string& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);  // glb is little-endian, as every target keyfit builds on
  return v;
}
void PutU32(std::string* b, std::uint32_t v) {
  char c[4];
  std::memcpy(c, &v, 4);
  b->append(c, 4);
}

int Base64Value(unsigned char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

// Decodes base64 (padding optional); false on a character outside the alphabet.
bool DecodeBase64(const std::string& text, std::size_t from, std::string* out) {
  std::uint32_t acc = 0;
  int bits = 0;
  for (std::size_t i = from; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '=') break;
    const int v = Base64Value(c);
    if (v < 0) return false;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out->push_back(static_cast<char>((acc >> bits) & 0xff));
    }
  }
  return true;
}

std::string PercentDecoded(const std::string& uri) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      out.push_back(static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(uri[i]);
    }
  }
  return out;
}

// Every top-level member keyfit indexes into must be an array of objects.
void CheckShape(const GltfDocument& d) {
  if (!d.json.is_object()) Fail(d, "the document", "not a JSON object");
  for (const char* key : {"accessors", "animations", "bufferViews", "buffers", "meshes", "nodes",
                          "scenes", "skins", "images", "materials", "textures", "cameras"}) {
    if (!d.json.contains(key)) continue;
    const json& a = d.json[key];
    if (!a.is_array()) Fail(d, key, "must be an array");
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!a[i].is_object())
        Fail(d, std::string(key) + "[" + std::to_string(i) + "]", "must be an object");
  }
  if (!d.json.contains("asset") || !d.json["asset"].is_object())
    Fail(d, "asset", "missing (every glTF has asset.version)");
  const std::string version = String(d, d.json["asset"], "version", "asset");
  if (version.empty() || version[0] != '2')
    Unsupported(d, "asset.version", "glTF " + version + " (keyfit reads glTF 2.x)");
  for (const char* key : {"extensionsUsed", "extensionsRequired"})
    if (d.json.contains(key) && !d.json[key].is_array()) Fail(d, key, "must be an array");
  if (d.json.contains("extensionsRequired"))
    for (const json& e : d.json["extensionsRequired"]) {
      const std::string name = e.is_string() ? e.get<std::string>() : e.dump();
      if (name == kMeshopt) continue;  // decoded as the file is read
      if (!kPassThroughRequired.count(name))
        Unsupported(d, "extensionsRequired",
                    "the extension " + name + " (keyfit cannot tell what it changes)");
    }
}

// Whether a buffer is EXT_meshopt_compression's fallback (its bytes are those its compressed views
// decode to).
bool MeshoptFallback(const json& buffer) {
  const auto e = buffer.find("extensions");
  if (e == buffer.end() || !e->is_object()) return false;
  const auto m = e->find(kMeshopt);
  return m != e->end() && m->is_object() && m->value("fallback", false) == true;
}

void ResolveBuffers(GltfDocument* d, const std::string* bin, const ResourceReader& read) {
  const json& buffers = Array(*d, "buffers");
  d->buffers.resize(buffers.size());
  std::vector<std::size_t> fallback;
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    const std::string where = "buffers[" + std::to_string(i) + "]";
    const json& b = buffers[i];
    const long long length = Integer(*d, b, "byteLength", -1, where, 1);
    if (length < 0) Fail(*d, where, "byteLength is missing");
    std::string data;
    if (!b.contains("uri") && MeshoptFallback(b) && (i != 0 || !bin)) {
      fallback.push_back(i);  // filled by its compressed views (DecodeMeshopt)
      continue;
    }
    if (!b.contains("uri")) {
      if (i != 0 || !bin) Fail(*d, where, "no uri (only a .glb's first buffer may have none)");
      data = *bin;
    } else {
      const std::string uri = String(*d, b, "uri", where);
      if (uri.rfind("data:", 0) == 0) {
        const std::size_t comma = uri.find(',');
        if (comma == std::string::npos || uri.find(";base64") > comma)
          Fail(*d, where, "a data: URI that is not base64");
        if (!DecodeBase64(uri, comma + 1, &data)) Fail(*d, where, "the data: URI is not base64");
      } else {
        try {
          data = read(PercentDecoded(uri));
        } catch (const IoError& e) {
          Fail(*d, where, "cannot read '" + uri + "': " + e.what());
        }
      }
    }
    if (data.size() < static_cast<std::size_t>(length))
      Fail(*d, where,
           "holds " + std::to_string(data.size()) + " bytes, byteLength says " +
               std::to_string(length));
    data.resize(static_cast<std::size_t>(length));
    d->buffers[i] = std::move(data);
  }
  // A fallback buffer's bytes come from views that meshoptimizer's codecs compress by at most
  // about 64 to 1: a length beyond that is refused before it is allocated.
  std::size_t stored = 0;
  for (const std::string& b : d->buffers) stored += b.size();
  for (std::size_t i : fallback) {
    const std::size_t length = static_cast<std::size_t>(buffers[i]["byteLength"].get<long long>());
    if (length > 128 * stored + 65536)
      Fail(*d, "buffers[" + std::to_string(i) + "]",
           "a fallback of " + std::to_string(length) + " bytes is more than the " +
               std::to_string(stored) + " compressed bytes can decode to");
    d->buffers[i].assign(length, '\0');
  }
}

// Every buffer view that EXT_meshopt_compression compresses, decoded into its place in its
// fallback buffer; the document then reads (and is written back) as if it never was compressed.
void DecodeMeshopt(GltfDocument* d) {
  json none = json::array();
  json& views = d->json.contains("bufferViews") ? d->json["bufferViews"] : none;
  d->compressed_view_bytes.assign(views.size(), 0);
  for (std::size_t i = 0; i < views.size(); ++i) {
    json& v = views[i];
    if (!v.contains("extensions") || !v["extensions"].is_object() ||
        !v["extensions"].contains(kMeshopt))
      continue;
    const std::string where = "bufferViews[" + std::to_string(i) + "].extensions." + kMeshopt;
    const json& e = v["extensions"][kMeshopt];
    if (!e.is_object()) Fail(*d, where, "must be an object");
    const long long buffer = Integer(*d, e, "buffer", -1, where);
    if (buffer < 0 || static_cast<std::size_t>(buffer) >= d->buffers.size())
      Fail(*d, where, "buffer " + std::to_string(buffer) + " does not exist");
    const std::string& from = d->buffers[static_cast<std::size_t>(buffer)];
    const std::size_t offset = static_cast<std::size_t>(Integer(*d, e, "byteOffset", 0, where));
    const std::size_t length = static_cast<std::size_t>(Integer(*d, e, "byteLength", -1, where));
    const std::size_t stride = static_cast<std::size_t>(Integer(*d, e, "byteStride", 0, where));
    const std::size_t count = static_cast<std::size_t>(Integer(*d, e, "count", 0, where));
    if (offset > from.size() || length > from.size() - offset)
      Fail(*d, where, "its bytes run past buffer " + std::to_string(buffer));
    const long long target = Integer(*d, v, "buffer", -1, "bufferViews[" + std::to_string(i) + "]");
    if (target < 0 || static_cast<std::size_t>(target) >= d->buffers.size() || target == buffer)
      Fail(*d, where, "the view's own buffer " + std::to_string(target) + " cannot hold it");
    std::string& to = d->buffers[static_cast<std::size_t>(target)];
    const std::size_t to_offset = static_cast<std::size_t>(v.value("byteOffset", 0LL));
    const std::size_t to_length = static_cast<std::size_t>(v.value("byteLength", 0LL));
    const std::string mode = String(*d, e, "mode", where);
    const std::string filter = e.contains("filter") ? String(*d, e, "filter", where) : "NONE";
    const std::string wrong = MeshoptCheck(mode, filter, count, stride);
    if (!wrong.empty()) Fail(*d, where, wrong);
    if (stride == 0 || count > to_length / stride || to_offset > to.size() ||
        to_length > to.size() - to_offset)
      Fail(*d, where,
           std::to_string(count) + " elements of " + std::to_string(stride) +
               " bytes do not fit the view's " + std::to_string(to_length) + " bytes");
    std::string decoded(count * stride, '\0');
    const std::string error =
        MeshoptDecode(mode, filter, reinterpret_cast<const unsigned char*>(from.data()) + offset,
                      length, count, stride, reinterpret_cast<unsigned char*>(decoded.data()));
    if (!error.empty()) Fail(*d, where, error);
    std::copy(decoded.begin(), decoded.end(), to.begin() + static_cast<long>(to_offset));
    d->compressed_view_bytes[i] = length;
    v["extensions"].erase(kMeshopt);
    if (v["extensions"].empty()) v.erase("extensions");
  }
  if (d->json.contains("buffers"))
    for (json& b : d->json["buffers"])
      if (MeshoptFallback(b)) {
        b["extensions"].erase(kMeshopt);
        if (b["extensions"].empty()) b.erase("extensions");
      }
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (!d->json.contains(key)) continue;
    json kept = json::array();
    for (const json& x : d->json[key])
      if (!(x.is_string() && x.get<std::string>() == kMeshopt)) kept.push_back(x);
    if (kept.empty())
      d->json.erase(key);
    else
      d->json[key] = std::move(kept);
  }
}

std::size_t ComponentSize(long long type) {
  switch (type) {
    case 5120:
    case 5121:
      return 1;
    case 5122:
    case 5123:
      return 2;
    case 5125:
    case 5126:
      return 4;
    default:
      return 0;
  }
}

std::size_t Components(const std::string& type) {
  static const std::pair<const char*, std::size_t> kTypes[] = {
      {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT2", 4}, {"MAT3", 9}, {"MAT4", 16}};
  for (const auto& [name, n] : kTypes)
    if (type == name) return n;
  return 0;
}

// One component at p, as a double (normalized per the specification when `normalized`).
double Component(const unsigned char* p, long long type, bool normalized) {
  switch (type) {
    case 5126: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case 5120: {
      std::int8_t s;
      std::memcpy(&s, p, 1);
      return normalized ? std::max(s / 127.0, -1.0) : s;
    }
    case 5121:
      return normalized ? *p / 255.0 : *p;
    case 5122: {
      std::int16_t s;
      std::memcpy(&s, p, 2);
      return normalized ? std::max(s / 32767.0, -1.0) : s;
    }
    case 5123: {
      std::uint16_t s;
      std::memcpy(&s, p, 2);
      return normalized ? s / 65535.0 : s;
    }
    default: {
      std::uint32_t s;
      std::memcpy(&s, p, 4);
      return s;
    }
  }
}

// The bytes [offset, offset + need) of buffer view `view`, checked against it and its buffer.
const unsigned char* ViewBytes(const GltfDocument& d, long long view, std::size_t offset,
                               std::size_t need, const std::string& where, std::size_t* stride) {
  const json& views = Array(d, "bufferViews");
  if (view < 0 || static_cast<std::size_t>(view) >= views.size())
    Fail(d, where, "buffer view " + std::to_string(view) + " does not exist");
  const std::string vwhere = "bufferViews[" + std::to_string(view) + "]";
  const json& v = views[static_cast<std::size_t>(view)];
  const long long buffer = Integer(d, v, "buffer", -1, vwhere);
  if (buffer < 0 || static_cast<std::size_t>(buffer) >= d.buffers.size())
    Fail(d, vwhere, "buffer " + std::to_string(buffer) + " does not exist");
  const std::size_t view_offset = static_cast<std::size_t>(Integer(d, v, "byteOffset", 0, vwhere));
  const std::size_t view_length =
      static_cast<std::size_t>(Integer(d, v, "byteLength", 0, vwhere, 1));
  if (stride) *stride = static_cast<std::size_t>(Integer(d, v, "byteStride", 0, vwhere, 0, 252));
  const std::string& data = d.buffers[static_cast<std::size_t>(buffer)];
  if (view_offset > data.size() || view_length > data.size() - view_offset)
    Fail(d, vwhere,
         "bytes " + std::to_string(view_offset) + " to " +
             std::to_string(view_offset + view_length) + " run past its buffer (" +
             std::to_string(data.size()) + " bytes)");
  if (offset > view_length || need > view_length - offset)
    Fail(d, where,
         "reads bytes " + std::to_string(offset) + " to " + std::to_string(offset + need) +
             " of buffer view " + std::to_string(view) + " (" + std::to_string(view_length) +
             " bytes)");
  return reinterpret_cast<const unsigned char*>(data.data()) + view_offset + offset;
}

}  // namespace

void Fail(const GltfDocument& d, const std::string& where, const std::string& what) {
  throw ParseError(d.path, 0, 0, where + ": " + what);
}

void Unsupported(const GltfDocument& d, const std::string& where, const std::string& what) {
  throw UnsupportedError(d.path + ": " + where + ": unsupported: " + what);
}

const json& Array(const GltfDocument& d, const char* key) {
  static const json kEmpty = json::array();
  const auto it = d.json.find(key);
  return it == d.json.end() ? kEmpty : *it;
}

long long Integer(const GltfDocument& d, const json& o, const char* key, long long fallback,
                  const std::string& where, long long lo, long long hi) {
  const auto it = o.find(key);
  if (it == o.end()) return fallback;
  long long v = 0;
  if (it->is_number_integer()) {
    v = it->get<long long>();
  } else if (it->is_number_float() && std::floor(it->get<double>()) == it->get<double>() &&
             std::fabs(it->get<double>()) < 9e15) {
    v = static_cast<long long>(it->get<double>());
  } else {
    Fail(d, where, std::string(key) + " must be a whole number, got " + it->dump());
  }
  if (v < lo || v > hi)
    Fail(d, where,
         std::string(key) + " is " + std::to_string(v) + ", outside " + std::to_string(lo) +
             " to " + std::to_string(hi));
  return v;
}

double Number(const GltfDocument& d, const json& o, const char* key, double fallback,
              const std::string& where) {
  const auto it = o.find(key);
  if (it == o.end()) return fallback;
  if (!it->is_number() || !std::isfinite(it->get<double>()))
    Fail(d, where, std::string(key) + " must be a finite number, got " + it->dump());
  return it->get<double>();
}

std::string String(const GltfDocument& d, const json& o, const char* key,
                   const std::string& where) {
  const auto it = o.find(key);
  if (it == o.end()) return "";
  if (!it->is_string()) Fail(d, where, std::string(key) + " must be a string, got " + it->dump());
  return it->get<std::string>();
}

GltfDocument ParseGltfDocument(const std::string& bytes, const std::string& path,
                               const ResourceReader& read) {
  GltfDocument d;
  d.path = path;
  std::string text, bin;
  bool has_bin = false;
  if (bytes.size() >= 4 && U32(bytes, 0) == kGlbMagic) {
    if (bytes.size() < 20) Fail(d, "glb", "the header and first chunk need 20 bytes");
    if (U32(bytes, 4) != 2)
      Unsupported(d, "glb", "container version " + std::to_string(U32(bytes, 4)));
    const std::size_t length = U32(bytes, 8);
    if (length > bytes.size())
      Fail(d, "glb",
           "the header says " + std::to_string(length) + " bytes, the file has " +
               std::to_string(bytes.size()));
    std::size_t at = 12;
    for (int chunk = 0; at + 8 <= length; ++chunk) {
      const std::size_t size = U32(bytes, at), type = U32(bytes, at + 4);
      if (size > length - at - 8)
        Fail(d, "glb chunk " + std::to_string(chunk),
             std::to_string(size) + " bytes run past the end of the file");
      if (chunk == 0 && type != kChunkJson) Fail(d, "glb", "the first chunk is not JSON");
      if (chunk == 0) text = bytes.substr(at + 8, size);
      if (chunk == 1 && type == kChunkBin) bin = bytes.substr(at + 8, size), has_bin = true;
      at += 8 + size;
    }
    if (text.empty()) Fail(d, "glb", "no JSON chunk");
  } else {
    text = bytes;
  }
  try {
    d.json = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number beyond a double's range
    throw ParseError(path, 0, 0, std::string("JSON: ") + e.what());
  }
  try {
    CheckShape(d);
    ResolveBuffers(&d, has_bin ? &bin : nullptr, read);
    DecodeMeshopt(&d);
  } catch (const json::exception& e) {
    throw ParseError(path, 0, 0, std::string("a member of the wrong JSON type: ") + e.what());
  }
  return d;
}

GltfDocument ReadGltfDocument(const std::string& path) {
  auto slurp = [](const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw IoError(file + ": cannot open the file");
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw IoError(file + ": cannot read the file");
    return bytes;
  };
  const std::string bytes = slurp(path);
  const fs::path dir = fs::path(path).parent_path();
  return ParseGltfDocument(bytes, path, [&](const std::string& uri) {
    if (uri.find("://") != std::string::npos)
      throw IoError("keyfit reads no URL (only files beside the glTF)");
    return slurp((dir / uri).string());
  });
}

std::vector<double> ReadAccessor(const GltfDocument& d, long long index, AccessorType type,
                                 bool allow_normalized, const std::string& where,
                                 std::size_t* count) {
  const json& accessors = Array(d, "accessors");
  if (index < 0 || static_cast<std::size_t>(index) >= accessors.size())
    Fail(d, where, "accessor " + std::to_string(index) + " does not exist");
  const std::string at = where + ": accessor " + std::to_string(index);
  const json& a = accessors[static_cast<std::size_t>(index)];
  const std::string type_name = String(d, a, "type", at);
  static constexpr std::array<const char*, 4> kNames = {"SCALAR", "VEC3", "VEC4", "MAT4"};
  const char* expected = kNames[static_cast<std::size_t>(type)];
  if (type_name != expected) Fail(d, at, "type " + type_name + ", " + expected + " expected");
  const long long ct = Integer(d, a, "componentType", -1, at);
  const bool normalized = a.value("normalized", false);
  const std::size_t size = ComponentSize(ct);
  if (size == 0) Fail(d, at, "componentType " + std::to_string(ct) + " is not one of glTF's");
  if (ct != 5126 && !(allow_normalized && normalized && ct != 5125))
    Fail(d, at,
         "componentType " + std::to_string(ct) +
             (allow_normalized ? ": float or a normalized integer expected" : ": float expected"));
  const std::size_t n = Components(type_name);
  const long long elements = Integer(d, a, "count", -1, at, 1);
  if (elements < 1) Fail(d, at, "count is missing");
  *count = static_cast<std::size_t>(elements);
  const std::size_t element = n * size;
  std::vector<double> out;
  // A count the buffers cannot hold is refused before anything is allocated for it.
  std::size_t total = 0;
  for (const std::string& b : d.buffers) total += b.size();
  if (a.contains("bufferView") && *count > total / element + 1)
    Fail(d, at, "count " + std::to_string(*count) + " is more than its buffers hold");
  if (!a.contains("bufferView") && !a.contains("sparse"))
    Fail(d, at, "no bufferView and no sparse values: nothing to read");
  if (*count > (std::size_t{1} << 28)) Fail(d, at, "count is more than keyfit reads (2^28)");
  out.assign(*count * n, 0.0);
  if (a.contains("bufferView")) {
    const std::size_t offset = static_cast<std::size_t>(Integer(d, a, "byteOffset", 0, at));
    std::size_t stride = 0;
    // First the view's stride, then the span of bytes the elements need.
    ViewBytes(d, Integer(d, a, "bufferView", -1, at), 0, 0, at, &stride);
    if (stride == 0) stride = element;
    if (stride < element) Fail(d, at, "byteStride is smaller than an element");
    const std::size_t need = (*count - 1) * stride + element;
    const unsigned char* base =
        ViewBytes(d, Integer(d, a, "bufferView", -1, at), offset, need, at, nullptr);
    for (std::size_t i = 0; i < *count; ++i)
      for (std::size_t c = 0; c < n; ++c)
        out[i * n + c] = Component(base + i * stride + c * size, ct, normalized);
  }
  if (a.contains("sparse")) {
    const std::string sw = at + ".sparse";
    const json& s = a["sparse"];
    if (!s.is_object()) Fail(d, sw, "must be an object");
    const std::size_t k = static_cast<std::size_t>(Integer(d, s, "count", -1, sw, 1));
    if (!s.contains("indices") || !s.contains("values") || !s["indices"].is_object() ||
        !s["values"].is_object())
      Fail(d, sw, "needs indices and values");
    const json& idx = s["indices"];
    const json& val = s["values"];
    const long long ict = Integer(d, idx, "componentType", -1, sw + ".indices");
    if (ict != 5121 && ict != 5123 && ict != 5125)
      Fail(d, sw + ".indices", "componentType " + std::to_string(ict) + ": unsigned expected");
    const unsigned char* ip =
        ViewBytes(d, Integer(d, idx, "bufferView", -1, sw + ".indices"),
                  static_cast<std::size_t>(Integer(d, idx, "byteOffset", 0, sw + ".indices")),
                  k * ComponentSize(ict), sw + ".indices", nullptr);
    const unsigned char* vp =
        ViewBytes(d, Integer(d, val, "bufferView", -1, sw + ".values"),
                  static_cast<std::size_t>(Integer(d, val, "byteOffset", 0, sw + ".values")),
                  k * element, sw + ".values", nullptr);
    for (std::size_t i = 0; i < k; ++i) {
      const double e = Component(ip + i * ComponentSize(ict), ict, false);
      if (!(e >= 0 && e < static_cast<double>(*count)))
        Fail(d, sw, "index " + std::to_string(e) + " outside the accessor");
      for (std::size_t c = 0; c < n; ++c)
        out[static_cast<std::size_t>(e) * n + c] =
            Component(vp + i * element + c * size, ct, normalized);
    }
  }
  for (std::size_t i = 0; i < out.size(); ++i)
    if (!std::isfinite(out[i])) Fail(d, at, "element " + std::to_string(i / n) + " is not finite");
  return out;
}

std::size_t AccessorBytes(const GltfDocument& d, long long index) {
  const json& accessors = Array(d, "accessors");
  if (index < 0 || static_cast<std::size_t>(index) >= accessors.size()) return 0;
  const json& a = accessors[static_cast<std::size_t>(index)];
  const auto type = a.find("type");
  const auto ct = a.find("componentType");
  const auto count = a.find("count");
  if (type == a.end() || !type->is_string() || ct == a.end() || !ct->is_number_integer() ||
      count == a.end() || !count->is_number_integer())
    return 0;
  const std::size_t bytes = count->get<std::size_t>() * Components(type->get<std::string>()) *
                            ComponentSize(ct->get<long long>());
  // In a view that was compressed: its share of the compressed bytes.
  const auto view = a.find("bufferView");
  if (view == a.end() || !view->is_number_integer() || view->get<long long>() < 0 ||
      view->get<std::size_t>() >= d.compressed_view_bytes.size() ||
      d.compressed_view_bytes[view->get<std::size_t>()] == 0)
    return bytes;
  const json& v = Array(d, "bufferViews")[view->get<std::size_t>()];
  const double length = std::max<double>(1, v.value("byteLength", 1.0));
  return static_cast<std::size_t>(
      std::ceil(static_cast<double>(d.compressed_view_bytes[view->get<std::size_t>()]) *
                std::min(1.0, static_cast<double>(bytes) / length)));
}

std::string SerializeGlb(const json& doc, const std::string& bin) {
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');
  std::string padded = bin;
  while (padded.size() % 4) padded.push_back('\0');
  std::string out;
  PutU32(&out, kGlbMagic);
  PutU32(&out, 2);
  PutU32(&out,
         static_cast<std::uint32_t>(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + padded.size())));
  PutU32(&out, static_cast<std::uint32_t>(text.size()));
  PutU32(&out, kChunkJson);
  out += text;
  if (!bin.empty()) {
    PutU32(&out, static_cast<std::uint32_t>(padded.size()));
    PutU32(&out, kChunkBin);
    out += padded;
  }
  return out;
}

std::string SerializeGltf(const json& doc) { return doc.dump(1) + "\n"; }

std::string DataUri(const std::string& bytes) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out = "data:application/octet-stream;base64,";
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (static_cast<unsigned char>(bytes[i]) << 16) |
                            (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                            static_cast<unsigned char>(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out.push_back(kAlphabet[(v >> s) & 63]);
  }
  if (i < bytes.size()) {
    std::uint32_t v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace keyfit::detail
