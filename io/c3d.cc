#include "io/c3d.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <set>

#include "fit/error.h"
#include "fit/units.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/text.h"

namespace keyfit {
namespace {

constexpr std::size_t kBlock = 512;

// Reads words and floats of one processor type, with every access bounds-checked.
class Bytes {
 public:
  Bytes(std::string_view b, const std::string& path) : b_(b), path_(path) {}

  [[noreturn]] void Fail(std::size_t at, const std::string& what) const {
    throw ParseError(path_, 0, 0, fmt::format("byte {}: {}", at, what));
  }
  void Need(std::size_t at, std::size_t n, const char* what) const {
    if (at > b_.size() || n > b_.size() - at)
      Fail(at, fmt::format("{} ({} bytes) runs past the end of the file ({} bytes)", what, n,
                           b_.size()));
  }
  std::size_t size() const noexcept { return b_.size(); }
  std::uint8_t U8(std::size_t at) const { return static_cast<std::uint8_t>(b_[at]); }
  std::int8_t I8(std::size_t at) const { return static_cast<std::int8_t>(b_[at]); }
  std::uint16_t U16(std::size_t at) const {
    return sgi ? static_cast<std::uint16_t>(U8(at) << 8 | U8(at + 1))
               : static_cast<std::uint16_t>(U8(at + 1) << 8 | U8(at));
  }
  std::int16_t I16(std::size_t at) const { return static_cast<std::int16_t>(U16(at)); }
  float F32(std::size_t at) const {
    std::uint8_t v[4];
    if (sgi) {
      v[0] = U8(at + 3), v[1] = U8(at + 2), v[2] = U8(at + 1), v[3] = U8(at);
    } else if (dec) {  // VAX F_floating: its 16-bit words swapped, exponent bias 129
      if ((U8(at + 1) & 0x7f) == 0 && (U8(at) & 0x80) == 0) return 0.0f;  // exponent 0: zero
      v[0] = U8(at + 2), v[1] = U8(at + 3), v[2] = U8(at), v[3] = U8(at + 1);
    } else {
      v[0] = U8(at), v[1] = U8(at + 1), v[2] = U8(at + 2), v[3] = U8(at + 3);
    }
    float f;
    std::memcpy(&f, v, 4);
    return dec ? f / 4 : f;
  }
  std::string_view Text(std::size_t at, std::size_t n) const { return b_.substr(at, n); }

  bool sgi = false, dec = false;

 private:
  std::string_view b_;
  const std::string& path_;
};

struct Parameter {
  int type = 0;                   // -1 char, 1 byte, 2 int16, 4 float
  std::vector<std::size_t> dims;  // as stored
  std::size_t data = 0;           // byte offset of the data
  std::size_t count() const {
    std::size_t n = 1;
    for (std::size_t d : dims) n *= d;
    return n;
  }
};

std::string Upper(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return out;
}

std::string Trim(std::string_view s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.remove_suffix(1);
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  return std::string(s);
}

class Parameters {
 public:
  const Parameter* Find(const std::string& key) const {
    const auto it = map_.find(key);
    return it == map_.end() ? nullptr : &it->second;
  }
  void Add(std::string key, Parameter p) { map_.emplace(std::move(key), std::move(p)); }

