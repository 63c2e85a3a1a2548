// FBX in: binary (6.1 to 7.7) and ASCII files, read by keyfit's own parser
// (io/detail/fbx_document.h). A take (animation stack) becomes samples at every frame of its
// range, a channel per animated DOF named after its node as BVH names them ("Hips.Xrotation",
// the rotations listed so that their product is the node's rotation in its rotation order), and
// the node hierarchy becomes the skeleton, each node's local transform as FBX defines it:
// translation, rotation offset and pivot, pre-rotation, rotation, inverse post-rotation, scaling
// offset and pivot, scaling (pivots and offsets folded into the translation: channels where the
// node rotates about a pivot). Curves are evaluated as the
// FBX SDK evaluates them: constant (standard or next), linear, and cubic Bezier with the keys'
// slopes and weights; before the first key and after the last, the curve's extrapolation
// (constant, repetition, repetition with offset, mirror, keep slope).
//
// Not carried (UnsupportedError, "unsupported"): spheric-XYZ rotation order, scale animated over
// the take, more than one animation layer with curves, an inherit type other than RSrs under a
// scaled parent, cubic keys in FBX 6 takes (which are read as FBX 7's animation stacks:
// UpgradeFbx6 in fbx.cc; linear and constant keys). The rest of the scene (meshes, skins,
// materials, cameras) is left out, said in a note.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "io/sampled.h"
#include "runtime/clip.h"

namespace keyfit {

struct FbxTakeInfo {
  std::string name;
  double start_s = 0, stop_s = 0;  // its frame range (LocalStart, LocalStop)
  std::size_t frames = 0;          // samples at the file's rate from start to stop
};

struct FbxInfo {
  int version = 0;  // 7400 for 7.4
  bool binary = true;
  double fps = 0;
  std::string fps_source;  // "TimeMode 11 (24 fps)", "CustomFrameRate"
  double unit_cm = 1;      // UnitScaleFactor: centimetres per unit
  std::string axes;        // "Y up, Z front (right-handed)"
  std::size_t nodes = 0;   // Models in the file
  std::vector<FbxTakeInfo> takes;
};

// What a file holds, for `keyfit info`. Throws ParseError for a malformed file.
FbxInfo ParseFbxInfo(std::string_view bytes, const std::string& path);
FbxInfo ReadFbxInfo(const std::string& path);

// The samples of one take: `take` by name ("" for the only one, or the active one where there are
// several; an unknown name is a UsageError listing them), at frame_time_s (0: the file's rate).
// A file with no animated node: ParseError "path: no animation: ...".
SampledFile ParseFbx(std::string_view bytes, const std::string& path, const std::string& take = "",
                     double frame_time_s = 0);
SampledFile ReadFbx(const std::string& path, const std::string& take = "", double frame_time_s = 0);

// FBX out: a binary FBX 7.4 of a skeleton and the keys of its channels (named JOINT.DOF as BVH
// names them): a LimbNode a joint (an End Site as PARENT_End), each joint's rotation channels as
// Lcl Rotation curves in the rotation order their listing makes, its axis frame and pre- and
// post-rotation as PreRotation and PostRotation, its rest rotation and scale as Lcl Rotation and
// Lcl Scaling; keys as cubic keys with user, broken tangents (each side's slope; weights 1/3, so
// the spans are keyfit's Hermite spans), linear spans as linear keys, steps as constant keys,
// extrapolations as FBX's; values as float32 (KeyValueFloat). One take, one layer.
// UnsupportedError for what FBX curves cannot hold here: quaternion or scale channels, two
// rotation channels about one axis.
struct FbxOutput {
  std::string path;  // for messages
  Skeleton skeleton;
  const Clip* clip = nullptr;
  std::string take = "Take 001";
  double start_s = 0, stop_s = 0, fps = 30;  // the take's range and rate
  double unit_cm = 1;                        // UnitScaleFactor
  AxisSystem axes;  // GlobalSettings': the coordinates the skeleton and clip are in
  std::string creator = "keyfit";
};
std::string FormatFbx(const FbxOutput& out);
// FBX's UnitScaleFactor (centimetres per unit) of a length unit keyfit names ("m", "cm", "mm",
// "in"); 0 for any other.
double FbxCentimetresPer(const std::string& length_unit) noexcept;
// Written atomically; `check` runs on the complete temporary file before it replaces `path`.
void WriteFbx(const std::string& path, const FbxOutput& out, const std::vector<std::string>& inputs,
              const std::function<void(const std::string& temporary)>& check = {});

}  // namespace keyfit
