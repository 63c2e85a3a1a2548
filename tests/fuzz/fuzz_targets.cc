// libFuzzer harnesses for every reader: any bytes give data or keyfit's error (ParseError, which
// names the place), never a crash, a hang, another exception or a huge allocation. One binary per
// reader is built from this file with -DKEYFIT_FUZZ_<READER> (make fuzz, with clang's libFuzzer);
// tests/fuzz/replay.cc runs the same function over the corpus in every ctest build.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fit/kinematics.h"
#include "io/asf.h"
#include "io/bvh.h"
#include "io/c3d.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/fbx.h"
#include "io/gltf.h"
#include "io/keyfile.h"

namespace {

std::string_view Text(const std::uint8_t* data, std::size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

}  // namespace

namespace keyfit::fuzz {

void Bvh(const std::uint8_t* data, std::size_t size) {
  try {
    const SampledFile f = ParseBvh(Text(data, size), "fuzz.bvh");
    // What the parser promises: frames x channels values, one time a frame.
    if (f.samples.values.size() != f.samples.frames() * f.samples.channels()) __builtin_trap();
  } catch (const ParseError&) {
  }
}

void Csv(const std::uint8_t* data, std::size_t size) {
  // The first byte chooses whether a frame time is given (for files without a time column).
  const double frame_time = size > 0 && (data[0] & 1) ? 0.1 : 0.0;
  try {
    const SampledFile f = ParseCsv(Text(data, size), "fuzz.csv", frame_time);
    if (f.samples.values.size() != f.samples.frames() * f.samples.channels()) __builtin_trap();
  } catch (const ParseError&) {
  }
}

void Asf(const std::uint8_t* data, std::size_t size) {
  try {
    const AsfSkeleton asf = ParseAsf(Text(data, size), "fuzz.asf");
    for (const Joint& j : asf.skeleton.joints)
      if (j.parent >= static_cast<int>(asf.skeleton.joints.size())) __builtin_trap();
  } catch (const ParseError&) {
  }
}

// AMC motion of a fixed small skeleton (a root and three bones with 3, 2 and 1 DOFs).
void Amc(const std::uint8_t* data, std::size_t size) {
  static const AsfSkeleton asf = ParseAsf(R"(:units
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
:bonedata
  begin
    name a
    direction 0 1 0
    length 2
    axis 0 0 10 XYZ
    dof rx ry rz
  end
  begin
    name b
    direction 1 0 0
    length 1
    axis 0 0 0 XYZ
    dof rx rz
  end
  begin
    name c
    direction 0 0 1
    length 1
    axis 30 0 0 XYZ
    dof ry
  end
:hierarchy
  begin
    root a
    a b c
  end
)",
                                          "fuzz.asf");
  try {
    const SampledFile f = ParseAmc(Text(data, size), "fuzz.amc", asf, 1.0 / 120);
    if (f.samples.values.size() != f.samples.frames() * f.samples.channels()) __builtin_trap();
  } catch (const ParseError&) {
  }
}

void KeyFileReader(const std::uint8_t* data, std::size_t size) {
  try {
    const KeyFile f = ParseKeyFile(Text(data, size), "fuzz.keys.json");
    for (const Channel& c : f.clip.channels) (void)c.Evaluate(0.5);
  } catch (const ParseError&) {
  }
}

void Gltf(const std::uint8_t* data, std::size_t size) {
  try {
    const GltfScene a =
        ParseGltf(std::string(reinterpret_cast<const char*>(data), size), "fuzz.glb");
    // What the reader promises: every track has as many outputs as keys need, and evaluates;
    // every animation's skeleton binds, samples and measures.
    for (const GltfAnimation& anim : a.animations) {
      for (const GltfTrack& t : anim.tracks) {
        if (t.values.size() != t.keys() * t.elements() * t.components()) __builtin_trap();
        std::vector<double> out(t.components());
        if (!t.times.empty()) t.Evaluate(0.5 * (t.times.front() + t.times.back()), out.data());
      }
      std::vector<ChannelInfo> infos;
      const Skeleton s = SkeletonOf(a, anim, &infos, true);
      const std::vector<double> v = SampleGltf(a, anim, {0.0, 0.25});
      if (v.size() != 2 * infos.size()) __builtin_trap();
      const Rig rig(s, infos);
      (void)MeasureTimes(anim);
    }
  } catch (const ParseError&) {
  } catch (const UnsupportedError&) {
  }
}

// C3D: bytes to points; the frame count can lie (checked against the size before allocating).
void C3d(const std::uint8_t* data, std::size_t size) {
  try {
    const C3dFile c = ParseC3d(Text(data, size), "fuzz.c3d");
    if (c.xyz.size() != c.frames * c.points() * 3) __builtin_trap();
    if (c.xyz.size() > size) __builtin_trap();  // every point holds at least 8 bytes of the file
    const SampledFile f = C3dSamples(c, "fuzz.c3d");
    f.samples.Validate();
  } catch (const ParseError&) {
  } catch (const InvalidArgument&) {  // Validate: e.g. a rate that makes times not increase
  }
}

// FBX, binary or ASCII: samples whose shape is what the reader promises, or its errors (a
// malformed file, one keyfit cannot carry, a take that is not there).
void Fbx(const std::uint8_t* data, std::size_t size) {
  try {
    const SampledFile f = ParseFbx(Text(data, size), "fuzz.fbx");
    if (f.samples.values.size() != f.samples.frames() * f.samples.channels()) __builtin_trap();
    const Rig rig(f.skeleton, f.samples.infos);
  } catch (const ParseError&) {
  } catch (const UnsupportedError&) {
  } catch (const InvalidArgument&) {
  }
}

}  // namespace keyfit::fuzz

#if defined(KEYFIT_FUZZ_BVH) || defined(KEYFIT_FUZZ_CSV) || defined(KEYFIT_FUZZ_KEYFILE) || \
    defined(KEYFIT_FUZZ_ASF) || defined(KEYFIT_FUZZ_AMC) || defined(KEYFIT_FUZZ_GLTF) ||    \
    defined(KEYFIT_FUZZ_C3D) || defined(KEYFIT_FUZZ_FBX)
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#if defined(KEYFIT_FUZZ_BVH)
  keyfit::fuzz::Bvh(data, size);
#elif defined(KEYFIT_FUZZ_CSV)
  keyfit::fuzz::Csv(data, size);
#elif defined(KEYFIT_FUZZ_ASF)
  keyfit::fuzz::Asf(data, size);
#elif defined(KEYFIT_FUZZ_AMC)
  keyfit::fuzz::Amc(data, size);
#elif defined(KEYFIT_FUZZ_GLTF)
  keyfit::fuzz::Gltf(data, size);
#elif defined(KEYFIT_FUZZ_C3D)
  keyfit::fuzz::C3d(data, size);
#elif defined(KEYFIT_FUZZ_FBX)
  keyfit::fuzz::Fbx(data, size);
#else
  keyfit::fuzz::KeyFileReader(data, size);
#endif
  return 0;
}
#endif
