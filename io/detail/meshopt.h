// glTF's EXT_meshopt_compression through meshoptimizer (Debian's libmeshoptimizer-dev): the vertex
// and index codecs and the filters, for decoding any file's compressed buffer views and for
// writing keyfit's animation data compressed. Private to io/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace keyfit::detail {

// What is wrong with a compressed view's mode, filter, count and stride ("" when nothing).
std::string MeshoptCheck(const std::string& mode, const std::string& filter, std::size_t count,
                         std::size_t stride);

// Decodes `size` bytes at `src` (EXT_meshopt_compression's mode "ATTRIBUTES", "TRIANGLES" or
// "INDICES") into count * stride bytes at `dest`, then undoes `filter` ("NONE", "OCTAHEDRAL",
// "QUATERNION", "EXPONENTIAL"; ATTRIBUTES only). Returns "" on success, else what is wrong.
std::string MeshoptDecode(const std::string& mode, const std::string& filter,
                          const unsigned char* src, std::size_t size, std::size_t count,
                          std::size_t stride, unsigned char* dest);

// The vertex codec's bytes for count elements of `stride` bytes (a multiple of 4, at most 256).
std::string MeshoptEncodeAttributes(const std::string& raw, std::size_t count, std::size_t stride);

// Unit quaternions (x y z w per element) as the QUATERNION filter's int16 words with `bits` bits
// (4 to 16), each chosen among the neighbours of meshoptimizer's own encoding for the decoded
// rotation nearest the given one and nearest unit length (clients that do not normalize see the
// rotation the specification's evaluation sees).
std::vector<std::int16_t> QuaternionFilter(const std::vector<double>& xyzw, int bits);
// The normalized int16 components (four per word group) the filter's decoder gives for `words`.
std::vector<std::int16_t> UnfilterQuaternion(const std::vector<std::int16_t>& words);

// Floats, `width` per element, as the EXPONENTIAL filter's words with `bits` mantissa bits
// (1 to 24; an exponent shared by an element's components; meshoptimizer 0.18 wraps 24-bit
// mantissas that round up to 2^23, so keyfit uses 23 at most).
std::vector<std::uint32_t> ExponentialFilter(const std::vector<double>& values, std::size_t width,
                                             int bits);
// The floats the filter's decoder gives for `words`.
std::vector<float> UnfilterExponential(const std::vector<std::uint32_t>& words, std::size_t width);

}  // namespace keyfit::detail