 private:
  std::map<std::string, Parameter> map_;
};

// The first number of a numeric parameter (int16 read unsigned when `unsigned16`).
bool Number(const Bytes& b, const Parameter* p, double* out, bool unsigned16 = false) {
  if (!p || p->count() == 0) return false;
  switch (p->type) {
    case 1:
      *out = b.U8(p->data);
      return true;
    case 2:
      *out = unsigned16 ? b.U16(p->data) : b.I16(p->data);
      return true;
    case 4:
      *out = b.F32(p->data);
      return true;
    default:
      return false;
  }
}

// The first number of a count parameter (USED, DATA_START, FRAMES: int16 read unsigned, or a
// float), when it is a whole number from 0 to 2^31 (any other float is as if absent).
bool Count(const Bytes& b, const Parameter* p, std::size_t* out) {
  double v;
  if (!Number(b, p, &v, true) || !(v >= 0 && v <= 2147483648.0) || v != std::floor(v)) return false;
  *out = static_cast<std::size_t>(v);
  return true;
}

// A char parameter as strings: dims [length, count] (one string for one dimension).
std::vector<std::string> Strings(const Bytes& b, const Parameter* p) {
  std::vector<std::string> out;
  if (!p || p->type != -1 || p->dims.empty()) return out;
  const std::size_t len = p->dims[0];
  const std::size_t count = p->dims.size() == 1 ? 1 : p->count() / std::max<std::size_t>(len, 1);
  for (std::size_t i = 0; i < count && len > 0; ++i)
    out.push_back(Trim(b.Text(p->data + i * len, len)));
  return out;
}

// The records from `start` up to the end marker, none past `end`; *reached: the end of the last
// byte read.
Parameters ReadParameters(const Bytes& b, std::size_t start, std::size_t end,
                          std::vector<std::string>* repairs, std::size_t* reached) {
  Parameters params;
  *reached = start + 4;
  std::map<int, std::string> groups;
  std::vector<std::pair<int, std::pair<std::string, Parameter>>> pending;
  std::size_t at = start + 4;
  while (true) {
    if (at + 2 > end) {
      repairs->push_back("the parameter section ends without an end marker");
      break;
    }
    const int name_len = std::abs(static_cast<int>(b.I8(at)));
    const int id = b.I8(at + 1);
    if (name_len == 0 || id == 0) break;  // the end
    const std::size_t name_at = at + 2;
    if (name_at + name_len + 2 > end)
      b.Fail(at, "a parameter record runs past the parameter section");
    const std::string name = Upper(Trim(b.Text(name_at, name_len)));
    const std::size_t offset_at = name_at + name_len;
    const int offset = b.I16(offset_at);
    const std::size_t body = offset_at + 2;
    if (id < 0) {
      groups[-id] = name;
    } else {
      Parameter p;
      b.Need(body, 2, "a parameter's type and dimensions");
      if (body + 2 > end) b.Fail(body, "a parameter record runs past the parameter section");
      p.type = b.I8(body);
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4)
        b.Fail(body, fmt::format("parameter '{}': unknown data type {}", name, p.type));
      const std::size_t ndims = b.U8(body + 1);
      if (body + 2 + ndims > end) b.Fail(body, "a parameter's dimensions run past the section");
      for (std::size_t d = 0; d < ndims; ++d) p.dims.push_back(b.U8(body + 2 + d));
      p.data = body + 2 + ndims;
      const std::size_t bytes = p.count() * static_cast<std::size_t>(std::abs(p.type));
      if (p.data + bytes > end)
        b.Fail(p.data, fmt::format("parameter '{}': its {} bytes of data run past the parameter "
                                   "section",
                                   name, bytes));
      pending.push_back({id, {name, p}});
      *reached = std::max(*reached, p.data + bytes);
    }
    *reached = std::max(*reached, body);
    if (offset == 0) break;  // the last record
    if (offset < 0)
      b.Fail(offset_at,
             fmt::format("record '{}': offset {} to the next record goes backwards", name, offset));
    at = offset_at + static_cast<std::size_t>(offset);
  }
  for (auto& [id, np] : pending) {
    const auto g = groups.find(id);
    if (g == groups.end()) continue;  // a parameter of no group: nobody can name it
    params.Add(g->second + ":" + np.first, np.second);
  }
  return params;
}

// The labels of `points` points, in POINT:LABELS then LABELS2, LABELS3...; made unique, each
// empty or repeated one numbered (and said).
void ReadLabels(const Bytes& b, const Parameters& params, std::size_t points, C3dFile* c3d) {
  std::vector<std::string> labels = Strings(b, params.Find("POINT:LABELS"));
  for (int k = 2; labels.size() < points; ++k) {
    const Parameter* more = params.Find("POINT:LABELS" + std::to_string(k));
    if (!more) break;
    for (std::string& s : Strings(b, more)) labels.push_back(std::move(s));
  }
  labels.resize(std::min(labels.size(), points));
  std::set<std::string> seen;
  std::size_t renamed = 0;
  for (std::size_t i = 0; i < points; ++i) {
    std::string l = i < labels.size() ? labels[i] : "";
    if (l.empty() || seen.count(l)) {
      l = fmt::format("{}_{}", l.empty() ? "point" : l, i + 1);
      ++renamed;
    }
    seen.insert(l);
    c3d->labels.push_back(l);
  }
  if (labels.empty() && points > 0)
    c3d->repairs.push_back(
        fmt::format("no POINT:LABELS: the points are named point_1 to point_{}", points));
  else if (renamed)
    c3d->repairs.push_back(fmt::format("{} point label(s) empty or repeated: numbered", renamed));
}

// Every frame's points (float, or int16 times |scale|) from byte data_at: a negative residual or
// exactly (0, 0, 0) is missing (NaN), the latter said.
void ReadPoints(const Bytes& b, std::size_t data_at, std::size_t frame_bytes, std::size_t points,
                std::size_t frames, double scale, C3dFile* c3d) {
  const std::size_t word = c3d->float_points ? 4 : 2;
  c3d->xyz.assign(frames * points * 3, 0.0);
  const double unit_scale = std::fabs(scale);
  std::size_t zeros = 0;
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t p = 0; p < points; ++p) {
      const std::size_t at = data_at + f * frame_bytes + p * 4 * word;
      double xyz[3], residual;
      if (c3d->float_points) {
        for (int k = 0; k < 3; ++k) xyz[k] = b.F32(at + 4 * k);
        residual = b.F32(at + 12);
      } else {
        for (int k = 0; k < 3; ++k) xyz[k] = b.I16(at + 2 * k) * unit_scale;
        residual = b.I16(at + 6);
      }
      const bool zero = xyz[0] == 0 && xyz[1] == 0 && xyz[2] == 0;
      zeros += zero && !(residual < 0) ? 1 : 0;
      const bool missing = residual < 0 || zero || !std::isfinite(xyz[0]) ||
                           !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]);
      for (int k = 0; k < 3; ++k)
        c3d->xyz[(f * points + p) * 3 + k] =
            missing ? std::numeric_limits<double>::quiet_NaN() : xyz[k];
    }
  }
  if (zeros)
    c3d->repairs.push_back(
        fmt::format("{} sample(s) at exactly (0, 0, 0) with a valid residual "
                    "taken as missing",
                    zeros));
}

}  // namespace

