// The formats keyfit reads and writes, and the one place a path is mapped to one: by its
// extension, or, where the extension says nothing keyfit knows, by the file's first bytes.
#pragma once

#include <string>
#include <string_view>

namespace keyfit {

enum class FileFormat {
  kBvh,      // .bvh
  kCsv,      // .csv (and any text of columns not otherwise known)
  kAmc,      // .amc: an ASF skeleton's motion
  kGltf,     // .glb, .gltf
  kC3d,      // .c3d
  kAsf,      // .asf: a skeleton
  kKeyFile,  // .json: keyfit's keyframe file (.keys.json)
  kFbx,      // .fbx: binary or ASCII
  kUnknown,
};

struct FormatInfo {
  FileFormat format;
  std::string_view key;   // as the keyframe file records a source: "bvh", "csv", "amc", ...
  std::string_view name;  // for people: "BVH", "ASF/AMC", "glTF", "keyfit keyframe file", ...
};
const FormatInfo& InfoOf(FileFormat format) noexcept;
// The format whose key is `key`; kUnknown for none.
FileFormat FormatOfKey(std::string_view key) noexcept;

// The format of `path`: its extension (any case), else its first bytes when the file exists
// ("glTF": a .glb; "Kaydara FBX Binary" or "; FBX": an FBX; byte 2 of 80: a C3D; "HIERARCHY": a
// BVH; a JSON object whose "format" is "keyfit": a keyframe file; "{": a glTF's JSON), else kCsv
// for a file of text and kUnknown for one that does not exist.
FileFormat FormatOf(const std::string& path);

// Whether `path` ends in `extension` (".bvh"), ignoring case.
bool HasExtension(const std::string& path, const std::string& extension);
// FormatOf(path) is each of these.
bool IsGltfPath(const std::string& path);
bool IsBvhPath(const std::string& path);
bool IsKeyFilePath(const std::string& path);
bool IsAsfPath(const std::string& path);

}  // namespace keyfit
