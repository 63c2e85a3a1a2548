#include "io/asf.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <utility>

#include "fit/error.h"
#include "io/error.h"
#include "io/text.h"

namespace keyfit {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Word {
  std::string_view text;
  std::size_t column;
};

// The file as lines of whitespace-separated words ('#' starts a comment), with line numbers.
struct Line {
  std::size_t number;
  std::vector<Word> words;
};

std::vector<Line> Lines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t start = 0, number = 1;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    Line l{number, {}};
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      const std::size_t b = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i > b) l.words.push_back({line.substr(b, i - b), b + 1});
    }
    if (!l.words.empty()) lines.push_back(std::move(l));
    start = end + 1;
    ++number;
  }
  return lines;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool ParseDof(std::string_view word, Dof* dof) {
  static const std::pair<const char*, Dof> kDofs[] = {
      {"tx", Dof::kXPosition}, {"ty", Dof::kYPosition}, {"tz", Dof::kZPosition},
      {"rx", Dof::kXRotation}, {"ry", Dof::kYRotation}, {"rz", Dof::kZRotation}};
  const std::string w = Lower(word);
  for (const auto& [name, d] : kDofs)
    if (w == name) return *dof = d, true;
  return false;
}

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string DofName(Dof d) {
  static const char* kNames[] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  return kNames[static_cast<int>(d)];
}

// The rotation of Euler angles in degrees about the axes of `order`, the first applied first.
Eigen::Quaterniond EulerDegrees(const std::array<double, 3>& deg, const std::string& order) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (std::size_t i = 0; i < 3; ++i) {
    const int axis = order[i] - 'X';
    q = Eigen::Quaterniond(Eigen::AngleAxisd(deg[i] * kPi / 180, Eigen::Vector3d::Unit(axis))) * q;
  }
  return q;
}