C3dFile ParseC3d(std::string_view bytes, const std::string& path) {
  Bytes b(bytes, path);
  C3dFile c3d;
  if (bytes.size() < kBlock)
    b.Fail(bytes.size(), fmt::format("the header needs 512 bytes, the file has {}", bytes.size()));
  const std::size_t param_block = b.U8(0);
  if (b.U8(1) != 0x50)
    b.Fail(1, fmt::format("not a C3D file: byte 2 of the header is {}, not 80", b.U8(1)));
  if (param_block < 2) b.Fail(0, fmt::format("the parameter block number is {}", param_block));
  const std::size_t param_start = (param_block - 1) * kBlock;
  b.Need(param_start, 4, fmt::format("the parameter section (block {})", param_block).c_str());
  const int processor = b.U8(param_start + 3);
  if (processor < 84 || processor > 86)
    b.Fail(param_start + 3,
           fmt::format("unknown processor type {} (84 Intel, 85 DEC, 86 SGI)", processor));
  c3d.processor = static_cast<C3dProcessor>(processor);
  b.dec = processor == 85;
  b.sgi = processor == 86;

  // The parameter section: read up to its end marker, as BTK and ezc3d do, anywhere before the
  // data (or the end of the file). Its stated block count is only checked: 0 (a known-broken
  // writer) or fewer blocks than its records fill (Phoenix Technologies' files) are noted.
  const std::size_t header_data_start = b.U16(16);
  const std::size_t blocks = b.U8(param_start + 2);
  const std::size_t before_data =
      header_data_start > param_block ? (header_data_start - 1) * kBlock : bytes.size();
  const std::size_t param_end = std::min(before_data, bytes.size());
  std::size_t reached = 0;
  const Parameters params = ReadParameters(b, param_start, param_end, &c3d.repairs, &reached);
  const std::size_t filled = (reached - param_start + kBlock - 1) / kBlock;
  if (blocks == 0)
    c3d.repairs.push_back(
        fmt::format("the parameter section says 0 blocks: read {} (up to its end marker)", filled));
  else if (filled > blocks)
    c3d.repairs.push_back(
        fmt::format("the parameter section says {} blocks, its parameters fill {}: read them all "
                    "(up to the data at block {})",
                    blocks, filled, header_data_start));

  // The header, with the parameters' word where they have one.
  std::size_t points = b.U16(2);
  c3d.analog_per_frame = b.U16(4);
  c3d.first_frame = b.U16(6);
  const std::size_t last_frame = b.U16(8);
  std::size_t frames = last_frame >= c3d.first_frame ? last_frame - c3d.first_frame + 1 : 0;
  if (c3d.first_frame == 0) {
    // C3D numbers frames from 1; some DEC writers start at 0. The frames are what the header
    // counts; the first is read as frame 1 (time 0).
    c3d.first_frame = 1;
    c3d.repairs.push_back("the header's first frame is 0 (C3D counts from 1): read as frame 1");
  }
  double scale = b.F32(12);
  double rate = b.F32(20);
  double v;
  std::size_t n;
  if (Count(b, params.Find("POINT:USED"), &n) && n != points)
    c3d.repairs.push_back(
        fmt::format("POINT:USED is {}, the header's point count {}: used the "
                    "header's",
                    n, points));
  if (Number(b, params.Find("POINT:SCALE"), &v) && std::isfinite(v) && v != 0) scale = v;
  if (Number(b, params.Find("POINT:RATE"), &v) && v > 0 && std::isfinite(v)) rate = v;
  if (!(rate > 0) || !std::isfinite(rate)) b.Fail(20, "the frame rate is not a positive number");
  if (!std::isfinite(scale) || scale == 0) b.Fail(12, "the point scale is 0 or not a number");
  c3d.rate_hz = rate;
  c3d.scale = scale;
  c3d.float_points = scale < 0;
  std::size_t data_start = header_data_start;
  if (Count(b, params.Find("POINT:DATA_START"), &n)) {
    if (n == 0)
      c3d.repairs.push_back(
          fmt::format("POINT:DATA_START is 0: used the header's block {}", header_data_start));
    else if (n != header_data_start && header_data_start != 0)
      c3d.repairs.push_back(
          fmt::format("POINT:DATA_START {} and the header's {} differ: used the "
                      "header's",
                      n, header_data_start));
    else if (header_data_start == 0)
      data_start = n;
  }
  if (data_start == 0) b.Fail(16, "no data start block (header and POINT:DATA_START are 0)");
  if (data_start <= param_block)
    b.Fail(16, fmt::format("the data starts at block {}, not after the parameters (block {})",
                           data_start, param_block));
  if (Count(b, params.Find("POINT:FRAMES"), &n) && n > frames && last_frame == 65535)
    frames = n;  // more frames than the header's word holds
  c3d.frames = frames;

  // The data: checked against the file's size before anything is allocated for it (the labels
  // too: a point count the data cannot hold is refused here).
  const std::size_t word = c3d.float_points ? 4 : 2;
  const std::size_t frame_bytes = points * 4 * word + c3d.analog_per_frame * word;
  const std::size_t data_at = (data_start - 1) * kBlock;
  if (data_at > bytes.size())
    b.Fail(16, fmt::format("the data start (block {}, byte {}) is past the end of the file ({} "
                           "bytes)",
                           data_start, data_at, bytes.size()));
  if (frame_bytes > 0 && frames > (bytes.size() - data_at) / frame_bytes)
    b.Fail(data_at, fmt::format("{} frames of {} bytes need {} bytes from here, the file has {}",
                                frames, frame_bytes, frames * frame_bytes, bytes.size() - data_at));
  if (frames == 0) b.Fail(8, "no frames of point data (the last frame is before the first)");
  if (points == 0) b.Fail(2, "no points (markers) in the file");
  ReadLabels(b, params, points, &c3d);
  const auto units = Strings(b, params.Find("POINT:UNITS"));
  if (!units.empty()) c3d.units = units[0];

  if (c3d.analog_per_frame > 0) {
    double analog_rate = 0;
    Number(b, params.Find("ANALOG:RATE"), &analog_rate);
    c3d.repairs.push_back(
        fmt::format("analog data ({} samples per frame{}) skipped", c3d.analog_per_frame,
                    analog_rate > 0 ? fmt::format(", {:g} Hz", analog_rate) : ""));
  }
  ReadPoints(b, data_at, frame_bytes, points, frames, scale, &c3d);
  return c3d;
}

