#include "io/detail/meshopt.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

namespace keyfit::detail {

std::string MeshoptCheck(const std::string& mode, const std::string& filter, std::size_t count,
                         std::size_t stride) {
  // meshoptimizer asserts on arguments out of its range: they are checked here first.
  if (mode == "ATTRIBUTES") {
    if (stride == 0 || stride > 256 || stride % 4)
      return "byteStride " + std::to_string(stride) + " (ATTRIBUTES: a multiple of 4, up to 256)";
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4)
      return "byteStride " + std::to_string(stride) + " (" + mode + ": 2 or 4)";
    if (mode == "TRIANGLES" && count % 3)
      return "count " + std::to_string(count) + " (TRIANGLES: a multiple of 3)";
  } else {
    return "mode '" + mode + "' (ATTRIBUTES, TRIANGLES or INDICES)";
  }
  if (filter == "NONE") return "";
  if (filter != "OCTAHEDRAL" && filter != "QUATERNION" && filter != "EXPONENTIAL")
    return "filter '" + filter + "' (NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL)";
  if (mode != "ATTRIBUTES") return "filter " + filter + " on mode " + mode + " (ATTRIBUTES only)";
  if (filter == "OCTAHEDRAL" && stride != 4 && stride != 8)
    return "OCTAHEDRAL needs byteStride 4 or 8";
  if (filter == "QUATERNION" && stride != 8) return "QUATERNION needs byteStride 8";
  return "";
}

std::string MeshoptDecode(const std::string& mode, const std::string& filter,
                          const unsigned char* src, std::size_t size, std::size_t count,
                          std::size_t stride, unsigned char* dest) {
  const std::string wrong = MeshoptCheck(mode, filter, count, stride);
  if (!wrong.empty()) return wrong;
  const int rc = mode == "ATTRIBUTES" ? meshopt_decodeVertexBuffer(dest, count, stride, src, size)
                 : mode == "TRIANGLES"
                     ? meshopt_decodeIndexBuffer(dest, count, stride, src, size)
                     : meshopt_decodeIndexSequence(dest, count, stride, src, size);
  if (rc != 0) return "the compressed bytes do not decode";
  if (filter == "OCTAHEDRAL") meshopt_decodeFilterOct(dest, count, stride);
  if (filter == "QUATERNION") meshopt_decodeFilterQuat(dest, count, stride);
  if (filter == "EXPONENTIAL") meshopt_decodeFilterExp(dest, count, stride);
  return "";
}

std::string MeshoptEncodeAttributes(const std::string& raw, std::size_t count, std::size_t stride) {
  std::string out(meshopt_encodeVertexBufferBound(count, stride), '\0');
  out.resize(meshopt_encodeVertexBuffer(reinterpret_cast<unsigned char*>(out.data()), out.size(),
                                        raw.data(), count, stride));
  return out;
}

std::vector<std::int16_t> QuaternionFilter(const std::vector<double>& xyzw, int bits) {
  const std::size_t n = xyzw.size() / 4;
  std::vector<float> f(xyzw.begin(), xyzw.end());
  std::vector<std::int16_t> words(n * 4);
  meshopt_encodeFilterQuat(words.data(), n, 8, bits, f.data());
  const int range = (1 << (bits - 1)) - 1;
  for (std::size_t k = 0; k < n; ++k) {
    const double* q = &xyzw[k * 4];
    double norm = 0;
    for (int c = 0; c < 4; ++c) norm += q[c] * q[c];
    norm = std::sqrt(norm);
    std::int16_t* w = &words[k * 4];
    // The 27 choices (each of the three stored components one step down, kept or up), decoded
    // together; a choice's cost is what it turns a lever of unit length by (the rotation's
    // distance) and stretches it by (twice the length's error).
    std::array<std::int16_t, 27 * 4> c;
    std::array<bool, 27> inside;
    for (int choice = 0; choice < 27; ++choice) {
      std::int16_t* x = &c[static_cast<std::size_t>(choice) * 4];
      std::copy(w, w + 4, x);
      inside[static_cast<std::size_t>(choice)] = true;
      for (int i = 0, code = choice; i < 3; ++i, code /= 3) {
        const int v = x[i] + code % 3 - 1;
        inside[static_cast<std::size_t>(choice)] =
            inside[static_cast<std::size_t>(choice)] && v >= -range && v <= range;
        x[i] = static_cast<std::int16_t>(std::clamp(v, -range, range));
      }
    }
    std::array<std::int16_t, 27 * 4> d = c;
    meshopt_decodeFilterQuat(d.data(), 27, 8);
    int best = 13;  // no step: meshoptimizer's own encoding
    double best_cost = std::numeric_limits<double>::infinity();
    for (int choice = 0; choice < 27; ++choice) {
      if (!inside[static_cast<std::size_t>(choice)]) continue;
      const std::int16_t* x = &d[static_cast<std::size_t>(choice) * 4];
      double e[4], len = 0, dot = 0;
      for (int i = 0; i < 4; ++i) {
        e[i] = std::max(x[i] / 32767.0, -1.0);
        len += e[i] * e[i];
        dot += e[i] * q[i];
      }
      len = std::sqrt(len);
      const double s = dot < 0 ? -1 : 1;
      double chord = 0;
      for (int i = 0; i < 4; ++i) {
        const double r = e[i] / len - s * q[i] / norm;
        chord += r * r;
      }
      const double cost = 2 * std::sqrt(chord) + 2 * std::abs(len - 1);
      if (cost < best_cost) best_cost = cost, best = choice;
    }
    std::copy(&c[static_cast<std::size_t>(best) * 4], &c[static_cast<std::size_t>(best) * 4] + 4,
              w);
  }
  return words;
}

std::vector<std::int16_t> UnfilterQuaternion(const std::vector<std::int16_t>& words) {
  std::vector<std::int16_t> out = words;
  meshopt_decodeFilterQuat(out.data(), out.size() / 4, 8);
  return out;
}

std::vector<std::uint32_t> ExponentialFilter(const std::vector<double>& values, std::size_t width,
                                             int bits) {
  std::vector<float> f(values.begin(), values.end());
  std::vector<std::uint32_t> words(f.size());
  meshopt_encodeFilterExp(words.data(), f.size() / width, width * 4, bits, f.data());
  return words;
}

std::vector<float> UnfilterExponential(const std::vector<std::uint32_t>& words, std::size_t width) {
  std::vector<std::uint32_t> w = words;
  meshopt_decodeFilterExp(w.data(), w.size() / width, width * 4);
  std::vector<float> out(w.size());
  std::memcpy(out.data(), w.data(), w.size() * 4);
  return out;
}

}  // namespace keyfit::detail
