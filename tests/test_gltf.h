// A glTF reader and player of the tests' own, written from the specification (its JSON read with
// nlohmann, Appendix C's interpolation, TRS and matrix nodes, forward kinematics with Eigen's
// 4x4 matrices), independent of io/gltf: what a client sees, to check keyfit's files against.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace keyfit::testing {

struct TestGltf {
  nlohmann::json json;
  std::vector<std::string> buffers;  // resolved: the .glb BIN chunk, data: URIs, files beside it
};
TestGltf ReadTestGltf(const std::string& path);

// The outputs of animation a's channels of `path` ("rotation", "weights", ...), counted by their
// accessor's componentType and normalized flag.
std::map<std::pair<int, bool>, std::size_t> OutputTypes(const TestGltf& g, std::size_t a,
                                                        const std::string& path);

// An accessor's elements as doubles (float, or normalized integers as the specification maps
// them; byteStride honoured; no sparse).
std::vector<double> TestAccessor(const TestGltf& g, int index);

struct TestSampler {
  int node = -1;
  std::string path;           // translation, rotation, scale, weights
  std::string interpolation;  // STEP, LINEAR, CUBICSPLINE
  std::size_t width = 0;      // components per element
  std::vector<double> times, values;
};
std::vector<TestSampler> TestSamplers(const TestGltf& g, int animation);

// Who plays the file: the specification (Appendix C) or three.js r187 as it is, which poses a
// rotation's key value without normalizing it (before the first key, from the last on, STEP), and
// between LINEAR keys slerps without normalizing unless the keys' dot product is 0.9995 or more
// (Quaternion.slerpFlat), and makes a node's matrix of the quaternion as it is (Matrix4.compose).
enum class TestPlayer { kSpecification, kThreeJs };

// The sampler's output at time t (for the specification: rotations normalized, LINEAR rotations
// by Eigen's slerp).
std::vector<double> TestEvaluate(const TestSampler& s, double t,
                                 TestPlayer player = TestPlayer::kSpecification);

// Every node's world matrix and morph weights with `animation` applied at time t (-1: the rest
// pose).
struct TestScenePose {
  std::vector<Eigen::Matrix4d> world;
  std::vector<Eigen::Matrix4d> local;
  std::vector<std::vector<double>> weights;
};
TestScenePose TestPlay(const TestGltf& g, int animation, double t,
                       TestPlayer player = TestPlayer::kSpecification);

// The corners of node i's mesh bounds (POSITION min and max) in its space; empty without a
// (rigid) mesh.
std::vector<Eigen::Vector3d> TestCorners(const TestGltf& g, int node);

}  // namespace keyfit::testing
