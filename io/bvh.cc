#include "io/bvh.h"

#include <fast_float/fast_float.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <unordered_set>
#include <utility>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/text.h"

namespace keyfit {
namespace {

constexpr std::pair<Dof, std::string_view> kDofNames[] = {
    {Dof::kXPosition, "Xposition"}, {Dof::kYPosition, "Yposition"}, {Dof::kZPosition, "Zposition"},
    {Dof::kXRotation, "Xrotation"}, {Dof::kYRotation, "Yrotation"}, {Dof::kZRotation, "Zrotation"},
};

}  // namespace

std::string_view BvhChannelName(Dof dof) noexcept {
  for (const auto& [d, name] : kDofNames)
    if (d == dof) return name;
  return "other";
}

bool ParseBvhDof(std::string_view keyword, Dof* dof) noexcept {
  for (const auto& [d, name] : kDofNames)
    if (name == keyword) return *dof = d, true;
  return false;
}

namespace {

struct Token {
  std::string_view text;  // empty at the end of the file
  std::size_t pos = 0, line = 1, column = 1;
};

std::string Quote(std::string_view s) {
  if (s.empty()) return "end of file";
  std::string q = "'";
  q.append(s.substr(0, 64));
  return q + "'";
}

// Whitespace-separated tokens of the HIERARCHY part, with their line and column; '{' and '}'
// are tokens of their own even when written against a name.
class Lexer {
 public:
  Lexer(std::string_view text, const std::string& path) : text_(text), path_(path) {}

  Token Next() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        line_start_ = ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else {
        break;
      }
    }
    Token t;
    t.pos = pos_;
    t.line = line_;
    t.column = pos_ - line_start_ + 1;
    if (pos_ >= text_.size()) return t;
    std::size_t end = pos_;
    if (text_[end] == '{' || text_[end] == '}') {
      ++end;
    } else {
      while (end < text_.size()) {
        const char c = text_[end];
        if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v' || c == '{' ||
            c == '}')
          break;
        ++end;
      }
    }
    t.text = text_.substr(pos_, end - pos_);
    pos_ = end;
    return t;
  }

  Token Peek() {
    const std::size_t pos = pos_, line = line_, start = line_start_;
    Token t = Next();
    pos_ = pos, line_ = line, line_start_ = start;
    return t;
  }

  [[noreturn]] void Fail(const Token& at, const std::string& message) const {
    throw ParseError(path_, at.line, at.column, message);
  }

  std::size_t pos() const { return pos_; }
  std::size_t line() const { return line_; }
  std::size_t line_start() const { return line_start_; }

 private:
  std::string_view text_;
  const std::string& path_;
  std::size_t pos_ = 0, line_ = 1, line_start_ = 0;
};

bool IsStructureWord(std::string_view s) {
  return s == "JOINT" || s == "End" || s == "OFFSET" || s == "CHANNELS" || s == "}" || s == "{" ||
         s == "MOTION" || s == "ROOT" || s.empty();
}

class HierarchyParser {
 public:
  HierarchyParser(Lexer& lex, Skeleton& skeleton, BvhLimits limits)
      : lex_(lex), skel_(skeleton), limits_(limits) {}

  // After ROOT: the name, then the whole joint tree, iteratively (no recursion: a hostile file
  // cannot overflow the stack).
  void ParseRoot() {
    std::vector<int> stack;
    OpenJoint(-1, stack);
    while (!stack.empty()) {
      const Token t = lex_.Next();
      const int current = stack.back();
      if (t.text == "OFFSET") {
        ParseOffset(t, skel_.joints[current].offset);
      } else if (t.text == "CHANNELS") {
        ParseChannels(t, skel_.joints[current]);
      } else if (t.text == "JOINT") {
        OpenJoint(current, stack);
      } else if (t.text == "End") {
        ParseEndSite(t, current);
      } else if (t.text == "}") {
        stack.pop_back();
      } else if (t.text.empty()) {
        lex_.Fail(t, "unexpected end of file: joint '" + skel_.joints[current].name +
                         "' is not closed (missing '}')");
      } else if (t.text == "MOTION" || t.text == "ROOT") {
        lex_.Fail(t, "unexpected " + std::string(t.text) + ": joint '" +
                         skel_.joints[current].name + "' is not closed (missing '}')");
      } else if (t.text == "{") {
        lex_.Fail(t, "unexpected '{'");
      } else {
        Dof dof;
        if (ParseBvhDof(t.text, &dof))
          lex_.Fail(t, "channel name " + Quote(t.text) +
                           " outside CHANNELS (more names than "
                           "the CHANNELS count?)");
        lex_.Fail(t, "unknown keyword " + Quote(t.text));
      }
    }
  }