class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& path) : lines_(Lines(text)), path_(path) {
    asf_.path = path;
  }

  AsfSkeleton Parse() {
    if (lines_.empty()) Fail(1, 1, "empty file: expected ASF sections (:root, :bonedata, ...)");
    std::size_t i = 0;
    bool root = false, bonedata = false, hierarchy = false;
    while (i < lines_.size()) {
      const Line& l = lines_[i];
      const std::string section = Lower(l.words[0].text);
      if (section.empty() || section[0] != ':')
        Fail(l, 0,
             "expected a section (':units', ':root', ':bonedata', ':hierarchy', ...), got '" +
                 std::string(l.words[0].text) + "'");
      ++i;
      const std::size_t body = i;
      while (i < lines_.size() && lines_[i].words[0].text[0] != ':') ++i;
      if (section == ":units") Units(body, i);
      if (section == ":root") Root(body, i), root = true;
      if (section == ":bonedata") Bonedata(body, i), bonedata = true;
      if (section == ":hierarchy") Hierarchy(body, i), hierarchy = true;
      // :version, :name, :documentation and unknown sections are read past.
    }
    const std::size_t last = lines_.back().number;
    if (!root) Fail(last, 1, "no :root section");
    if (!bonedata) Fail(last, 1, "no :bonedata section");
    if (!hierarchy) Fail(last, 1, "no :hierarchy section");
    Build();
    return std::move(asf_);
  }

 private:
  [[noreturn]] void Fail(std::size_t line, std::size_t column, const std::string& message) const {
    throw ParseError(path_, line, column, message);
  }
  [[noreturn]] void Fail(const Line& l, std::size_t word, const std::string& message) const {
    Fail(l.number, word < l.words.size() ? l.words[word].column : 1, message);
  }

  double Number(const Line& l, std::size_t word) const {
    if (word >= l.words.size()) Fail(l, l.words.size() - 1, "expected a number after it");
    double v;
    if (!detail::ParseDouble(l.words[word].text, &v))
      Fail(l, word, "'" + std::string(l.words[word].text) + "' is not a finite number");
    return v;
  }
  std::array<double, 3> Three(const Line& l, std::size_t first) const {
    if (l.words.size() < first + 3)
      Fail(l, 0, std::string(l.words[0].text) + " needs three numbers");
    return {Number(l, first), Number(l, first + 1), Number(l, first + 2)};
  }
  std::string Order(const Line& l, std::size_t word) const {
    const std::string o = word < l.words.size() ? std::string(l.words[word].text) : "";
    std::string sorted = o;
    std::sort(sorted.begin(), sorted.end());
    if (sorted != "XYZ")
      Fail(l, std::min(word, l.words.size() - 1),
           "expected an axis order of X, Y and Z (such as XYZ), got '" + o + "'");
    return o;
  }
  double Degrees(double v) const { return asf_.radians ? v * 180 / kPi : v; }

  void Units(std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Line& l = lines_[i];
      const std::string key = Lower(l.words[0].text);
      if (key == "length") asf_.length_multiplier = Number(l, 1);
      if (key == "angle") {
        const std::string unit = l.words.size() > 1 ? Lower(l.words[1].text) : "";
        if (unit != "deg" && unit != "rad")
          Fail(l, 1, "unknown angle unit '" + unit + "' (expected deg or rad)");
        asf_.radians = unit == "rad";
      }
    }
  }

  void Root(std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Line& l = lines_[i];
      const std::string key = Lower(l.words[0].text);
      if (key == "order") {
        for (std::size_t w = 1; w < l.words.size(); ++w) {
          Dof d;
          if (!ParseDof(l.words[w].text, &d))
            Fail(l, w,
                 "unknown root DOF '" + std::string(l.words[w].text) +
                     "' (expected TX, TY, TZ, RX, RY or RZ)");
          asf_.root_order.push_back(d);
        }
      } else if (key == "axis") {
        asf_.root_axis_order = Order(l, 1);
      } else if (key == "position") {
        asf_.root_position = Three(l, 1);
      } else if (key == "orientation") {
        const auto o = Three(l, 1);
        asf_.root_orientation_deg = {Degrees(o[0]), Degrees(o[1]), Degrees(o[2])};
      }
    }
  }

  void Bonedata(std::size_t b, std::size_t e) {
    std::size_t i = b;
    while (i < e) {
      const Line& begin = lines_[i];
      if (Lower(begin.words[0].text) != "begin")
        Fail(begin, 0,
             "expected 'begin' of a bone, got '" + std::string(begin.words[0].text) + "'");
      AsfBone bone;
      bool named = false;
      ++i;
      for (;; ++i) {
        if (i >= e) Fail(begin, 0, "bone without 'end'");
        const Line& l = lines_[i];
        const std::string key = Lower(l.words[0].text);
        if (key == "end") break;
        if (key == "name") {
          if (l.words.size() < 2) Fail(l, 0, "name needs a name");
          bone.name = std::string(l.words[1].text);
          named = true;
        } else if (key == "direction") {
          bone.direction = Three(l, 1);
        } else if (key == "length") {
          bone.length = Number(l, 1);
        } else if (key == "axis") {
          const auto a = Three(l, 1);
          bone.axis_deg = {Degrees(a[0]), Degrees(a[1]), Degrees(a[2])};
          bone.axis_order = Order(l, 4);
        } else if (key == "dof") {
          for (std::size_t w = 1; w < l.words.size(); ++w) {
            Dof d;
            if (!ParseDof(l.words[w].text, &d))
              Fail(l, w,
                   "unknown DOF '" + std::string(l.words[w].text) +
                       "' (expected rx, ry, rz, tx, ty or tz)");
            bone.dofs.push_back(d);
          }
        }
        // id, limits and their continuation lines, bodymass, cofmass: not needed.
      }
      if (!named) Fail(begin, 0, "bone without a name");
      if (by_name_.count(bone.name) || bone.name == "root")
        Fail(begin, 0, "bone '" + bone.name + "' is defined twice");
      by_name_[bone.name] = asf_.bones.size();
      asf_.bones.push_back(std::move(bone));
      ++i;
    }
  }

  void Hierarchy(std::size_t b, std::size_t e) {
    children_.assign(asf_.bones.size() + 1, {});  // [0]: the root's
    placed_.assign(asf_.bones.size() + 1, false);
    for (std::size_t i = b; i < e; ++i) {
      const Line& l = lines_[i];
      const std::string key = Lower(l.words[0].text);
      if (key == "begin" || key == "end") continue;
      const int parent = Index(l, 0);
      for (std::size_t w = 1; w < l.words.size(); ++w) {
        const int child = Index(l, w);
        if (child == 0) Fail(l, w, "the root cannot be a child");
        AsfBone& bone = asf_.bones[static_cast<std::size_t>(child - 1)];
        if (bone.parent != -1 || placed_[static_cast<std::size_t>(child)])
          Fail(l, w, "bone '" + bone.name + "' has two parents");
        bone.parent = parent - 1;
        placed_[static_cast<std::size_t>(child)] = true;
        children_[static_cast<std::size_t>(parent)].push_back(child);
      }
    }
  }

  // 0 for the root, 1 + the bone's index otherwise.
  int Index(const Line& l, std::size_t w) {
    const std::string name(l.words[w].text);
    if (name == "root") return 0;
    const auto it = by_name_.find(name);
    if (it == by_name_.end()) Fail(l, w, "bone '" + name + "' is not in :bonedata");
    return static_cast<int>(it->second) + 1;
  }

  void Build() {
    Skeleton& s = asf_.skeleton;
    Joint root;
    root.name = "root";
    root.offset = asf_.root_position;
    std::vector<Dof> rotations;
    for (Dof d : asf_.root_order) (IsRotation(d) ? rotations : root.channels).push_back(d);
    root.channels.insert(root.channels.end(), rotations.rbegin(), rotations.rend());
    const Eigen::Quaterniond ra = EulerDegrees(asf_.root_orientation_deg, asf_.root_axis_order);
    root.axis = {ra.w(), ra.x(), ra.y(), ra.z()};
    s.joints.push_back(root);
    for (Dof d : asf_.root_order) asf_.channels.push_back(Info("root", d));
    for (const AsfBone& b : asf_.bones)
      for (Dof d : b.dofs) asf_.channels.push_back(Info(b.name, d));
    // Depth first from the root, children in :hierarchy order.
    std::vector<bool> visited(asf_.bones.size(), false);
    std::vector<std::pair<int, int>> stack;  // (node, its joint's parent joint)
    for (auto it = children_[0].rbegin(); it != children_[0].rend(); ++it)
      stack.push_back({*it, 0});
    while (!stack.empty()) {
      const auto [node, parent_joint] = stack.back();
      stack.pop_back();
      const AsfBone& b = asf_.bones[static_cast<std::size_t>(node - 1)];
      visited[static_cast<std::size_t>(node - 1)] = true;
      Joint j;
      j.name = b.name;
      j.parent = parent_joint;
      if (b.parent >= 0) {  // starts where its parent bone ends
        const AsfBone& p = asf_.bones[static_cast<std::size_t>(b.parent)];
        j.offset = {p.direction[0] * p.length, p.direction[1] * p.length,
                    p.direction[2] * p.length};
      }
      std::vector<Dof> rot;
      for (Dof d : b.dofs) (IsRotation(d) ? rot : j.channels).push_back(d);
      j.channels.insert(j.channels.end(), rot.rbegin(), rot.rend());  // first applied first
      const Eigen::Quaterniond a = EulerDegrees(b.axis_deg, b.axis_order);
      j.axis = {a.w(), a.x(), a.y(), a.z()};
      s.joints.push_back(j);
      const int me = static_cast<int>(s.joints.size()) - 1;
      const auto& kids = children_[static_cast<std::size_t>(node)];
      if (kids.empty()) {
        Joint end;
        end.name = "End Site";
        end.parent = me;
        end.end_site = true;
        end.offset = {b.direction[0] * b.length, b.direction[1] * b.length,
                      b.direction[2] * b.length};
        s.joints.push_back(end);
      }
      for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back({*it, me});
    }
    for (std::size_t k = 0; k < asf_.bones.size(); ++k) {
      if (!placed_[k + 1])
        throw ParseError(path_, 0, 0,
                         ":hierarchy: bone '" + asf_.bones[k].name + "' is in no hierarchy line");
      if (!visited[k])
        throw ParseError(path_, 0, 0,
                         ":hierarchy: bone '" + asf_.bones[k].name +
                             "' is not reached from the root (its parents form a loop)");
    }
  }

  static ChannelInfo Info(const std::string& bone, Dof d) {
    return {bone + "." + DofName(d), bone, d, IsRotation(d) ? "deg" : "units"};
  }

  std::vector<Line> lines_;
  const std::string& path_;
  AsfSkeleton asf_;
  std::map<std::string, std::size_t> by_name_;
  std::vector<std::vector<int>> children_;
  std::vector<bool> placed_;
};

}  // namespace

