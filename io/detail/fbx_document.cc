#include "io/detail/fbx_document.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "io/error.h"
#include "io/text.h"

namespace keyfit::detail {

namespace {

constexpr std::string_view kBinaryMagic("Kaydara FBX Binary  \0", 21);
constexpr int kMaxDepth = 64;  // far beyond any file's nesting; a bound for hostile input
// No zlib stream inflates by more than about 1032:1; a larger claimed length is not an array.
constexpr std::size_t kMaxInflation = 1100;

// ---- binary ----

class BinaryParser {
 public:
  BinaryParser(std::string_view bytes, const std::string& path) : b_(bytes), path_(path) {}

  FbxDocument Parse() {
    FbxDocument doc;
    doc.binary = true;
    if (b_.size() < 27 || !IsBinaryFbx(b_))
      Fail(std::min<std::size_t>(b_.size(), 27),
           "truncated header (a binary FBX starts with 27 bytes: \"Kaydara FBX Binary\", 0, 26, 0, "
           "its version)");
    doc.version = static_cast<int>(U32(23));
    wide_ = doc.version >= 7500;
    std::size_t pos = 27;
    for (;;) {
      FbxNode node;
      if (!Record(&pos, b_.size(), 0, &node)) break;
      doc.nodes.push_back(std::move(node));
    }
    return doc;
  }

 private:
  [[noreturn]] void Fail(std::size_t at, const std::string& what) const {
    throw ParseError(path_, 0, 0, "byte " + std::to_string(at) + ": " + what);
  }
  void Need(std::size_t at, std::size_t n, std::size_t end, const char* what) const {
    if (at > end || end - at < n) Fail(at, std::string("truncated ") + what);
  }
  std::uint32_t U32(std::size_t at) const {
    std::uint32_t v;
    std::memcpy(&v, b_.data() + at, 4);
    return v;
  }
  std::uint64_t U64(std::size_t at) const {
    std::uint64_t v;
    std::memcpy(&v, b_.data() + at, 8);
    return v;
  }
  template <typename T>
  T Get(std::size_t at) const {
    T v;
    std::memcpy(&v, b_.data() + at, sizeof(T));
    return v;
  }

  // Reads the record at *pos (which must end by `end`) into *node; false for the null record
  // that ends a list (or the end of the top level).
  bool Record(std::size_t* pos, std::size_t end, int depth, FbxNode* node) {
    const std::size_t start = *pos;
    const std::size_t head = wide_ ? 25 : 13;
    if (depth == 0 && end - start < head) return false;  // the footer follows the last record
    Need(start, head, end, "record header");
    const std::uint64_t record_end = wide_ ? U64(start) : U32(start);
    const std::uint64_t count = wide_ ? U64(start + 8) : U32(start + 4);
    const std::uint64_t list_length = wide_ ? U64(start + 16) : U32(start + 8);
    const std::size_t name_length = static_cast<unsigned char>(b_[start + head - 1]);
    if (record_end == 0) {
      *pos = start + head;
      return false;
    }
    if (depth > kMaxDepth) Fail(start, "nodes nested more than 64 deep");
    if (record_end <= start || record_end > end)
      Fail(start, "a record ends at byte " + std::to_string(record_end) + ", outside its parent (" +
                      std::to_string(start) + " to " + std::to_string(end) + ")");
    std::size_t p = start + head;
    Need(p, name_length, record_end, "record name");
    node->name.assign(b_.data() + p, name_length);
    node->where = "byte " + std::to_string(start);
    p += name_length;
    if (list_length > record_end - p)
      Fail(start, "node '" + node->name + "': its properties run past its end");
    const std::size_t list_end = p + static_cast<std::size_t>(list_length);
    if (count > list_length) Fail(start, "node '" + node->name + "': more properties than bytes");
    node->properties.resize(static_cast<std::size_t>(count));
    for (FbxProperty& prop : node->properties) Property(&p, list_end, node->name, &prop);
    if (p != list_end)
      Fail(p, "node '" + node->name + "': properties do not fill their declared length");
    while (p < record_end) {
      FbxNode child;
      if (!Record(&p, static_cast<std::size_t>(record_end), depth + 1, &child)) break;
      node->children.push_back(std::move(child));
    }
    if (p != record_end) Fail(p, "node '" + node->name + "': children do not fill the record");
    *pos = static_cast<std::size_t>(record_end);
    return true;
  }

