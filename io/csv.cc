#include "io/csv.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "io/atomic_file.h"
#include "io/bvh.h"
#include "io/error.h"
#include "io/text.h"

namespace keyfit {
namespace {

bool EndsWithNoCase(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i])
      return false;
  return true;
}

}  // namespace

ChannelInfo CsvChannelInfo(std::string name) {
  ChannelInfo info;
  const std::size_t dot = name.rfind('.');
  std::string_view suffix = name;
  if (dot != std::string::npos) {
    info.joint = name.substr(0, dot);
    suffix = std::string_view(name).substr(dot + 1);
  }
  if (!ParseBvhDof(suffix, &info.dof)) info.dof = Dof::kOther;
  info.unit = info.is_rotation() || EndsWithNoCase(name, "rotation") ? "deg" : "units";
  info.name = std::move(name);
  return info;
}

namespace {

struct Field {
  std::string text;
  std::size_t column;  // 1-based
};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Splits one line (without its line end) into fields; quotes may wrap a field and "" inside
// quotes is a quote.
std::vector<Field> SplitLine(std::string_view line, const std::string& path, std::size_t line_no) {
  std::vector<Field> fields;
  std::size_t i = 0;
  for (;;) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    Field f;
    f.column = i + 1;
    if (i < line.size() && line[i] == '"') {
      ++i;
      for (;;) {
        if (i >= line.size())
          throw ParseError(path, line_no, f.column, "unterminated quoted field");
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            f.text += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        f.text += line[i++];
      }
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < line.size() && line[i] != ',')
        throw ParseError(path, line_no, i + 1, "unexpected text after a quoted field");
    } else {
      const std::size_t comma = line.find(',', i);
      const std::size_t stop = comma == std::string_view::npos ? line.size() : comma;
      f.text = std::string(Trim(line.substr(i, stop - i)));
      i = stop;
    }
    fields.push_back(std::move(f));
    if (i >= line.size()) break;
    ++i;  // the comma
  }
  return fields;
}

bool IsTimeName(std::string_view s) {
  if (s.size() != 4) return false;
  std::string lower(s);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower == "time";
}

void AppendCsvName(std::string& out, const std::string& name) {
  if (name.find_first_of(",\"\r\n") == std::string::npos && Trim(name) == name) {
    out += name;
    return;
  }
  out += '"';
  for (char c : name) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

}  // namespace

SampledFile ReadCsv(const std::string& path, double frame_time_s) {
  return ParseCsv(detail::ReadFile(path), path, frame_time_s);
}

SampledFile ParseCsv(std::string_view text, const std::string& path, double frame_time_s) {
  SampledFile file;
  file.path = path;
  file.format = SampleFormat::kCsv;
  Samples& clip = file.samples;
  std::size_t line_no = 0, pos = 0;
  auto next_line = [&](std::string_view* line) {
    while (pos < text.size()) {
      std::size_t nl = text.find('\n', pos);
      if (nl == std::string_view::npos) nl = text.size();
      std::string_view l = text.substr(pos, nl - pos);
      pos = nl + 1;
      ++line_no;
      if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
      if (Trim(l).empty()) continue;
      *line = l;
      return true;
    }
    return false;
  };

  std::string_view line;
  if (!next_line(&line)) throw ParseError(path, 0, 0, "empty file: expected a header row");
  const std::size_t header_line = line_no;
  std::vector<Field> header = SplitLine(line, path, line_no);
  int time_col = -1;
  std::unordered_set<std::string> seen;
  for (std::size_t c = 0; c < header.size(); ++c) {
    const Field& f = header[c];
    if (f.text.empty()) throw ParseError(path, line_no, f.column, "empty column name");
    if (!seen.insert(f.text).second)
      throw ParseError(path, line_no, f.column, "duplicate column name '" + f.text + "'");
    if (IsTimeName(f.text)) {
      time_col = static_cast<int>(c);
    } else {
      clip.infos.push_back(CsvChannelInfo(f.text));
    }
  }
  if (clip.infos.empty()) throw ParseError(path, line_no, 1, "no channel columns in the header");
  if (time_col < 0 && !(frame_time_s > 0 && std::isfinite(frame_time_s)))
    throw ParseError(path, line_no, 1,
                     "no 'time' column: give the frame time (--frame-time SECONDS)");
  if (time_col >= 0) frame_time_s = 0;

  while (next_line(&line)) {
    const std::vector<Field> row = SplitLine(line, path, line_no);
    if (row.size() != header.size())
      throw ParseError(path, line_no, 1,
                       "expected " + std::to_string(header.size()) + " values, got " +
                           std::to_string(row.size()));
    const std::size_t frame = clip.times_s.size();
    double t = static_cast<double>(frame) * frame_time_s;
    for (std::size_t c = 0; c < row.size(); ++c) {
      double v;
      if (row[c].text.empty() && static_cast<int>(c) != time_col) {
        clip.values.push_back(std::numeric_limits<double>::quiet_NaN());  // missing: a gap
        continue;
      }
      if (!detail::ParseDouble(row[c].text, &v))
        throw ParseError(path, line_no, row[c].column,
                         "'" + row[c].text.substr(0, 64) + "' is not a finite number");
      if (static_cast<int>(c) == time_col)
        t = v;
      else
        clip.values.push_back(v);
    }
    if (frame > 0 && !(t > clip.times_s.back()))
      throw ParseError(path, line_no, row[time_col].column,
                       "time " + detail::FormatShortest(t) + " is not after the previous row's " +
                           detail::FormatShortest(clip.times_s.back()));
    clip.times_s.push_back(t);
  }
  if (clip.times_s.empty()) throw ParseError(path, header_line, 1, "no data rows after the header");

  if (time_col < 0) {
    clip.frame_time_s = frame_time_s;
  } else {
    clip.frame_time_s = UniformStep(clip.times_s);
  }
  return file;
}

double UniformStep(const std::vector<double>& times_s) {
  // Uniform when every step equals the mean step to 1e-9 of it.
  const std::size_t n = times_s.size();
  if (n < 2) return 0;
  const double step = (times_s[n - 1] - times_s[0]) / static_cast<double>(n - 1);
  if (!(step > 0)) return 0;
  for (std::size_t i = 1; i < n; ++i)
    if (!(std::fabs(times_s[i] - times_s[i - 1] - step) <= 1e-9 * step)) return 0;
  return times_s[1] - times_s[0];
}

std::string FormatCsv(const std::vector<std::string>& names, const std::vector<double>& times_s,
                      const double* values) {
  std::string out = "time";
  for (const std::string& n : names) {
    out += ',';
    AppendCsvName(out, n);
  }
  out += '\n';
  const std::size_t channels = names.size();
  for (std::size_t f = 0; f < times_s.size(); ++f) {
    detail::AppendShortest(out, times_s[f]);
    for (std::size_t c = 0; c < channels; ++c) {
      out += ',';
      const double v = values[f * channels + c];
      if (!std::isnan(v)) detail::AppendShortest(out, v);  // missing: an empty cell
    }
    out += '\n';
  }
  return out;
}

void WriteCsv(const std::string& path, const std::vector<std::string>& names,
              const std::vector<double>& times_s, const double* values,
              const std::vector<std::string>& inputs) {
  WriteFileAtomically(path, FormatCsv(names, times_s, values), inputs);
}

}  // namespace keyfit
