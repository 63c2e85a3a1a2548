// The node tree of an FBX file, binary (6.1 to 7.7, zlib-compressed arrays) or ASCII: what both
// encodings share before any meaning is given to it (io/fbx.cc does that). Public descriptions
// followed: Blender's "FBX binary file format specification" notes and the ASCII files the FBX SDK
// writes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace keyfit::detail {

// One property of a node: a number, a string (or raw bytes), or an array of numbers.
struct FbxProperty {
  enum class Kind { kNumber, kString, kArray };
  Kind kind = Kind::kNumber;
  bool integer = false;  // a number or array read as integers (binary Y C I L, i l b; ASCII digits)
  std::int64_t i = 0;    // the number, when integer
  double d = 0;          // the number (integers too)
  std::string s;         // a string: binary strings keep their bytes ("name\0\1Class")
  std::vector<double> numbers;         // an array (integers too)
  std::vector<std::int64_t> integers;  // an array of integers (KeyTime), when integer
};

struct FbxNode {
  std::string name;
  std::vector<FbxProperty> properties;
  std::vector<FbxNode> children;
  std::string where;  // "byte N" or "line N": for errors about this node
  // The first child called `name`, or nullptr.
  const FbxNode* Child(std::string_view child) const noexcept;
};

struct FbxDocument {
  int version = 0;  // 7400 for 7.4 ...
  bool binary = false;
  std::vector<FbxNode> nodes;  // the top-level nodes
  const FbxNode* Child(std::string_view name) const noexcept;
};

// Whether the bytes start as a binary FBX does ("Kaydara FBX Binary  \0").
bool IsBinaryFbx(std::string_view bytes) noexcept;

// Parses either encoding. Throws ParseError "path: byte N: what" (binary) or
// "path:line:column: what" (ASCII): a truncated file, a record whose end lies outside its parent,
// an unknown property type, an array whose zlib data does not inflate to its length, an ASCII
// node left open or a value that is not one.
FbxDocument ParseFbxDocument(std::string_view bytes, const std::string& path);

}  // namespace keyfit::detail