  void Property(std::size_t* pos, std::size_t end, const std::string& node, FbxProperty* out) {
    std::size_t p = *pos;
    Need(p, 1, end, "property");
    const char type = b_[p++];
    auto number = [&](auto v, bool integer) {
      out->kind = FbxProperty::Kind::kNumber;
      out->integer = integer;
      out->d = static_cast<double>(v);
      if (integer) out->i = static_cast<std::int64_t>(v);
    };
    switch (type) {
      case 'Y':
        Need(p, 2, end, "int16");
        number(Get<std::int16_t>(p), true);
        p += 2;
        break;
      case 'C':
        Need(p, 1, end, "bool");
        number(static_cast<unsigned char>(b_[p]), true);  // a bool, or a char ('C', 'R')
        p += 1;
        break;
      case 'I':
        Need(p, 4, end, "int32");
        number(Get<std::int32_t>(p), true);
        p += 4;
        break;
      case 'F':
        Need(p, 4, end, "float");
        number(Get<float>(p), false);
        p += 4;
        break;
      case 'D':
        Need(p, 8, end, "double");
        number(Get<double>(p), false);
        p += 8;
        break;
      case 'L':
        Need(p, 8, end, "int64");
        number(Get<std::int64_t>(p), true);
        p += 8;
        break;
      case 'S':
      case 'R': {
        Need(p, 4, end, "string length");
        const std::uint32_t n = U32(p);
        p += 4;
        Need(p, n, end, "string");
        out->kind = FbxProperty::Kind::kString;
        out->s.assign(b_.data() + p, n);
        p += n;
        break;
      }
      case 'f':
      case 'd':
      case 'l':
      case 'i':
      case 'b':
        p = Array(p, end, type, node, out);
        break;
      default:
        Fail(p - 1,
             "node '" + node + "': unknown property type " +
                 (type >= 32 && type < 127 ? std::string("'") + type + "'"
                                           : std::to_string(static_cast<unsigned char>(type))));
    }
    *pos = p;
  }