AsfSkeleton ParseAsf(std::string_view text, const std::string& path) {
  return AsfParser(text, path).Parse();
}

AsfSkeleton ReadAsf(const std::string& path) { return ParseAsf(detail::ReadFile(path), path); }

SampledFile ParseAmc(std::string_view text, const std::string& path, const AsfSkeleton& asf,
                     double frame_time_s) {
  if (!(frame_time_s > 0) || !std::isfinite(frame_time_s))
    throw ParseError(path, 0, 0, "the frame time must be greater than 0 (AMC stores none)");
  SampledFile file;
  file.path = path;
  file.format = SampleFormat::kAmc;
  file.skeleton = asf.skeleton;
  Samples& s = file.samples;
  s.infos = asf.channels;
  s.frame_time_s = frame_time_s;
  // Where each bone's values go: its first channel and its DOF count.
  std::map<std::string, std::pair<std::size_t, std::size_t>> slot;
  slot["root"] = {0, asf.root_order.size()};
  std::size_t next = asf.root_order.size();
  for (const AsfBone& b : asf.bones) {
    slot[b.name] = {next, b.dofs.size()};
    next += b.dofs.size();
  }
  const std::size_t n = s.channels();
  bool radians = false;
  std::vector<double> frame(n, 0.0);
  std::vector<bool> seen(n, false);
  std::size_t frames = 0, frame_line = 0;
  auto finish = [&]() {
    for (std::size_t c = 0; c < n; ++c)
      if (!seen[c])
        throw ParseError(path, frame_line, 1,
                         "frame " + std::to_string(frames) + ": no value for '" + s.infos[c].name +
                             "' (bone '" + s.infos[c].joint + "' is missing)");
    s.values.insert(s.values.end(), frame.begin(), frame.end());
    s.times_s.push_back(static_cast<double>(frames - 1) * frame_time_s);
  };
  for (const Line& l : Lines(text)) {
    const std::string_view first = l.words[0].text;
    if (first[0] == ':') {
      const std::string key = Lower(first);
      if (key == ":radians") radians = true;
      if (key == ":degrees") radians = false;
      continue;
    }
    if (l.words.size() == 1 && std::all_of(first.begin(), first.end(), [](char c) {
          return std::isdigit(static_cast<unsigned char>(c));
        })) {
      if (frames > 0) finish();
      ++frames;
      frame_line = l.number;
      std::fill(seen.begin(), seen.end(), false);
      if (n == 0) seen.clear();
      continue;
    }
    if (frames == 0)
      throw ParseError(path, l.number, l.words[0].column,
                       "expected a frame number before '" + std::string(first) + "'");
    const auto it = slot.find(std::string(first));
    if (it == slot.end())
      throw ParseError(path, l.number, l.words[0].column,
                       "bone '" + std::string(first) + "' is not in the ASF (" + asf.path + ")");
    const auto [at, count] = it->second;
    if (l.words.size() - 1 != count)
      throw ParseError(path, l.number, l.words[0].column,
                       "bone '" + std::string(first) + "' has " + std::to_string(count) +
                           " DOFs in the ASF, got " + std::to_string(l.words.size() - 1) +
                           " values");
    for (std::size_t k = 0; k < count; ++k) {
      double v;
      if (!detail::ParseDouble(l.words[k + 1].text, &v))
        throw ParseError(path, l.number, l.words[k + 1].column,
                         "'" + std::string(l.words[k + 1].text) + "' is not a finite number");
      if (radians && s.infos[at + k].is_angle()) v *= 180 / kPi;
      frame[at + k] = v;
      seen[at + k] = true;
    }
  }
  if (frames == 0) throw ParseError(path, 0, 0, "no frames");
  finish();
  return file;
}