C3dFile ReadC3dFile(const std::string& path) { return ParseC3d(detail::ReadFile(path), path); }

SampledFile C3dSamples(const C3dFile& c3d, const std::string& path) {
  SampledFile file;
  file.path = path;
  file.format = SampleFormat::kC3d;
  LengthUnit unit;
  std::string u = c3d.units;
  std::transform(u.begin(), u.end(), u.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ParseLengthUnit(u, &unit)) {
    file.length_unit = std::string(ToString(unit));
  } else {
    file.notes.push_back(c3d.units.empty() ? "no POINT:UNITS: the length unit is unknown"
                                           : "POINT:UNITS '" + c3d.units +
                                                 "' is not a unit keyfit knows (m, cm, mm, in)");
  }
  for (const std::string& r : c3d.repairs) file.notes.push_back(r);
  Samples& s = file.samples;
  static constexpr const char* kAxis[3] = {"x", "y", "z"};
  static constexpr Dof kDof[3] = {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition};
  for (const std::string& l : c3d.labels)
    for (int k = 0; k < 3; ++k) s.infos.emplace_back(l + "." + kAxis[k], l, kDof[k], "units");
  s.frame_time_s = 1.0 / c3d.rate_hz;
  s.times_s.resize(c3d.frames);
  for (std::size_t f = 0; f < c3d.frames; ++f)
    s.times_s[f] = static_cast<double>(c3d.first_frame - 1 + f) * s.frame_time_s;
  s.values = c3d.xyz;
  if (c3d.frames == 0) throw ParseError(path, 0, 0, "no frames of point data");
  if (c3d.points() == 0) throw ParseError(path, 0, 0, "no points (markers) in the file");
  return file;
}