  std::size_t Array(std::size_t p, std::size_t end, char type, const std::string& node,
                    FbxProperty* out) {
    const std::size_t at = p - 1;
    Need(p, 12, end, "array header");
    const std::uint32_t length = U32(p), encoding = U32(p + 4), stored = U32(p + 8);
    p += 12;
    Need(p, stored, end, "array data");
    const std::size_t size = type == 'd' || type == 'l' ? 8 : type == 'b' ? 1 : 4;
    const std::size_t bytes = static_cast<std::size_t>(length) * size;
    std::string raw;
    if (encoding == 0) {
      if (stored != bytes)
        Fail(at, "node '" + node + "': an array of " + std::to_string(length) + " holds " +
                     std::to_string(stored) + " bytes, not " + std::to_string(bytes));
      raw.assign(b_.data() + p, bytes);
    } else if (encoding == 1) {
      if (bytes > static_cast<std::size_t>(stored) * kMaxInflation + 64)
        Fail(at, "node '" + node + "': an array of " + std::to_string(length) +
                     " cannot come from " + std::to_string(stored) + " compressed bytes");
      raw.resize(bytes);
      uLongf got = static_cast<uLongf>(bytes);
      const int rc = uncompress(reinterpret_cast<Bytef*>(raw.data()), &got,
                                reinterpret_cast<const Bytef*>(b_.data() + p), stored);
      if (rc != Z_OK || got != bytes)
        Fail(at, "node '" + node + "': the zlib data of an array of " + std::to_string(length) +
                     " does not inflate to its length (" +
                     (rc == Z_OK ? std::to_string(got) + " bytes" : std::string(zError(rc))) + ")");
    } else {
      Fail(at, "node '" + node + "': unknown array encoding " + std::to_string(encoding));
    }
    out->kind = FbxProperty::Kind::kArray;
    out->integer = type == 'l' || type == 'i' || type == 'b';
    out->numbers.resize(length);
    if (out->integer) out->integers.resize(length);
    for (std::size_t k = 0; k < length; ++k) {
      const char* q = raw.data() + k * size;
      double v = 0;
      std::int64_t iv = 0;
      switch (type) {
        case 'f': {
          float f;
          std::memcpy(&f, q, 4);
          v = f;
          break;
        }
        case 'd':
          std::memcpy(&v, q, 8);
          break;
        case 'l':
          std::memcpy(&iv, q, 8);
          v = static_cast<double>(iv);
          break;
        case 'i': {
          std::int32_t i32;
          std::memcpy(&i32, q, 4);
          iv = i32;
          v = i32;
          break;
        }
        default:
          iv = static_cast<unsigned char>(*q);
          v = static_cast<double>(iv);
      }
      out->numbers[k] = v;
      if (out->integer) out->integers[k] = iv;
    }
    return p + stored;
  }

  std::string_view b_;
  const std::string& path_;
  bool wide_ = false;
};

// ---- ASCII ----

class AsciiParser {
 public:
  AsciiParser(std::string_view text, const std::string& path) : t_(text), path_(path) {}

  FbxDocument Parse() {
    FbxDocument doc;
    // "; FBX 7.7.0 project file"
    const std::size_t tag = t_.find("; FBX ");
    if (tag != std::string_view::npos && tag < 16) {
      int major = 0, minor = 0;
      std::size_t k = tag + 6;
      while (k < t_.size() && t_[k] >= '0' && t_[k] <= '9' && major < 100)
        major = major * 10 + (t_[k++] - '0');
      if (k < t_.size() && t_[k] == '.') ++k;
      while (k < t_.size() && t_[k] >= '0' && t_[k] <= '9' && minor < 100)
        minor = minor * 10 + (t_[k++] - '0');
      doc.version = major * 1000 + minor * 100;
    }
    for (;;) {
      SkipSpace(true);
      if (p_ >= t_.size()) break;
      if (t_[p_] == '}') Fail(p_, "a '}' closes no node");
      doc.nodes.push_back(Node(0));
    }
    if (const FbxNode* h = doc.Child("FBXHeaderExtension"))
      if (const FbxNode* v = h->Child("FBXVersion"))
        if (!v->properties.empty() && v->properties[0].integer)
          doc.version = static_cast<int>(v->properties[0].i);
    return doc;
  }

 private:
  [[noreturn]] void Fail(std::size_t at, const std::string& what) const {
    std::size_t line, column;
    LineColumn(t_, at, &line, &column);
    throw ParseError(path_, line, column, what);
  }
  std::string Where(std::size_t at) const {
    std::size_t line, column;
    LineColumn(t_, at, &line, &column);
    return "line " + std::to_string(line);
  }
  // Skips blanks and ';' comments; newlines too when `lines`.
  void SkipSpace(bool lines) {
    while (p_ < t_.size()) {
      const char c = t_[p_];
      if (c == ' ' || c == '\t' || c == '\r' || (lines && c == '\n')) {
        ++p_;
      } else if (c == ';' && lines) {
        while (p_ < t_.size() && t_[p_] != '\n') ++p_;
      } else {
        break;
      }
    }
  }
  static bool NameChar(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '|' || c == '-' || c == '.';
  }