namespace {

// Each bone's vector (from its start to its end): its End Site's offset, or any child's.
std::vector<Eigen::Vector3d> BoneVectors(const Skeleton& s) {
  std::vector<Eigen::Vector3d> v(s.joints.size(), Eigen::Vector3d::Zero());
  std::vector<bool> known(s.joints.size(), false);
  for (std::size_t j = 1; j < s.joints.size(); ++j) {
    const int p = s.joints[j].parent;
    if (p < 1) continue;  // the root has no length
    const Eigen::Vector3d o(s.joints[j].offset[0], s.joints[j].offset[1], s.joints[j].offset[2]);
    const std::size_t up = static_cast<std::size_t>(p);
    if (known[up] && (v[up] - o).norm() > 1e-9 * (1 + o.norm()))
      throw InvalidArgument("joint '" + s.joints[up].name +
                            "' has children at different offsets: not an ASF skeleton");
    v[up] = o;
    known[up] = true;
  }
  return v;
}

std::vector<Dof> AsfDofs(const Joint& j) {  // back in the ASF's order (first applied first)
  std::vector<Dof> positions, rotations;
  for (Dof d : j.channels) (IsRotation(d) ? rotations : positions).push_back(d);
  positions.insert(positions.end(), rotations.rbegin(), rotations.rend());
  return positions;
}

// Euler angles of an axis frame in the order XYZ, the first applied first (A = Rz Ry Rx).
std::array<double, 3> AxisDegrees(const std::array<double, 4>& q) {
  const Eigen::Vector3d zyx =
      Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix().eulerAngles(2, 1, 0) *
      (180 / kPi);
  return {zyx[2], zyx[1], zyx[0]};
}

}  // namespace