 private:
  void OpenJoint(int parent, std::vector<int>& stack) {
    const Token name = lex_.Next();
    if (IsStructureWord(name.text))
      lex_.Fail(name, "expected a joint name, got " + Quote(name.text));
    if (!names_.insert(std::string(name.text)).second)
      lex_.Fail(name, "duplicate joint name " + Quote(name.text));
    if (stack.size() >= limits_.max_depth)
      lex_.Fail(name, "joints nested more than " + std::to_string(limits_.max_depth) + " deep");
    Expect("{", "after joint name " + Quote(name.text));
    Joint joint;
    joint.name = std::string(name.text);
    joint.parent = parent;
    skel_.joints.push_back(std::move(joint));
    stack.push_back(static_cast<int>(skel_.joints.size() - 1));
  }

  void Expect(std::string_view what, const std::string& where) {
    const Token t = lex_.Next();
    if (t.text != what)
      lex_.Fail(t, "expected '" + std::string(what) + "' " + where + ", got " + Quote(t.text));
  }

  void ParseOffset(const Token& keyword, std::array<double, 3>& offset) {
    for (int i = 0; i < 3; ++i) {
      const Token t = lex_.Peek();
      if (!detail::ParseDouble(t.text, &offset[i])) {
        if (IsStructureWord(t.text) || i > 0)
          lex_.Fail(keyword, "OFFSET needs three numbers, got " + std::to_string(i));
        lex_.Fail(t, "OFFSET value " + Quote(t.text) + " is not a finite number");
      }
      lex_.Next();
    }
  }

  void ParseChannels(const Token& keyword, Joint& joint) {
    if (!joint.channels.empty())
      lex_.Fail(keyword, "second CHANNELS for joint '" + joint.name + "'");
    const Token count = lex_.Next();
    if (count.text.size() != 1 || count.text[0] < '0' || count.text[0] > '6')
      lex_.Fail(count,
                "CHANNELS count must be a whole number from 0 to 6, got " + Quote(count.text));
    const int n = count.text[0] - '0';
    for (int i = 0; i < n; ++i) {
      const Token t = lex_.Peek();
      Dof dof;
      if (!ParseBvhDof(t.text, &dof)) {
        if (IsStructureWord(t.text))
          lex_.Fail(count, "CHANNELS " + std::to_string(n) + " lists " + std::to_string(i) +
                               " channel name" + (i == 1 ? "" : "s"));
        lex_.Fail(t, "unknown channel " + Quote(t.text) +
                         " (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or "
                         "Zrotation)");
      }
      if (std::find(joint.channels.begin(), joint.channels.end(), dof) != joint.channels.end())
        lex_.Fail(t, "channel " + Quote(t.text) + " listed twice for joint '" + joint.name + "'");
      joint.channels.push_back(dof);
      lex_.Next();
    }
    Dof extra;
    const Token next = lex_.Peek();
    if (ParseBvhDof(next.text, &extra))
      lex_.Fail(count, "CHANNELS " + std::to_string(n) + " lists more than " + std::to_string(n) +
                           " channel names");
  }

  void ParseEndSite(const Token& end, int parent) {
    const Token site = lex_.Next();
    if (site.text != "Site")
      lex_.Fail(site, "expected 'Site' after 'End', got " + Quote(site.text));
    Expect("{", "after End Site");
    Joint joint;
    joint.name = "End Site";
    joint.parent = parent;
    joint.end_site = true;
    for (;;) {
      const Token t = lex_.Next();
      if (t.text == "OFFSET") {
        ParseOffset(t, joint.offset);
      } else if (t.text == "}") {
        break;
      } else if (t.text.empty()) {
        lex_.Fail(end, "End Site is not closed (missing '}')");
      } else {
        lex_.Fail(t, "unexpected " + Quote(t.text) + " in End Site");
      }
    }
    skel_.joints.push_back(std::move(joint));
  }

  Lexer& lex_;
  Skeleton& skel_;
  BvhLimits limits_;
  std::unordered_set<std::string> names_;
};