  FbxNode Node(int depth) {
    if (depth > kMaxDepth) Fail(p_, "nodes nested more than 64 deep");
    FbxNode node;
    const std::size_t start = p_;
    node.where = Where(start);
    while (p_ < t_.size() && NameChar(t_[p_])) ++p_;
    if (p_ == start) Fail(p_, std::string("expected a node name, found '") + t_[p_] + "'");
    node.name.assign(t_.substr(start, p_ - start));
    if (p_ >= t_.size() || t_[p_] != ':') Fail(p_, "expected ':' after '" + node.name + "'");
    ++p_;
    // Properties: values separated by commas (a comma may end a line), up to '{' or the line's end.
    SkipSpace(false);
    if (p_ < t_.size() && (t_[p_] == '\n' || t_[p_] == ';')) {
      // FBX 6 writes a key's values on the line after "Key:": a line that starts with a number
      // continues the node (a node's name never starts with one).
      std::size_t q = p_;
      while (q < t_.size() && t_[q] == ';')
        while (q < t_.size() && t_[q] != '\n') ++q;
      while (q < t_.size() && (t_[q] == ' ' || t_[q] == '\t' || t_[q] == '\r' || t_[q] == '\n'))
        ++q;
      if (q < t_.size() && ((t_[q] >= '0' && t_[q] <= '9') || t_[q] == '-' || t_[q] == '+')) p_ = q;
    }
    bool more = p_ < t_.size() && t_[p_] != '\n' && t_[p_] != '{' && t_[p_] != '}' && t_[p_] != ';';
    while (more) {
      node.properties.push_back(Value(node.name, depth));
      SkipSpace(false);
      if (p_ < t_.size() && t_[p_] == ',') {
        ++p_;
        SkipSpace(true);
        continue;
      }
      more = false;
    }
    SkipSpace(false);
    if (p_ < t_.size() && t_[p_] == ';')  // a comment to the end of the line
      while (p_ < t_.size() && t_[p_] != '\n') ++p_;
    if (p_ < t_.size() && t_[p_] == '{') {
      ++p_;
      for (;;) {
        SkipSpace(true);
        if (p_ >= t_.size())
          Fail(start, "node '" + node.name + "' is never closed (no '}' before the end)");
        if (t_[p_] == '}') {
          ++p_;
          break;
        }
        node.children.push_back(Node(depth + 1));
      }
    }
    return node;
  }

  FbxProperty Value(const std::string& node, int depth) {
    FbxProperty v;
    if (p_ >= t_.size()) Fail(p_, "node '" + node + "': a value is missing at the end");
    const char c = t_[p_];
    if (c == '"') {
      const std::size_t close = t_.find('"', p_ + 1);
      if (close == std::string_view::npos ||
          t_.substr(p_, close - p_).find('\n') != std::string_view::npos)
        Fail(p_, "node '" + node + "': a string is never closed");
      v.kind = FbxProperty::Kind::kString;
      v.s.assign(t_.substr(p_ + 1, close - p_ - 1));
      p_ = close + 1;
      return v;
    }
    if (c == '*') {  // *N { a: values }
      const std::size_t at = p_++;
      FbxProperty n = Number(node);
      if (!n.integer || n.i < 0)
        Fail(at, "node '" + node + "': expected an array length after '*'");
      SkipSpace(true);
      if (p_ >= t_.size() || t_[p_] != '{') Fail(p_, "node '" + node + "': expected '{' after *N");
      ++p_;
      SkipSpace(true);
      v.kind = FbxProperty::Kind::kArray;
      v.integer = true;
      if (p_ < t_.size() && t_[p_] != '}') {
        FbxNode a = Node(depth + 1);
        if (a.name != "a")
          Fail(at, "node '" + node + "': an array holds 'a:', not '" + a.name + "'");
        for (const FbxProperty& e : a.properties) {
          if (e.kind != FbxProperty::Kind::kNumber)
            Fail(at, "node '" + node + "': an array holds numbers only");
          v.numbers.push_back(e.d);
          v.integer = v.integer && e.integer;
          if (v.integer) v.integers.push_back(e.i);
        }
        SkipSpace(true);
      }
      if (!v.integer) v.integers.clear();
      if (p_ >= t_.size() || t_[p_] != '}')
        Fail(at, "node '" + node + "': an array is never closed");
      ++p_;
      if (v.numbers.size() != static_cast<std::size_t>(n.i))
        Fail(at, "node '" + node + "': *" + std::to_string(n.i) + " declares " +
                     std::to_string(n.i) + " values and holds " + std::to_string(v.numbers.size()));
      return v;
    }
    if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.') return Number(node);
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {  // a bare word: Shading: T
      const std::size_t start = p_;
      while (p_ < t_.size() && NameChar(t_[p_])) ++p_;
      v.kind = FbxProperty::Kind::kString;
      v.s.assign(t_.substr(start, p_ - start));
      if (v.s == "T" || v.s == "Y") {
        v.kind = FbxProperty::Kind::kNumber;
        v.integer = true;
        v.i = 1;
        v.d = 1;
      } else if (v.s == "F" || v.s == "N") {
        v.kind = FbxProperty::Kind::kNumber;
        v.integer = true;
      }
      return v;
    }
    Fail(p_, "node '" + node + "': expected a value, found '" + std::string(1, c) + "'");
  }