std::string FormatAsf(const Skeleton& s) {
  if (s.joints.empty() || s.joints[0].name != "root" || s.joints[0].parent != -1)
    throw InvalidArgument("not an ASF skeleton: its first joint is not 'root'");
  const std::vector<Eigen::Vector3d> bone = BoneVectors(s);
  std::string out =
      "# written by keyfit\n:version 1.10\n:name keyfit\n:units\n  mass 1.0\n  length 1.0\n"
      "  angle deg\n:documentation\n  keyframes baked by keyfit\n:root\n  order";
  for (Dof d : AsfDofs(s.joints[0])) out += " " + Upper(DofName(d));
  const auto ra = AxisDegrees(s.joints[0].axis);
  const auto& rp = s.joints[0].offset;
  out += "\n  axis XYZ\n  position " + detail::FormatShortest(rp[0]) + " " +
         detail::FormatShortest(rp[1]) + " " + detail::FormatShortest(rp[2]) + "\n  orientation " +
         detail::FormatShortest(ra[0]) + " " + detail::FormatShortest(ra[1]) + " " +
         detail::FormatShortest(ra[2]) + "\n:bonedata\n";
  int id = 0;
  for (std::size_t j = 1; j < s.joints.size(); ++j) {
    const Joint& joint = s.joints[j];
    if (joint.end_site) continue;
    if (joint.parent < 0) throw InvalidArgument("not an ASF skeleton: it has several roots");
    const double length = bone[j].norm();
    const Eigen::Vector3d dir =
        length > 0 ? Eigen::Vector3d(bone[j] / length) : Eigen::Vector3d(1, 0, 0);
    const auto a = AxisDegrees(joint.axis);
    out += "  begin\n    id " + std::to_string(++id) + "\n    name " + joint.name +
           "\n    direction " + detail::FormatShortest(dir[0]) + " " +
           detail::FormatShortest(dir[1]) + " " + detail::FormatShortest(dir[2]) + "\n    length " +
           detail::FormatShortest(length) + "\n    axis " + detail::FormatShortest(a[0]) + " " +
           detail::FormatShortest(a[1]) + " " + detail::FormatShortest(a[2]) + " XYZ\n";
    const std::vector<Dof> dofs = AsfDofs(joint);
    if (!dofs.empty()) {
      out += "    dof";
      for (Dof d : dofs) out += " " + DofName(d);
      out += "\n    limits";
      for (std::size_t k = 0; k < dofs.size(); ++k)
        out += std::string(k ? "\n          " : " ") + "(-1e+06 1e+06)";
      out += "\n";
    }
    out += "  end\n";
  }
  out += ":hierarchy\n  begin\n";
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    std::string line;
    for (std::size_t k = j + 1; k < s.joints.size(); ++k)
      if (s.joints[k].parent == static_cast<int>(j) && !s.joints[k].end_site)
        line += " " + s.joints[k].name;
    if (!line.empty()) out += "    " + s.joints[j].name + line + "\n";
  }
  return out + "  end\n";
}

std::string FormatAmc(const Skeleton& s, const std::vector<ChannelInfo>& infos,
                      const double* values, std::size_t frames, const std::string& asf_name) {
  std::map<std::pair<std::string, Dof>, std::size_t> column;
  for (std::size_t c = 0; c < infos.size(); ++c) column[{infos[c].joint, infos[c].dof}] = c;
  // Per line: the bone's name and its channels in ASF order.
  std::vector<std::pair<std::string, std::vector<std::size_t>>> lines;
  for (const Joint& j : s.joints) {
    if (j.end_site) continue;
    std::vector<std::size_t> cols;
    for (Dof d : AsfDofs(j)) {
      const auto it = column.find({j.name, d});
      if (it == column.end()) throw InvalidArgument("no channel for " + j.name + "." + DofName(d));
      cols.push_back(it->second);
    }
    if (!cols.empty()) lines.push_back({j.name, cols});
  }
  std::string out = "#!OML:ASF " + asf_name + "\n# written by keyfit\n:FULLY-SPECIFIED\n:DEGREES\n";
  for (std::size_t f = 0; f < frames; ++f) {
    out += std::to_string(f + 1) + "\n";
    for (const auto& [name, cols] : lines) {
      out += name;
      for (std::size_t c : cols) {
        out += ' ';
        detail::AppendFixed6(out, values[f * infos.size() + c]);
      }
      out += '\n';
    }
  }
  return out;
}

SampledFile ReadAmc(const std::string& path, const AsfSkeleton& asf, double frame_time_s) {
  return ParseAmc(detail::ReadFile(path), path, asf, frame_time_s);
}

}  // namespace keyfit