inline bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

}  // namespace

std::vector<ChannelInfo> BvhChannelInfos(const Skeleton& skeleton) {
  std::vector<ChannelInfo> infos;
  for (const Joint& j : skeleton.joints) {
    for (Dof d : j.channels) {
      ChannelInfo info;
      info.name = j.name + "." + std::string(BvhChannelName(d));
      info.joint = j.name;
      info.dof = d;
      info.unit = IsRotation(d) ? "deg" : "units";
      infos.push_back(std::move(info));
    }
  }
  return infos;
}

SampledFile ReadBvh(const std::string& path) { return ParseBvh(detail::ReadFile(path), path); }

SampledFile ParseBvh(std::string_view text, const std::string& path, BvhLimits limits) {
  SampledFile file;
  file.path = path;
  file.format = SampleFormat::kBvh;
  Samples& clip = file.samples;
  Lexer lex(text, path);

  Token t = lex.Next();
  if (t.text != "HIERARCHY")
    lex.Fail(t, t.text.empty() ? "empty file: expected HIERARCHY"
                               : "expected HIERARCHY, got " + Quote(t.text));
  HierarchyParser hierarchy(lex, file.skeleton, limits);
  int roots = 0;
  for (;;) {
    t = lex.Next();
    if (t.text == "ROOT") {
      hierarchy.ParseRoot();
      ++roots;
    } else if (t.text == "MOTION") {
      if (roots == 0) lex.Fail(t, "no ROOT in HIERARCHY");
      break;
    } else if (t.text.empty()) {
      lex.Fail(t, roots == 0 ? "no ROOT in HIERARCHY" : "missing MOTION section");
    } else if (t.text == "}") {
      lex.Fail(t, "'}' without a matching '{'");
    } else {
      lex.Fail(t, "expected ROOT or MOTION, got " + Quote(t.text));
    }
  }
  clip.infos = BvhChannelInfos(file.skeleton);
  const std::size_t channels = clip.infos.size();
  if (channels == 0) lex.Fail(t, "the hierarchy has no channels");

  // Frames: N
  const Token frames_key = lex.Next();
  if (frames_key.text != "Frames:")
    lex.Fail(frames_key, "expected 'Frames:' after MOTION, got " + Quote(frames_key.text));
  const Token frames_tok = lex.Next();
  std::uint64_t frames = 0;
  {
    const auto r = std::from_chars(frames_tok.text.data(),
                                   frames_tok.text.data() + frames_tok.text.size(), frames);
    if (frames_tok.text.empty() || r.ec != std::errc() ||
        r.ptr != frames_tok.text.data() + frames_tok.text.size() || frames_tok.text[0] == '-')
      lex.Fail(frames_tok,
               "Frames: must be a non-negative whole number, got " + Quote(frames_tok.text));
  }
  // Frame Time: T
  const Token ft1 = lex.Next();
  const Token ft2 = ft1.text == "Frame" ? lex.Next() : Token{};
  if (ft1.text != "Frame" || ft2.text != "Time:")
    lex.Fail(ft1, "missing 'Frame Time:' after 'Frames:'");
  const Token ft = lex.Next();
  double frame_time = 0;
  if (ft.line != ft2.line || !detail::ParseDouble(ft.text, &frame_time) || !(frame_time > 0))
    lex.Fail(ft.line != ft2.line ? ft2 : ft,
             "Frame Time: must be a positive finite number of seconds, got " +
                 Quote(ft.line != ft2.line ? std::string_view() : ft.text));
  clip.frame_time_s = frame_time;

  // Rows. The rest of the Frame Time line must be blank.
  const char* const begin = text.data();
  const char* const end = begin + text.size();
  const char* p = begin + lex.pos();
  std::size_t line = lex.line();
  const char* line_start = begin + lex.line_start();
  auto fail_at = [&](const char* at, const std::string& message) {
    throw ParseError(path, line, static_cast<std::size_t>(at - line_start) + 1, message);
  };
  while (p < end && IsBlank(*p)) ++p;
  if (p < end && *p != '\n') fail_at(p, "unexpected text after the frame time");

  // Never trust Frames: for the allocation; a value takes at least two bytes.
  const std::size_t remaining = static_cast<std::size_t>(end - p);
  const std::uint64_t fit_in_file = remaining / (2 * channels) + 1;
  clip.values.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(frames, fit_in_file)) *
                      channels);
  std::uint64_t rows = 0;
  const std::string expected = std::to_string(channels);
  while (p < end) {
    // p is at a '\n' (or the start of the rows): begin the next line.
    if (*p == '\n') {
      ++p;
      ++line;
      line_start = p;
    }
    std::size_t count = 0;
    for (;;) {
      while (p < end && IsBlank(*p)) ++p;
      if (p == end || *p == '\n') break;
      if (count == 0 && rows == frames)
        fail_at(p, "more rows than 'Frames: " + std::to_string(frames) + "'");
      const char* token = p;
      if (count == channels) {  // count the rest of the line for the message
        std::size_t total = count;
        while (p < end && *p != '\n') {
          while (p < end && IsBlank(*p)) ++p;
          if (p == end || *p == '\n') break;
          ++total;
          while (p < end && !IsBlank(*p) && *p != '\n') ++p;
        }
        fail_at(token, "expected " + expected + " values, got " + std::to_string(total));
      }
      const char* num = (*p == '+' && p + 1 < end) ? p + 1 : p;
      double v;
      const auto r = fast_float::from_chars(num, end, v);
      const char* stop = r.ptr;
      if (r.ec != std::errc() || (stop < end && !IsBlank(*stop) && *stop != '\n')) {
        while (p < end && !IsBlank(*p) && *p != '\n') ++p;
        fail_at(token, "value " + Quote(std::string_view(token, p - token)) + " is not a number");
      }
      if (!std::isfinite(v))
        fail_at(token, "value " + Quote(std::string_view(token, stop - token)) +
                           " is not a finite number");
      clip.values.push_back(v);
      ++count;
      p = stop;
    }
    if (count == 0) continue;  // blank line
    if (count != channels)
      fail_at(line_start, "expected " + expected + " values, got " + std::to_string(count));
    ++rows;
  }
  if (rows < frames)
    throw ParseError(path, line, static_cast<std::size_t>(p - line_start) + 1,
                     "expected " + std::to_string(frames) + " frames ('Frames:'), got " +
                         std::to_string(rows) + " rows");
  clip.times_s.resize(rows);
  for (std::size_t i = 0; i < rows; ++i) clip.times_s[i] = static_cast<double>(i) * frame_time;
  return file;
}

