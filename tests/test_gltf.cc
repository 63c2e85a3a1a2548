#include "test_gltf.h"

#include <meshoptimizer.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace keyfit::testing {
namespace {

using nlohmann::json;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("test: cannot open " + path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::uint32_t U32(const std::string& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

std::string DecodeBase64(const std::string& s) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string out;
  unsigned acc = 0;
  int bits = 0;
  for (char c : s) {
    const int v = value(c);
    if (v < 0) break;
    acc = (acc << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) out.push_back(static_cast<char>((acc >> (bits -= 8)) & 0xff));
  }
  return out;
}

// A node's matrix; three.js's Matrix4.compose takes the quaternion (x y z w) as it is.
Eigen::Matrix4d Trs(const double* t, const double* q, const double* s, TestPlayer player) {
  Eigen::Matrix3d r;
  if (player == TestPlayer::kThreeJs) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  } else {
    r = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
  }
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r * Eigen::Vector3d(s[0], s[1], s[2]).asDiagonal();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(t[0], t[1], t[2]);
  return m;
}

}  // namespace

std::map<std::pair<int, bool>, std::size_t> OutputTypes(const TestGltf& g, std::size_t a,
                                                        const std::string& path) {
  std::map<std::pair<int, bool>, std::size_t> types;
  const nlohmann::json& anim = g.json["animations"][a];
  for (const nlohmann::json& c : anim["channels"]) {
    if (c["target"]["path"] != path) continue;
    const std::size_t sampler = c["sampler"].get<std::size_t>();
    const nlohmann::json& out =
        g.json["accessors"][anim["samplers"][sampler]["output"].get<std::size_t>()];
    ++types[{out["componentType"].get<int>(), out.value("normalized", false)}];
  }
  return types;
}

TestGltf ReadTestGltf(const std::string& path) {
  const std::string bytes = Slurp(path);
  TestGltf g;
  std::string bin;
  if (bytes.size() >= 12 && U32(bytes, 0) == 0x46546C67) {
    const std::size_t length = U32(bytes, 12);
    g.json = json::parse(bytes.substr(20, length));
    if (bytes.size() > 20 + length + 8) bin = bytes.substr(28 + length, U32(bytes, 20 + length));
  } else {
    g.json = json::parse(bytes);
  }
  for (const json& b : g.json.value("buffers", json::array())) {
    if (b.contains("extensions") && b["extensions"].contains("EXT_meshopt_compression")) {
      g.buffers.emplace_back(b["byteLength"].get<std::size_t>(), '\0');  // filled below
      continue;
    }
    if (!b.contains("uri")) {
      g.buffers.push_back(bin);
      continue;
    }
    const std::string uri = b["uri"];
    if (uri.rfind("data:", 0) == 0)
      g.buffers.push_back(DecodeBase64(uri.substr(uri.find(',') + 1)));
    else
      g.buffers.push_back(Slurp((std::filesystem::path(path).parent_path() / uri).string()));
  }
  // EXT_meshopt_compression (ATTRIBUTES): meshoptimizer's decoder and filters, as the extension's
  // reference decoder is, each view into its place in the fallback buffer.
  for (const json& v : g.json.value("bufferViews", json::array())) {
    if (!v.contains("extensions") || !v["extensions"].contains("EXT_meshopt_compression")) continue;
    const json& e = v["extensions"]["EXT_meshopt_compression"];
    if (e.value("mode", "") != "ATTRIBUTES") throw std::runtime_error("test: meshopt mode");
    const std::size_t count = e["count"], stride = e["byteStride"];
    std::string& to = g.buffers[v["buffer"].get<std::size_t>()];
    unsigned char* dest = reinterpret_cast<unsigned char*>(&to[v.value("byteOffset", 0)]);
    const std::string& from = g.buffers[e["buffer"].get<std::size_t>()];
    if (meshopt_decodeVertexBuffer(
            dest, count, stride,
            reinterpret_cast<const unsigned char*>(from.data()) + e.value("byteOffset", 0),
            e["byteLength"]) != 0)
      throw std::runtime_error("test: meshopt bytes do not decode");
    const std::string filter = e.value("filter", "NONE");
    if (filter == "QUATERNION") meshopt_decodeFilterQuat(dest, count, stride);
    if (filter == "EXPONENTIAL") meshopt_decodeFilterExp(dest, count, stride);
  }
  return g;
}

