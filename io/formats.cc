#include "io/formats.h"

#include <algorithm>
#include <cctype>
#include <fstream>

namespace keyfit {
namespace {

constexpr FormatInfo kFormats[] = {
    {FileFormat::kBvh, "bvh", "BVH"},
    {FileFormat::kCsv, "csv", "CSV"},
    {FileFormat::kAmc, "amc", "ASF/AMC"},
    {FileFormat::kGltf, "gltf", "glTF"},
    {FileFormat::kC3d, "c3d", "C3D"},
    {FileFormat::kAsf, "asf", "ASF"},
    {FileFormat::kKeyFile, "keyfit", "keyfit keyframe file"},
    {FileFormat::kFbx, "fbx", "FBX"},
    {FileFormat::kUnknown, "", "unknown"},
};

struct Extension {
  const char* text;
  FileFormat format;
};
constexpr Extension kExtensions[] = {
    {".bvh", FileFormat::kBvh},  {".csv", FileFormat::kCsv},      {".amc", FileFormat::kAmc},
    {".glb", FileFormat::kGltf}, {".gltf", FileFormat::kGltf},    {".c3d", FileFormat::kC3d},
    {".asf", FileFormat::kAsf},  {".json", FileFormat::kKeyFile}, {".fbx", FileFormat::kFbx},
};

// The format a file's first bytes say; kUnknown when they say none keyfit knows.
FileFormat Sniff(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return FileFormat::kUnknown;
  char head[512] = {};
  in.read(head, sizeof head);
  const std::string_view bytes(head, static_cast<std::size_t>(in.gcount()));
  if (bytes.substr(0, 4) == "glTF") return FileFormat::kGltf;
  if (bytes.substr(0, 18) == "Kaydara FBX Binary" || bytes.substr(0, 6) == "; FBX ")
    return FileFormat::kFbx;
  if (bytes.size() >= 512 && static_cast<unsigned char>(bytes[1]) == 0x50) return FileFormat::kC3d;
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
  const std::string_view text = bytes.substr(i);
  if (text.substr(0, 9) == "HIERARCHY") return FileFormat::kBvh;
  if (text.substr(0, 1) == "{")
    return text.find("\"keyfit\"") != std::string_view::npos ? FileFormat::kKeyFile
                                                             : FileFormat::kGltf;
  return FileFormat::kCsv;
}

}  // namespace

const FormatInfo& InfoOf(FileFormat format) noexcept {
  for (const FormatInfo& f : kFormats)
    if (f.format == format) return f;
  return kFormats[sizeof kFormats / sizeof kFormats[0] - 1];
}

FileFormat FormatOfKey(std::string_view key) noexcept {
  for (const FormatInfo& f : kFormats)
    if (!f.key.empty() && f.key == key) return f.format;
  return FileFormat::kUnknown;
}

bool HasExtension(const std::string& path, const std::string& extension) {
  if (path.size() < extension.size()) return false;
  std::string tail = path.substr(path.size() - extension.size());
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return tail == extension;
}

FileFormat FormatOf(const std::string& path) {
  for (const Extension& e : kExtensions)
    if (HasExtension(path, e.text)) return e.format;
  return Sniff(path);
}

bool IsGltfPath(const std::string& path) { return FormatOf(path) == FileFormat::kGltf; }
bool IsBvhPath(const std::string& path) { return FormatOf(path) == FileFormat::kBvh; }
bool IsKeyFilePath(const std::string& path) { return FormatOf(path) == FileFormat::kKeyFile; }
bool IsAsfPath(const std::string& path) { return FormatOf(path) == FileFormat::kAsf; }

}  // namespace keyfit