std::string FormatBvh(const Skeleton& skeleton, double frame_time_s, const double* values,
                      std::size_t frames) {
  std::string out;
  std::size_t channels = 0;
  for (const Joint& j : skeleton.joints) channels += j.channels.size();
  out.reserve(4096 + frames * channels * 10);
  out += "HIERARCHY\n";
  std::vector<int> open;  // indices of joints whose '{' is open
  auto indent = [&](std::size_t depth) { out.append(depth, '\t'); };
  auto close_to = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      open.pop_back();
      indent(open.size());
      out += "}\n";
    }
  };
  for (std::size_t i = 0; i < skeleton.joints.size(); ++i) {
    const Joint& j = skeleton.joints[i];
    close_to(j.parent);
    indent(open.size());
    if (j.end_site)
      out += "End Site\n";
    else
      out += (j.parent < 0 ? "ROOT " : "JOINT ") + j.name + "\n";
    indent(open.size());
    out += "{\n";
    open.push_back(static_cast<int>(i));
    indent(open.size());
    out += "OFFSET";
    for (double o : j.offset) {
      out += ' ';
      detail::AppendShortest(out, o);
    }
    out += '\n';
    if (!j.end_site) {
      indent(open.size());
      out += "CHANNELS " + std::to_string(j.channels.size());
      for (Dof d : j.channels) {
        out += ' ';
        out += BvhChannelName(d);
      }
      out += '\n';
    }
  }
  close_to(-1);
  out += "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: ";
  detail::AppendShortest(out, frame_time_s);
  out += '\n';
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t c = 0; c < channels; ++c) {
      if (c) out += ' ';
      detail::AppendFixed6(out, values[f * channels + c]);
    }
    out += '\n';
  }
  return out;
}

void WriteBvh(const std::string& path, const Skeleton& skeleton, double frame_time_s,
              const double* values, std::size_t frames, const std::vector<std::string>& inputs) {
  WriteFileAtomically(path, FormatBvh(skeleton, frame_time_s, values, frames), inputs);
}

}  // namespace keyfit