std::vector<double> TestAccessor(const TestGltf& g, int index) {
  const json& a = g.json["accessors"][static_cast<std::size_t>(index)];
  const std::string type = a["type"];
  const std::size_t n = type == "SCALAR" ? 1
                        : type == "VEC2" ? 2
                        : type == "VEC3" ? 3
                        : type == "VEC4" ? 4
                                         : 16;
  const int ct = a["componentType"];
  const std::size_t size = ct == 5126 || ct == 5125 ? 4 : ct == 5122 || ct == 5123 ? 2 : 1;
  const std::size_t count = a["count"];
  std::vector<double> out(count * n, 0.0);
  const bool normalized = a.value("normalized", false);
  auto component = [&](const char* p) {
    double x = 0;
    if (ct == 5126) {
      float f;
      std::memcpy(&f, p, 4);
      x = f;
    } else if (ct == 5122) {
      std::int16_t s;
      std::memcpy(&s, p, 2);
      x = normalized ? std::max(s / 32767.0, -1.0) : s;
    } else if (ct == 5123) {
      std::uint16_t s;
      std::memcpy(&s, p, 2);
      x = normalized ? s / 65535.0 : s;
    } else if (ct == 5120) {
      x = normalized ? std::max(static_cast<std::int8_t>(*p) / 127.0, -1.0)
                     : static_cast<std::int8_t>(*p);
    } else if (ct == 5121) {
      x = normalized ? static_cast<unsigned char>(*p) / 255.0 : static_cast<unsigned char>(*p);
    } else {
      std::uint32_t u;
      std::memcpy(&u, p, 4);
      x = u;
    }
    return x;
  };
  auto bytes = [&](const json& view, std::size_t offset) {
    const json& v = g.json["bufferViews"][view.get<std::size_t>()];
    return g.buffers[v.value("buffer", 0)].data() + v.value("byteOffset", 0) + offset;
  };
  if (a.contains("bufferView")) {
    const json& v = g.json["bufferViews"][a["bufferView"].get<std::size_t>()];
    const std::size_t stride = v.value("byteStride", n * size);
    const char* base = bytes(a["bufferView"], a.value("byteOffset", 0));
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t c = 0; c < n; ++c) out[i * n + c] = component(base + i * stride + c * size);
  }
  if (a.contains("sparse")) {  // the elements it names replaced by its values
    const json& s = a["sparse"];
    const int ict = s["indices"]["componentType"];
    const std::size_t isize = ict == 5125 ? 4 : ict == 5123 ? 2 : 1;
    const char* ip = bytes(s["indices"]["bufferView"], s["indices"].value("byteOffset", 0));
    const char* vp = bytes(s["values"]["bufferView"], s["values"].value("byteOffset", 0));
    for (std::size_t k = 0; k < s["count"].get<std::size_t>(); ++k) {
      std::uint32_t e = 0;
      std::memcpy(&e, ip + k * isize, isize);  // little-endian
      for (std::size_t c = 0; c < n; ++c) out[e * n + c] = component(vp + (k * n + c) * size);
    }
  }
  return out;
}

