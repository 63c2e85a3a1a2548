#include "test_util.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace keyfit::testing {

namespace fs = std::filesystem;

std::string TestData(const std::string& relative) {
  return std::string(KEYFIT_TESTDATA) + "/" + relative;
}

std::string MocapDir() { return KEYFIT_MOCAP; }

void ExpectSameSkeleton(const Skeleton& expected, const Skeleton& actual) {
  ASSERT_EQ(actual.joints.size(), expected.joints.size());
  for (std::size_t j = 0; j < expected.joints.size(); ++j) {
    const Joint& a = expected.joints[j];
    const Joint& b = actual.joints[j];
    EXPECT_EQ(a.name, b.name) << "joint " << j;
    EXPECT_EQ(a.parent, b.parent) << "joint " << j;
    EXPECT_EQ(a.offset, b.offset) << "joint " << j;
    EXPECT_EQ(a.channels, b.channels) << "joint " << j;
    EXPECT_EQ(a.end_site, b.end_site) << "joint " << j;
  }
}

bool HaveMocap() { return fs::is_directory(MocapDir()); }

bool MocapRequired() {
  const char* v = std::getenv("KEYFIT_REQUIRE_MOCAP");
  return v && *v && std::string(v) != "0";
}

std::vector<std::string> MocapClips() {
  std::vector<std::string> clips;
  if (!HaveMocap()) return clips;
  for (const auto& e : fs::directory_iterator(MocapDir()))
    if (e.path().extension() == ".bvh") clips.push_back(e.path().string());
  std::sort(clips.begin(), clips.end());
  return clips;
}

TempDir::TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "keyfit_test_XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string TempDir::Path(const std::string& name) const { return path_ + "/" + name; }

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::vector<double> SmoothSignal(const std::vector<double>& times, std::mt19937_64& rng,
                                 double amplitude, double max_hz) {
  std::uniform_real_distribution<double> u(0, 1);
  struct Wave {
    double a, f, p;
  };
  std::vector<Wave> waves;
  for (int i = 0; i < 4; ++i)
    waves.push_back({amplitude * u(rng), max_hz * (0.1 + 0.9 * u(rng)), 6.28318 * u(rng)});
  std::vector<double> y(times.size());
  for (std::size_t i = 0; i < times.size(); ++i)
    for (const Wave& w : waves) y[i] += w.a * std::sin(6.283185307179586 * w.f * times[i] + w.p);
  return y;
}

std::vector<double> UniformTimes(std::size_t n, double frame_time_s, double start_s) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = start_s + static_cast<double>(i) * frame_time_s;
  return t;
}

namespace {

// A channel named as a CSV column names it (JOINT.Xrotation ... JOINT.Zposition; a name ending
// in "rotation" is an angle), by a rule of the tests' own, so that fit/ tests need no io/.
ChannelInfo NamedChannel(const std::string& name) {
  ChannelInfo info;
  const std::size_t dot = name.rfind('.');
  const std::string suffix = dot == std::string::npos ? name : name.substr(dot + 1);
  if (dot != std::string::npos) info.joint = name.substr(0, dot);
  static const std::pair<const char*, Dof> kDofs[] = {
      {"Xposition", Dof::kXPosition}, {"Yposition", Dof::kYPosition},
      {"Zposition", Dof::kZPosition}, {"Xrotation", Dof::kXRotation},
      {"Yrotation", Dof::kYRotation}, {"Zrotation", Dof::kZRotation}};
  for (const auto& [word, dof] : kDofs)
    if (suffix == word) info.dof = dof;
  auto ends = [&](const char* tail) {
    const std::string t = tail;
    std::string lower = name;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return lower.size() >= t.size() && lower.compare(lower.size() - t.size(), t.size(), t) == 0;
  };
  info.unit = info.is_rotation() || ends("rotation") ? "deg" : "units";
  info.name = name;
  return info;
}

}  // namespace

Samples MakeClip(const std::vector<std::string>& names,
                 const std::vector<std::vector<double>>& values, const std::vector<double>& times,
                 double frame_time_s) {
  Samples s;
  for (const std::string& n : names) s.infos.push_back(NamedChannel(n));
  s.times_s = times;
  s.frame_time_s = frame_time_s;
  s.values.resize(times.size() * names.size());
  for (std::size_t f = 0; f < times.size(); ++f)
    for (std::size_t c = 0; c < names.size(); ++c) s.values[f * names.size() + c] = values[c][f];
  return s;
}

double EvaluateKeys(const Channel& channel, double t) {
  const std::vector<Keyframe>& k = channel.keys();
  if (k.empty()) return 0;
  const double inf = std::numeric_limits<double>::infinity();
  // Outside the keys: the end values (the fitter writes constant extrapolation; others are not
  // what these tests check).
  if (channel.pre() != Extrapolation::kConstant || channel.post() != Extrapolation::kConstant)
    return inf;
  if (t < k.front().time_s) return k.front().ArrivingValue();
  if (t >= k.back().time_s) return k.back().value;
  std::size_t i = 0;
  while (!(t < k[i + 1].time_s)) ++i;
  const Keyframe& a = k[i];
  const Keyframe& b = k[i + 1];
  if (a.out_rule == TangentRule::kStep || b.in_rule == TangentRule::kStep) return a.value;
  // The cubic Hermite basis in u = (t - t0) / h, the slopes per second times h.
  const double h = b.time_s - a.time_s, u = (t - a.time_s) / h, u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * a.value + (u3 - 2 * u2 + u) * h * a.out_slope_per_s +
         (-2 * u3 + 3 * u2) * b.ArrivingValue() + (u3 - u2) * h * b.in_slope_per_s;
}

double WorstRatio(const Clip& clip, const Samples& samples, double rotation_tol,
                  double position_tol) {
  double worst = 0;
  for (std::size_t c = 0; c < samples.channels(); ++c) {
    const bool rotation = samples.infos[c].unit == "deg";
    const double tol = rotation ? rotation_tol : position_tol;
    for (std::size_t f = 0; f < samples.frames(); ++f) {
      if (std::isnan(samples.at(f, c))) continue;  // missing: not measured
      double e = EvaluateKeys(clip.channels[c], samples.times_s[f]) - samples.at(f, c);
      if (rotation) e = e - 360.0 * std::round(e / 360.0);
      const double r = std::fabs(e) / tol;
      if (!(r <= worst)) worst = std::isnan(r) ? INFINITY : r;
    }
  }
  return worst;
}

}  // namespace keyfit::testing