SampledFile ReadC3d(const std::string& path) { return C3dSamples(ReadC3dFile(path), path); }

std::vector<std::string> C3dLabels(const std::vector<std::string>& names) {
  std::vector<std::string> labels;
  static constexpr const char* kAxis[3] = {".x", ".y", ".z"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    const std::size_t k = i % 3;
    const std::string suffix = kAxis[k];
    const bool ok = n.size() > 2 && n.compare(n.size() - 2, 2, suffix) == 0 &&
                    (k == 0 || n.substr(0, n.size() - 2) == labels.back());
    if (!ok)
      throw InvalidArgument("channel '" + n + "': C3D holds points, channels LABEL.x, LABEL.y, " +
                            "LABEL.z in that order");
    if (k == 0) labels.push_back(n.substr(0, n.size() - 2));
  }
  if (names.size() % 3 != 0)
    throw InvalidArgument("C3D holds points: " + std::to_string(names.size()) +
                          " channels are not triples LABEL.x, LABEL.y, LABEL.z");
  return labels;
}

namespace {

void Put16(std::string& out, std::size_t at, int v) {
  out[at] = static_cast<char>(v & 0xff);
  out[at + 1] = static_cast<char>((v >> 8) & 0xff);
}
void PutF(std::string& out, std::size_t at, float f) { std::memcpy(&out[at], &f, 4); }

// Appends a parameter record (Intel); the offset to the next record is patched by the caller.
class ParamWriter {
 public:
  explicit ParamWriter(std::string* out) : out_(out) {}
  void Group(int id, const std::string& name) {
    Begin(-id, name);
    out_->push_back(0);  // no description
  }
  void Int(int group, const std::string& name, int v) {
    Begin(group, name);
    out_->push_back(2);
    out_->push_back(0);
    std::string w(2, '\0');
    Put16(w, 0, v);
    *out_ += w;
    out_->push_back(0);
  }
  void Float(int group, const std::string& name, float v) {
    Begin(group, name);
    out_->push_back(4);
    out_->push_back(0);
    std::string w(4, '\0');
    PutF(w, 0, v);
    *out_ += w;
    out_->push_back(0);
  }
  void Strings(int group, const std::string& name, const std::vector<std::string>& s) {
    std::size_t len = 1;
    for (const std::string& x : s) len = std::max(len, x.size());
    len = std::min<std::size_t>(len, 255);
    Begin(group, name);
    out_->push_back(-1);
    if (s.size() == 1) {
      out_->push_back(1);
      out_->push_back(static_cast<char>(len));
    } else {
      out_->push_back(2);
      out_->push_back(static_cast<char>(len));
      out_->push_back(static_cast<char>(s.size()));
    }
    for (const std::string& x : s) {
      std::string padded = x.substr(0, len);
      padded.resize(len, ' ');
      *out_ += padded;
    }
    out_->push_back(0);
  }
  void End() {
    // The last record's offset is 0.
    if (last_ != std::string::npos) Put16(*out_, last_, 0);
  }

 private:
  void Begin(int id, const std::string& name) {
    if (last_ != std::string::npos) Put16(*out_, last_, static_cast<int>(out_->size() - last_));
    out_->push_back(static_cast<char>(name.size()));
    out_->push_back(static_cast<char>(id));
    *out_ += name;
    last_ = out_->size();
    out_->append(2, '\0');
  }
  std::string* out_;
  std::size_t last_ = std::string::npos;
};

}  // namespace