std::vector<TestSampler> TestSamplers(const TestGltf& g, int animation) {
  std::vector<TestSampler> out;
  const json& a = g.json["animations"][static_cast<std::size_t>(animation)];
  for (const json& c : a["channels"]) {
    if (!c["target"].contains("node")) continue;
    const json& s = a["samplers"][c["sampler"].get<std::size_t>()];
    TestSampler t;
    t.node = c["target"]["node"];
    t.path = c["target"]["path"];
    if (t.path != "translation" && t.path != "rotation" && t.path != "scale" && t.path != "weights")
      continue;
    t.interpolation = s.value("interpolation", "LINEAR");
    t.times = TestAccessor(g, s["input"]);
    t.values = TestAccessor(g, s["output"]);
    const std::size_t elements = t.interpolation == "CUBICSPLINE" ? 3 : 1;
    t.width = t.values.size() / (t.times.size() * elements);
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<double> TestEvaluate(const TestSampler& s, double time, TestPlayer player) {
  const bool three = player == TestPlayer::kThreeJs;
  const std::size_t n = s.width;
  const bool cubic = s.interpolation == "CUBICSPLINE";
  const bool rotation = s.path == "rotation";
  auto element = [&](std::size_t key, std::size_t which) {  // which: 0 in, 1 value, 2 out
    const std::size_t e = cubic ? key * 3 + which : key;
    return std::vector<double>(s.values.begin() + static_cast<long>(e * n),
                               s.values.begin() + static_cast<long>((e + 1) * n));
  };
  auto normalized = [&](std::vector<double> v) {
    if (rotation && !three) {
      const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
      for (double& x : v) x /= norm;
    }
    return v;
  };
  const std::size_t K = s.times.size();
  if (time <= s.times.front() && !(three && K > 1 && time == s.times.front()))
    return normalized(element(0, 1));
  if (time >= s.times.back()) return normalized(element(K - 1, 1));
  std::size_t k = 0;
  while (s.times[k + 1] <= time) ++k;
  const double td = s.times[k + 1] - s.times[k], u = (time - s.times[k]) / td;
  const std::vector<double> v0 = element(k, 1), v1 = element(k + 1, 1);
  if (s.interpolation == "STEP") return normalized(v0);
  std::vector<double> out(n);
  if (!cubic) {
    if (rotation && three) {  // slerpFlat
      if (v0 == v1) return v0;
      std::vector<double> b = v1;
      double dot = 0;
      for (std::size_t i = 0; i < 4; ++i) dot += v0[i] * b[i];
      if (dot < 0) {
        for (double& x : b) x = -x;
        dot = -dot;
      }
      double w0 = 1 - u, w1 = u;
      if (dot < 0.9995) {
        const double theta = std::acos(dot);
        w0 = std::sin((1 - u) * theta) / std::sin(theta);
        w1 = std::sin(u * theta) / std::sin(theta);
      }
      double norm = 0;
      for (std::size_t i = 0; i < 4; ++i) norm += std::pow(out[i] = w0 * v0[i] + w1 * b[i], 2);
      if (dot >= 0.9995)
        for (double& x : out) x /= std::sqrt(norm);
      return out;
    }
    if (rotation) {
      const Eigen::Quaterniond a(v0[3], v0[0], v0[1], v0[2]), b(v1[3], v1[0], v1[1], v1[2]);
      const Eigen::Quaterniond q = a.slerp(u, b).normalized();
      return {q.x(), q.y(), q.z(), q.w()};
    }
    for (std::size_t i = 0; i < n; ++i) out[i] = v0[i] + u * (v1[i] - v0[i]);
    return out;
  }
  const std::vector<double> b0 = element(k, 2), a1 = element(k + 1, 0);
  const double u2 = u * u, u3 = u2 * u;
  for (std::size_t i = 0; i < n; ++i)
    out[i] = (2 * u3 - 3 * u2 + 1) * v0[i] + td * (u3 - 2 * u2 + u) * b0[i] +
             (-2 * u3 + 3 * u2) * v1[i] + td * (u3 - u2) * a1[i];
  if (rotation && three) {  // GLTFCubicSplineQuaternionInterpolant normalizes between keys
    const double norm =
        std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
    for (double& x : out) x /= norm;
  }
  return normalized(out);
}

TestScenePose TestPlay(const TestGltf& g, int animation, double t, TestPlayer player) {
  const json& nodes = g.json["nodes"];
  const std::size_t N = nodes.size();
  TestScenePose pose;
  pose.local.resize(N);
  pose.world.resize(N);
  pose.weights.resize(N);
  std::vector<std::vector<double>> trs(N);
  for (std::size_t i = 0; i < N; ++i) {
    const json& n = nodes[i];
    std::vector<double> v = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1};
    if (n.contains("matrix")) {
      Eigen::Matrix4d m;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m(r, c) = n["matrix"][static_cast<std::size_t>(c * 4 + r)];
      pose.local[i] = m;
      trs[i].clear();
    } else {
      for (int k = 0; k < 3; ++k) v[k] = n.value("translation", json::array({0, 0, 0}))[k];
      for (int k = 0; k < 4; ++k) v[3 + k] = n.value("rotation", json::array({0, 0, 0, 1}))[k];
      for (int k = 0; k < 3; ++k) v[7 + k] = n.value("scale", json::array({1, 1, 1}))[k];
      trs[i] = v;
    }
    if (n.contains("mesh")) {
      const json& mesh = g.json["meshes"][n["mesh"].get<std::size_t>()];
      const std::size_t targets = mesh["primitives"][0].value("targets", json::array()).size();
      pose.weights[i].assign(targets, 0.0);
      for (const json* w : {mesh.contains("weights") ? &mesh["weights"] : nullptr,
                            n.contains("weights") ? &n["weights"] : nullptr})
        if (w)
          for (std::size_t k = 0; k < targets && k < w->size(); ++k) pose.weights[i][k] = (*w)[k];
    }
  }
  if (animation >= 0)
    for (const TestSampler& s : TestSamplers(g, animation)) {
      const std::vector<double> v = TestEvaluate(s, t, player);
      std::vector<double>& node = trs[static_cast<std::size_t>(s.node)];
      if (s.path == "weights") {
        pose.weights[static_cast<std::size_t>(s.node)] = v;
        continue;
      }
      const std::size_t at = s.path == "translation" ? 0 : s.path == "rotation" ? 3 : 7;
      std::copy(v.begin(), v.end(), node.begin() + static_cast<long>(at));
    }
  for (std::size_t i = 0; i < N; ++i)
    if (!trs[i].empty()) pose.local[i] = Trs(&trs[i][0], &trs[i][3], &trs[i][7], player);
  std::vector<int> parent(N, -1);
  for (std::size_t i = 0; i < N; ++i)
    for (const json& c : nodes[i].value("children", json::array()))
      parent[c.get<std::size_t>()] = static_cast<int>(i);
  std::vector<bool> done(N, false);
  for (std::size_t pass = 0; pass < N; ++pass)
    for (std::size_t i = 0; i < N; ++i) {
      if (done[i]) continue;
      const int p = parent[i];
      if (p >= 0 && !done[static_cast<std::size_t>(p)]) continue;
      pose.world[i] =
          p < 0 ? pose.local[i] : pose.world[static_cast<std::size_t>(p)] * pose.local[i];
      done[i] = true;
    }
  return pose;
}

std::vector<Eigen::Vector3d> TestCorners(const TestGltf& g, int node) {
  const json& n = g.json["nodes"][static_cast<std::size_t>(node)];
  if (!n.contains("mesh") || n.contains("skin")) return {};
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const json& p : g.json["meshes"][n["mesh"].get<std::size_t>()]["primitives"]) {
    const json& a = g.json["accessors"][p["attributes"]["POSITION"].get<std::size_t>()];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], a["min"][k].get<double>());
      hi[k] = std::max(hi[k], a["max"][k].get<double>());
    }
  }
  std::vector<Eigen::Vector3d> out;
  for (int k = 0; k < 8; ++k)
    out.emplace_back(k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]);
  return out;
}

}  // namespace keyfit::testing