  FbxProperty Number(const std::string& node) {
    const std::size_t start = p_;
    while (p_ < t_.size() && ((t_[p_] >= '0' && t_[p_] <= '9') || t_[p_] == '-' || t_[p_] == '+' ||
                              t_[p_] == '.' || t_[p_] == 'e' || t_[p_] == 'E'))
      ++p_;
    const std::string_view token = t_.substr(start, p_ - start);
    FbxProperty v;
    v.kind = FbxProperty::Kind::kNumber;
    if (token.find_first_of(".eE") == std::string_view::npos && !token.empty()) {
      // An integer, exactly (KTime needs all 64 bits).
      bool negative = token[0] == '-';
      std::size_t k = token[0] == '-' || token[0] == '+' ? 1 : 0;
      std::uint64_t u = 0;
      bool ok = k < token.size();
      for (; k < token.size() && ok; ++k) {
        if (token[k] < '0' || token[k] > '9' ||
            u > (std::numeric_limits<std::uint64_t>::max() - 9) / 10)
          ok = false;
        else
          u = u * 10 + static_cast<unsigned>(token[k] - '0');
      }
      if (ok && u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        v.integer = true;
        v.i = negative ? -static_cast<std::int64_t>(u) : static_cast<std::int64_t>(u);
        v.d = static_cast<double>(v.i);
        return v;
      }
    }
    std::string_view digits = token;
    if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
    if (!ParseDouble(digits, &v.d))
      Fail(start, "node '" + node + "': '" + std::string(token) + "' is not a number");
    return v;
  }

  std::string_view t_;
  const std::string& path_;
  std::size_t p_ = 0;
};

}  // namespace

const FbxNode* FbxNode::Child(std::string_view child) const noexcept {
  for (const FbxNode& c : children)
    if (c.name == child) return &c;
  return nullptr;
}

const FbxNode* FbxDocument::Child(std::string_view name) const noexcept {
  for (const FbxNode& c : nodes)
    if (c.name == name) return &c;
  return nullptr;
}

bool IsBinaryFbx(std::string_view bytes) noexcept { return bytes.substr(0, 21) == kBinaryMagic; }

FbxDocument ParseFbxDocument(std::string_view bytes, const std::string& path) {
  // A file cut inside the binary header is a binary file cut short.
  if (bytes.substr(0, 7) == "Kaydara") return BinaryParser(bytes, path).Parse();
  return AsciiParser(bytes, path).Parse();
}

}  // namespace keyfit::detail