std::string FormatC3d(const std::vector<std::string>& labels, const std::string& units,
                      double rate_hz, std::size_t first_frame, std::size_t frames,
                      const double* values) {
  const std::size_t points = labels.size();
  if (points > 65535) throw InvalidArgument("C3D holds at most 65535 points");
  if (first_frame < 1 || first_frame > 65535 || first_frame + frames - 1 > 65535)
    throw InvalidArgument("C3D's header holds frame numbers 1 to 65535; these are " +
                          std::to_string(first_frame) + " to " +
                          std::to_string(first_frame + frames - 1));
  std::string params;
  ParamWriter w(&params);
  w.Group(1, "POINT");
  w.Int(1, "USED", static_cast<int>(points));
  w.Float(1, "SCALE", -1.0f);
  w.Float(1, "RATE", static_cast<float>(rate_hz));
  const std::size_t data_start_at = params.size();  // patched once the size is known
  w.Int(1, "DATA_START", 0);
  w.Int(1, "FRAMES", static_cast<int>(std::min<std::size_t>(frames, 65535)));
  // LABELS in groups of 255 (LABELS2, ...), as readers expect beyond 255 points.
  for (std::size_t i = 0, k = 1; i < points || k == 1; i += 255, ++k) {
    std::vector<std::string> part(labels.begin() + std::min(i, points),
                                  labels.begin() + std::min(i + 255, points));
    if (part.empty()) part.push_back("");
    w.Strings(1, k == 1 ? "LABELS" : "LABELS" + std::to_string(k), part);
    std::vector<std::string> none(part.size(), "");
    w.Strings(1, k == 1 ? "DESCRIPTIONS" : "DESCRIPTIONS" + std::to_string(k), none);
  }
  if (!units.empty()) w.Strings(1, "UNITS", {units});  // an unknown unit is not written
  w.Group(2, "ANALOG");
  w.Int(2, "USED", 0);
  w.Float(2, "RATE", static_cast<float>(rate_hz));
  w.End();
  const std::size_t blocks = (4 + params.size() + kBlock - 1) / kBlock;
  if (blocks > 255) throw InvalidArgument("too many points for C3D's parameter section");
  const std::size_t data_start = 2 + blocks;
  // DATA_START's value sits after its record head: name length, id, name, offset, type, dims.
  Put16(params, data_start_at + 2 + 10 + 2 + 2, static_cast<int>(data_start));

  std::string out(kBlock * (data_start - 1), '\0');
  out[0] = 2;
  out[1] = 0x50;
  Put16(out, 2, static_cast<int>(points));
  Put16(out, 4, 0);
  Put16(out, 6, static_cast<int>(first_frame));
  Put16(out, 8, static_cast<int>(first_frame + frames - 1));
  Put16(out, 10, 0);
  PutF(out, 12, -1.0f);
  Put16(out, 16, static_cast<int>(data_start));
  Put16(out, 18, 0);
  PutF(out, 20, static_cast<float>(rate_hz));
  out[kBlock + 0] = 1;
  out[kBlock + 1] = 0x50;
  out[kBlock + 2] = static_cast<char>(blocks);
  out[kBlock + 3] = 84;  // Intel
  std::memcpy(&out[kBlock + 4], params.data(), params.size());

  std::string data(frames * points * 16, '\0');
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t p = 0; p < points; ++p) {
      const double* xyz = values + (f * points + p) * 3;
      const std::size_t at = (f * points + p) * 16;
      const bool missing = std::isnan(xyz[0]) || std::isnan(xyz[1]) || std::isnan(xyz[2]);
      for (int k = 0; k < 3; ++k)
        PutF(data, at + 4 * k, missing ? 0.0f : static_cast<float>(xyz[k]));
      PutF(data, at + 12, missing ? -1.0f : 0.0f);
    }
  }
  out += data;
  out.resize((out.size() + kBlock - 1) / kBlock * kBlock, '\0');
  return out;
}

void WriteC3d(const std::string& path, const std::vector<std::string>& labels,
              const std::string& units, double rate_hz, std::size_t first_frame, std::size_t frames,
              const double* values, const std::vector<std::string>& inputs) {
  WriteFileAtomically(path, FormatC3d(labels, units, rate_hz, first_frame, frames, values), inputs);
}

}  // namespace keyfit
