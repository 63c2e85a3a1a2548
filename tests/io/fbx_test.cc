#include "io/fbx.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "convert/fit.h"
#include "convert/info.h"
#include "convert/verify.h"
#include "fit/kinematics.h"
#include "io/asf.h"
#include "io/bvh.h"
#include "io/error.h"
#include "io/keyfile.h"
#include "io/text.h"
#include "test_util.h"

namespace keyfit {
namespace {

constexpr double kTicks = 46186158000.0;
constexpr double kPi = 3.14159265358979323846;

std::string Ticks(double seconds) { return std::to_string(std::llround(seconds * kTicks)); }

// --- an ASCII FBX 7.4 written here, as the FBX SDK writes one -----------------------------------

struct Key {
  double t, v;
  std::uint32_t flags;  // 4 linear, 8 cubic, 2 constant (| 0x100 next)
  float right_slope = 0, left_slope = 0;
  double right_weight = 1.0 / 3, left_weight = 1.0 / 3;  // with flags 0x01000000 / 0x02000000
};

std::int32_t Bits(float f) {
  std::int32_t i;
  std::memcpy(&i, &f, 4);
  return i;
}

std::string CurveText(long long id, const std::vector<Key>& keys) {
  std::string times, values, flags, data, counts;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const std::string sep = k ? "," : "";
    times += sep + Ticks(keys[k].t);
    values += sep + detail::FormatShortest(keys[k].v);
    flags += sep + std::to_string(keys[k].flags);
    const std::uint32_t w = static_cast<std::uint32_t>(std::lround(keys[k].right_weight * 9999)) |
                            static_cast<std::uint32_t>(std::lround(keys[k].left_weight * 9999))
                                << 16;
    data += sep + std::to_string(Bits(keys[k].right_slope)) + "," +
            std::to_string(Bits(keys[k].left_slope)) + "," +
            std::to_string(static_cast<std::int32_t>(w)) + ",0";
    counts += sep + "1";
  }
  const std::string n = std::to_string(keys.size());
  return "\tAnimationCurve: " + std::to_string(id) + ", \"AnimCurve::\", \"\" {\n\t\tDefault: 0\n" +
         "\t\tKeyVer: 4009\n\t\tKeyTime: *" + n + " {\n\t\t\ta: " + times + "\n\t\t}\n" +
         "\t\tKeyValueFloat: *" + n + " {\n\t\t\ta: " + values + "\n\t\t}\n" +
         "\t\tKeyAttrFlags: *" + n + " {\n\t\t\ta: " + flags + "\n\t\t}\n" +
         "\t\tKeyAttrDataFloat: *" + std::to_string(4 * keys.size()) + " {\n\t\t\ta: " + data +
         "\n\t\t}\n\t\tKeyAttrRefCount: *" + n + " {\n\t\t\ta: " + counts + "\n\t\t}\n\t}\n";
}

// Root (pre-rotated 90 degrees about Z, translated along X by a linear curve) > Arm (10 along X,
// rotation order ZXY, rotated about Z by a cubic curve, about X by constant keys) > Tip (5 along
// X). 24 fps, a take of 1 s. `extra` goes into Root's Properties70; `layers` 2 adds a second layer
// with a curve of its own.
std::string Scene(const std::vector<Key>& root_x, const std::vector<Key>& arm_z,
                  const std::vector<Key>& arm_x, const std::string& extra = "", int layers = 1,
                  const std::string& takes = "", const std::string& arm_extra = "") {
  std::string s = "; FBX 7.4.0 project file\nFBXHeaderExtension:  {\n\tFBXVersion: 7400\n}\n";
  s += "GlobalSettings:  {\n\tVersion: 1000\n\tProperties70:  {\n"
       "\t\tP: \"UpAxis\", \"int\", \"Integer\", \"\",1\n"
       "\t\tP: \"UnitScaleFactor\", \"double\", \"Number\", \"\",1\n"
       "\t\tP: \"TimeMode\", \"enum\", \"\", \"\",11\n\t}\n}\n";
  s += "Objects:  {\n";
  s += "\tModel: 1, \"Model::Root\", \"LimbNode\" {\n\t\tProperties70:  {\n"
       "\t\t\tP: \"RotationActive\", \"bool\", \"\", \"\",1\n"
       "\t\t\tP: \"PreRotation\", \"Vector3D\", \"Vector\", \"\",0,0,90\n" +
       extra + "\t\t}\n\t}\n";
  s += "\tModel: 2, \"Model::Arm\", \"LimbNode\" {\n\t\tProperties70:  {\n"
       "\t\t\tP: \"RotationActive\", \"bool\", \"\", \"\",1\n"
       "\t\t\tP: \"RotationOrder\", \"enum\", \"\", \"\",4\n"
       "\t\t\tP: \"Lcl Translation\", \"Lcl Translation\", \"\", \"A\",10,0,0\n" +
       arm_extra + "\t\t}\n\t}\n";
  s += "\tModel: 3, \"Model::Tip\", \"LimbNode\" {\n\t\tProperties70:  {\n"
       "\t\t\tP: \"Lcl Translation\", \"Lcl Translation\", \"\", \"A\",5,0,0\n\t\t}\n\t}\n";
  s += "\tModel: 4, \"Model::Camera\", \"Camera\" {\n\t}\n";
  s += "\tAnimationStack: 10, \"AnimStack::Take 001\", \"\" {\n\t\tProperties70:  {\n"
       "\t\t\tP: \"LocalStop\", \"KTime\", \"Time\", \"\"," +
       Ticks(1) + "\n\t\t}\n\t}\n";
  s += takes;
  s += "\tAnimationLayer: 11, \"AnimLayer::BaseLayer\", \"\" {\n\t}\n";
  if (layers > 1) s += "\tAnimationLayer: 12, \"AnimLayer::Second\", \"\" {\n\t}\n";
  s += "\tAnimationCurveNode: 20, \"AnimCurveNode::T\", \"\" {\n\t}\n";
  s += "\tAnimationCurveNode: 21, \"AnimCurveNode::R\", \"\" {\n\t}\n";
  if (layers > 1) s += "\tAnimationCurveNode: 22, \"AnimCurveNode::R\", \"\" {\n\t}\n";
  s += CurveText(30, root_x) + CurveText(31, arm_z) + CurveText(32, arm_x);
  if (layers > 1) s += CurveText(33, arm_x);
  s += "}\nConnections:  {\n"
       "\tC: \"OO\",1,0\n\tC: \"OO\",2,1\n\tC: \"OO\",3,2\n\tC: \"OO\",4,0\n"
       "\tC: \"OO\",11,10\n\tC: \"OO\",20,11\n\tC: \"OO\",21,11\n"
       "\tC: \"OP\",20,1, \"Lcl Translation\"\n\tC: \"OP\",21,2, \"Lcl Rotation\"\n"
       "\tC: \"OP\",30,20, \"d|X\"\n\tC: \"OP\",31,21, \"d|Z\"\n\tC: \"OP\",32,21, \"d|X\"\n";
  if (layers > 1)
    s += "\tC: \"OO\",12,10\n\tC: \"OO\",22,12\n\tC: \"OP\",22,2, \"Lcl Rotation\"\n"
         "\tC: \"OP\",33,22, \"d|Y\"\n";
  s += "}\n";
  return s;
}

const std::vector<Key> kRootX = {{0, 0, 4}, {0.5, 10, 4}, {1, 4, 4}};
const std::vector<Key> kArmZ = {{0, 0, 8, 30, -60}, {1, 45, 8, 0, 0}};
const std::vector<Key> kArmX = {{0, 5, 2 | 0x100}, {0.25, 7, 2}, {0.75, -3, 2}};

// The cubic span from (0, v0) to (1, v1) with slopes per second over dt seconds, unweighted: the
// Hermite form.
double Hermite(double v0, double v1, double s0, double s1, double dt, double x) {
  const double h00 = 2 * x * x * x - 3 * x * x + 1, h10 = x * x * x - 2 * x * x + x;
  const double h01 = -2 * x * x * x + 3 * x * x, h11 = x * x * x - x * x;
  return h00 * v0 + h10 * s0 * dt + h01 * v1 + h11 * s1 * dt;
}

std::size_t Channel(const SampledFile& f, const std::string& name) {
  for (std::size_t c = 0; c < f.samples.infos.size(); ++c)
    if (f.samples.infos[c].name == name) return c;
  ADD_FAILURE() << "no channel " << name;
  return 0;
}

TEST(FbxTest, ReadsTheSkeletonChannelsAndCurvesAsTheFormatDefinesThem) {
  const SampledFile f = ParseFbx(Scene(kRootX, kArmZ, kArmX), "scene.fbx");
  ASSERT_EQ(f.skeleton.joints.size(), 3u);  // the camera is not a joint
  EXPECT_EQ(f.skeleton.joints[1].name, "Arm");
  EXPECT_EQ(f.skeleton.joints[2].parent, 1);
  EXPECT_EQ(f.length_unit, "cm");
  ASSERT_EQ(f.samples.frames(), 25u);  // 0 to 1 s at 24 fps
  EXPECT_DOUBLE_EQ(f.samples.frame_time_s, 1.0 / 24);
  // ZXY (Z applied first): R = Ry Rx Rz, listed Y X Z.
  std::vector<std::string> names;
  for (const ChannelInfo& c : f.samples.infos) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"Root.Xposition", "Root.Yposition", "Root.Zposition",
                                             "Arm.Yrotation", "Arm.Xrotation", "Arm.Zrotation"}));
  const std::size_t n = f.samples.channels();
  for (std::size_t k = 0; k < f.samples.frames(); ++k) {
    const double t = static_cast<double>(k) / 24;
    const double* v = &f.samples.values[k * n];
    const double x = t <= 0.5 ? 20 * t : 10 - 12 * (t - 0.5);
    EXPECT_NEAR(v[Channel(f, "Root.Xposition")], x, 1e-9) << t;
    EXPECT_NEAR(v[Channel(f, "Arm.Zrotation")], Hermite(0, 45, 30, -60, 1, t), 1e-5) << t;
    // Constant next: the next key's value after the key, its own on it; standard: its own.
    const double held = t == 0 ? 5 : t < 0.25 ? 7 : t < 0.75 ? 7 : -3;
    EXPECT_DOUBLE_EQ(v[Channel(f, "Arm.Xrotation")], held) << t;
    EXPECT_DOUBLE_EQ(v[Channel(f, "Arm.Yrotation")], 0);
  }
}

TEST(FbxTest, WorldPositionsFollowPreRotationsAndTheRotationOrder) {
  const SampledFile f = ParseFbx(Scene(kRootX, kArmZ, kArmX), "scene.fbx");
  const Rig rig(f.skeleton, f.samples.infos);
  PoseScratch scratch(rig);
  std::vector<Eigen::Quaterniond> q(3);
  std::vector<Eigen::Vector3d> p(3);
  const std::size_t n = f.samples.channels();
  for (std::size_t k = 0; k < f.samples.frames(); k += 3) {
    const double* v = &f.samples.values[k * n];
    rig.Pose(v, scratch, q.data(), p.data());
    // By hand: Root at (x, 0, 0) turned 90 degrees about Z; Arm's R = Ry(0) Rx(a) Rz(b).
    const double a = v[Channel(f, "Arm.Xrotation")] * kPi / 180;
    const double b = v[Channel(f, "Arm.Zrotation")] * kPi / 180;
    const Eigen::Matrix3d root =
        Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d arm = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(b, Eigen::Vector3d::UnitZ()))
                                    .toRotationMatrix();
    const Eigen::Vector3d at(v[Channel(f, "Root.Xposition")], 0, 0);
    const Eigen::Vector3d arm_at = at + root * Eigen::Vector3d(10, 0, 0);
    const Eigen::Vector3d tip = arm_at + root * arm * Eigen::Vector3d(5, 0, 0);
    EXPECT_LT((p[1] - arm_at).norm(), 1e-9) << k;
    EXPECT_LT((p[2] - tip).norm(), 1e-9) << k;
  }
}

// A Properties70 line of a vector.
std::string VectorProperty(const std::string& name, double x, double y, double z) {
  return "\t\t\tP: \"" + name + "\", \"Vector3D\", \"Vector\", \"\"," + detail::FormatShortest(x) +
         "," + detail::FormatShortest(y) + "," + detail::FormatShortest(z) + "\n";
}

// FBX's local transform, as its documentation writes it: T Roff Rp Rpre R Rpost^-1 Rp^-1 Soff Sp
// S Sp^-1, every factor a 4x4 matrix.
Eigen::Matrix4d FbxLocal(const Eigen::Vector3d& t, const Eigen::Vector3d& roff,
                         const Eigen::Vector3d& rp, const Eigen::Matrix3d& pre,
                         const Eigen::Matrix3d& r, const Eigen::Vector3d& soff,
                         const Eigen::Vector3d& sp, const Eigen::Vector3d& scale) {
  auto move = [](const Eigen::Vector3d& v) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topRightCorner<3, 1>() = v;
    return m;
  };
  auto linear = [](const Eigen::Matrix3d& a) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = a;
    return m;
  };
  return move(t) * move(roff) * move(rp) * linear(pre) * linear(r) * move(-rp) * move(soff) *
         move(sp) * linear(scale.asDiagonal().toDenseMatrix()) * move(-sp);
}

// Rotation and scaling pivots and offsets on a node whose translation is animated (Root) and on
// one whose rotation is, scaled (Arm): read as translations (Arm's a channel that moves with its
// rotation), every joint's world position is FBX's at every frame.
TEST(FbxTest, PivotsAndOffsetsAreFoldedIntoTranslationsAndWorldPositionsAreFbxs) {
  const Eigen::Vector3d root_roff(1, 2, 0), root_rp(0, 3, -1), root_soff(0.5, 0, 0),
      root_sp(0, 0, 2), arm_roff(0, -1, 0.5), arm_rp(2, 1, 0), arm_soff(0, 0, -1), arm_sp(1, 1, 3),
      arm_scale(2, 1, 0.5);
  const std::string root =
      VectorProperty("RotationOffset", 1, 2, 0) + VectorProperty("RotationPivot", 0, 3, -1) +
      VectorProperty("ScalingOffset", 0.5, 0, 0) + VectorProperty("ScalingPivot", 0, 0, 2);
  const std::string arm =
      VectorProperty("RotationOffset", 0, -1, 0.5) + VectorProperty("RotationPivot", 2, 1, 0) +
      VectorProperty("ScalingOffset", 0, 0, -1) + VectorProperty("ScalingPivot", 1, 1, 3) +
      "\t\t\tP: \"Lcl Scaling\", \"Lcl Scaling\", \"\", \"A\",2,1,0.5\n";
  const SampledFile f = ParseFbx(Scene(kRootX, kArmZ, kArmX, root, 1, "", arm), "pivots.fbx");
  // Arm has no translation curve: its translation is three channels now.
  Channel(f, "Arm.Xposition");
  ASSERT_EQ(f.samples.channels(), 3u + 3u + 2u + 1u);  // Root's X curve: 3 positions; Arm 3 + 3
  bool noted = false;
  for (const std::string& n : f.notes)
    noted = noted || n.find("2 nodes' rotation and scaling pivots and offsets folded") == 0;
  EXPECT_TRUE(noted);
  const Rig rig(f.skeleton, f.samples.infos);
  PoseScratch scratch(rig);
  std::vector<Eigen::Quaterniond> q(3);
  std::vector<Eigen::Vector3d> p(3);
  const std::size_t n = f.samples.channels();
  double moved = 0;
  for (std::size_t k = 0; k < f.samples.frames(); ++k) {
    const double time = f.samples.times_s[k];
    const double* v = &f.samples.values[k * n];
    rig.Pose(v, scratch, q.data(), p.data());
    // Root's X curve (linear keys), Arm's angles as read (the curves' own test above).
    const double root_x = time <= 0.5 ? 20 * time : 10 - 12 * (time - 0.5);
    const Eigen::Matrix3d root_pre =
        Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d arm_r =
        (Eigen::AngleAxisd(v[Channel(f, "Arm.Xrotation")] * kPi / 180, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(v[Channel(f, "Arm.Zrotation")] * kPi / 180, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    const Eigen::Matrix4d root_world =
        FbxLocal(Eigen::Vector3d(root_x, 0, 0), root_roff, root_rp, root_pre,
                 Eigen::Matrix3d::Identity(), root_soff, root_sp, Eigen::Vector3d(1, 1, 1));
    const Eigen::Matrix4d arm_world =
        root_world * FbxLocal(Eigen::Vector3d(10, 0, 0), arm_roff, arm_rp,
                              Eigen::Matrix3d::Identity(), arm_r, arm_soff, arm_sp, arm_scale);
    const Eigen::Vector3d tip = (arm_world * Eigen::Vector4d(5, 0, 0, 1)).head<3>();
    EXPECT_LT((p[0] - root_world.topRightCorner<3, 1>()).norm(), 1e-9) << k;
    EXPECT_LT((p[1] - arm_world.topRightCorner<3, 1>()).norm(), 1e-9) << k;
    EXPECT_LT((p[2] - tip).norm(), 1e-9) << k;
    moved = std::max(moved, (p[1] - (root_world * Eigen::Vector4d(10, 0, 0, 1)).head<3>()).norm());
  }
  EXPECT_GT(moved, 1);  // the pivots move Arm (a test of something)
}

// The scene's skeleton and `clip` as FBX output: take "written", 0 to 1 s at 24 fps.
FbxOutput SceneOutput(const SampledFile& src, const Clip& clip) {
  FbxOutput out;
  out.path = "out.fbx";
  out.skeleton = src.skeleton;
  out.clip = &clip;
  out.take = "written";
  out.start_s = 0;
  out.stop_s = 1;
  out.fps = 24;
  return out;
}

// A node's transform property that is not a number (binary FBX holds any double) is a malformed
// file, named: not a sample of NaN. Here Arm's Lcl Translation in keyfit's own binary FBX.
TEST(FbxTest, ATransformPropertyThatIsNotANumberIsAnErrorThatNamesTheNode) {
  SampledFile src = ParseFbx(Scene(kRootX, kArmZ, kArmX), "scene.fbx");
  PoseArray poses(src.samples.times_s, src.samples.channels());
  poses.values() = src.samples.values;
  const Clip clip = ToKeyframes(poses, src.samples.infos);
  std::string bytes = FormatFbx(SceneOutput(src, clip));
  // Arm's record: "Lcl Translation" (name, type, label, flags "A"), then its X as a double.
  auto s = [](const std::string& v) {
    const std::uint32_t n = static_cast<std::uint32_t>(v.size());
    return "S" + std::string(reinterpret_cast<const char*>(&n), 4) + v;
  };
  const std::string p = s("Lcl Translation") + s("Lcl Translation") + s("") + s("A") + "D";
  const std::size_t arm = bytes.find(std::string("Arm\0\1Model", 10));  // binary: name \0\1 class
  ASSERT_NE(arm, std::string::npos);
  const std::size_t at = bytes.find(p, arm);
  ASSERT_NE(at, std::string::npos);
  const double nan = std::nan("");
  std::memcpy(&bytes[at + p.size()], &nan, 8);
  try {
    ParseFbx(bytes, "nan.fbx");
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("nan.fbx: byte ", 0), 0u) << m;
    EXPECT_NE(m.find(": node 'Arm': Lcl Translation is not a number"), std::string::npos) << m;
  }
}

// --- an ASCII FBX 6.1 written here, as Blender 2.79 writes one ---------------------------------

// Root (a Null, "Lcl Translation" keyed X linear, Y constant-next) > Arm (a Limb 10 along X,
// rotated about Z by linear keys, about X by constant-standard keys). A take of 2 s at 24 fps
// (Version5 > Settings > FrameRate). `arm_z` replaces Arm's Z keys.
std::string Fbx6Scene(const std::string& arm_z = "0,0,L," + Ticks(2) + ",90,L") {
  auto model = [](const std::string& name, const std::string& type, const std::string& t) {
    return "\tModel: \"Model::" + name + "\", \"" + type +
           "\" {\n\t\tVersion: 232\n\t\tProperties60:  {\n"
           "\t\t\tProperty: \"Lcl Translation\", \"Lcl Translation\", \"A+\"," +
           t + "\n\t\t\tProperty: \"RotationOrder\", \"enum\", \"\",0\n\t\t}\n\t}\n";
  };
  auto channel = [](const std::string& axis, const std::string& keys, std::size_t count) {
    return "\t\t\t\t\tChannel: \"" + axis +
           "\" {\n\t\t\t\t\t\tDefault: 0\n\t\t\t\t\t\tKeyVer: 4005\n" +
           "\t\t\t\t\t\tKeyCount: " + std::to_string(count) +
           "\n\t\t\t\t\t\tKey: \n\t\t\t\t\t\t\t" + keys + "\n\t\t\t\t\t}\n";
  };
  std::string s = "; FBX 6.1.0 project file\nFBXHeaderExtension:  {\n\tFBXVersion: 6100\n}\n";
  s += "Objects:  {\n" + model("Root", "Null", "0,0,0") + model("Arm", "Limb", "10,0,0") +
       "\tGlobalSettings:  {\n\t\tProperties60:  {\n"
       "\t\t\tProperty: \"UnitScaleFactor\", \"double\", \"\",1\n\t\t}\n\t}\n}\n";
  s += "Connections:  {\n\tConnect: \"OO\", \"Model::Root\", \"Model::Scene\"\n"
       "\tConnect: \"OO\", \"Model::Arm\", \"Model::Root\"\n}\n";
  s +=
      "Takes:  {\n\tCurrent: \"Walk\"\n\tTake: \"Walk\" {\n\t\tLocalTime: 0," + Ticks(2) +
      "\n\t\tModel: \"Model::Root\" {\n\t\t\tChannel: \"Transform\" {\n\t\t\t\tChannel: \"T\" {\n" +
      channel("X", "0,0,L," + Ticks(1) + ",10,L," + Ticks(2) + ",4,L", 3) +
      channel("Y", "0,1,C,n," + Ticks(1) + ",5,C,n", 2) +
      "\t\t\t\t}\n\t\t\t}\n\t\t}\n\t\tModel: \"Model::Arm\" {\n\t\t\tChannel: \"Transform\" {\n"
      "\t\t\t\tChannel: \"R\" {\n" +
      channel("Z", arm_z, 2) + channel("X", "0,5,C,s," + Ticks(1) + ",-5,C,s", 2) +
      "\t\t\t\t}\n\t\t\t}\n\t\t}\n\t}\n}\n";
  s += "Version5:  {\n\tSettings:  {\n\t\tFrameRate: \"24\"\n\t}\n}\n";
  return s;
}

// FBX 6 takes (Takes > Take > Model > Channel), linear and constant keys: the channels, their
// values at every frame, and world positions through the hierarchy the Connect records give.
TEST(FbxTest, Fbx6TakesOfLinearAndConstantKeysReadAsTheFormatDefinesThem) {
  const SampledFile f = ParseFbx(Fbx6Scene(), "six.fbx");
  EXPECT_EQ(f.take, "Walk");
  ASSERT_EQ(f.skeleton.joints.size(), 2u);
  EXPECT_EQ(f.skeleton.joints[1].name, "Arm");
  EXPECT_EQ(f.skeleton.joints[1].parent, 0);
  ASSERT_EQ(f.samples.frames(), 49u);  // 0 to 2 s at the file's 24 fps
  EXPECT_DOUBLE_EQ(f.samples.frame_time_s, 1.0 / 24);
  const Rig rig(f.skeleton, f.samples.infos);
  PoseScratch scratch(rig);
  std::vector<Eigen::Quaterniond> q(2);
  std::vector<Eigen::Vector3d> p(2);
  const std::size_t n = f.samples.channels();
  for (std::size_t k = 0; k < f.samples.frames(); ++k) {
    const double t = static_cast<double>(k) / 24;
    const double* v = &f.samples.values[k * n];
    const double x = t <= 1 ? 10 * t : 10 - 6 * (t - 1);
    const double y = t == 0 ? 1 : 5;  // constant next: the next key's value after a key
    const double az = 45 * t;
    const double ax = t < 1 ? 5 : -5;  // constant standard: its own value up to the next key
    EXPECT_NEAR(v[Channel(f, "Root.Xposition")], x, 1e-9) << t;
    EXPECT_NEAR(v[Channel(f, "Root.Yposition")], y, 1e-9) << t;
    EXPECT_NEAR(v[Channel(f, "Arm.Zrotation")], az, 1e-9) << t;
    EXPECT_NEAR(v[Channel(f, "Arm.Xrotation")], ax, 1e-9) << t;
    rig.Pose(v, scratch, q.data(), p.data());
    EXPECT_LT((p[1] - Eigen::Vector3d(x + 10, y, 0)).norm(), 1e-9) << t;
    // Arm's rotation (XYZ: X first) turns nothing below it here; its quaternion is Rz Rx.
    const Eigen::Quaterniond want = Eigen::AngleAxisd(az * kPi / 180, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(ax * kPi / 180, Eigen::Vector3d::UnitX());
    EXPECT_LT(q[1].angularDistance(want), 1e-9) << t;
  }
  // Cubic keys ("U" and their tangent modes) are not read: unsupported, naming the place.
  try {
    ParseFbx(Fbx6Scene("0,0,U,a,0,0," + Ticks(2) + ",90,U,a,0,0"), "cubic.fbx");
    ADD_FAILURE() << "no exception";
  } catch (const UnsupportedError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("cubic.fbx: line ", 0), 0u) << m;
    EXPECT_NE(m.find("unsupported: FBX 6.1 key 0 interpolation 'U'"), std::string::npos) << m;
  }
  // A key that is not time, value, interpolation: malformed, naming the line.
  try {
    ParseFbx(Fbx6Scene("0,0"), "short.fbx");
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("Key: key 0 is not time, value, interpolation"),
              std::string::npos)
        << e.what();
  }
}

TEST(FbxTest, WeightedTangentsSolveTimeOnTheBezier) {
  // Weights 0.1 and 0.6: time is not linear in the curve parameter. The value at each frame is
  // found here by walking the Bezier densely and interpolating at the frame's time.
  std::vector<Key> z = {{0, 0, 8 | 0x03000000, 200, -50, 0.1, 0.6}, {1, 45, 8}};
  const SampledFile f = ParseFbx(Scene(kRootX, z, kArmX), "weighted.fbx");
  const std::size_t c = Channel(f, "Arm.Zrotation"), n = f.samples.channels();
  const double w0 = std::lround(0.1 * 9999) / 9999.0, w1 = std::lround(0.6 * 9999) / 9999.0;
  const double x1 = w0, x2 = 1 - w1, y1 = 200 * w0, y2 = 45 + 50 * w1;
  std::vector<double> xs, ys;
  for (int i = 0; i <= 200000; ++i) {
    const double u = i / 200000.0, s = 1 - u;
    xs.push_back(3 * s * s * u * x1 + 3 * s * u * u * x2 + u * u * u);
    ys.push_back(3 * s * s * u * y1 + 3 * s * u * u * y2 + u * u * u * 45);
  }
  for (std::size_t k = 1; k + 1 < f.samples.frames(); ++k) {
    const double t = static_cast<double>(k) / 24;
    std::size_t i = 0;
    while (xs[i + 1] < t) ++i;
    const double expected = ys[i] + (ys[i + 1] - ys[i]) * (t - xs[i]) / (xs[i + 1] - xs[i]);
    EXPECT_NEAR(f.samples.values[k * n + c], expected, 1e-3) << t;
    // Not the unweighted curve: the weights change the shape.
    EXPECT_GT(std::abs(expected - Hermite(0, 45, 200, -50, 1, t)), 1e-3) << t;
  }
}

TEST(FbxTest, AutoTangentsAreTheSplineCardinalTheSdkWorksOut) {
  // Auto keys (cubic, auto, time-independent: 0x2108, as Mixamo writes them) with their stored
  // slopes 0: the SDK works each key's slope out from its neighbours (make test-clients compares
  // keyfit's reading of the Mixamo clips at 120 fps with the FBX SDK's at 60). A clamped auto key
  // (0x6108, Maya's) keeps its stored slope.
  const std::vector<Key> z = {{0, 0, 0x2108}, {0.5, 30, 0x2108}, {1, 45, 0x2108}};
  const SampledFile f = ParseFbx(Scene(kRootX, z, kArmX), "auto.fbx");
  const std::size_t c = Channel(f, "Arm.Zrotation"), n = f.samples.channels();
  // Through neighbours: the first and last to the next and previous key.
  const double s0 = 30 / 0.5, s1 = 45 / 1.0, s2 = 15 / 0.5;
  for (std::size_t k = 0; k < f.samples.frames(); ++k) {
    const double t = static_cast<double>(k) / 24;
    const double expected = t <= 0.5 ? Hermite(0, 30, s0, s1, 0.5, t / 0.5)
                                     : Hermite(30, 45, s1, s2, 0.5, (t - 0.5) / 0.5);
    EXPECT_NEAR(f.samples.values[k * n + c], expected, 1e-4) << t;
  }
  EXPECT_GT(std::fabs(f.samples.values[3 * n + c] - Hermite(0, 30, 0, 0, 0.5, 0.25)), 3);
  const std::vector<Key> clamped = {{0, 0, 0x6108, 10, 20}, {1, 45, 0x6108}};
  const SampledFile g = ParseFbx(Scene(kRootX, clamped, kArmX), "clamped.fbx");
  for (std::size_t k = 0; k < g.samples.frames(); ++k) {
    const double t = static_cast<double>(k) / 24;
    EXPECT_NEAR(g.samples.values[k * n + c], Hermite(0, 45, 10, 20, 1, t), 1e-4) << t;
  }
}

TEST(FbxTest, ExtrapolationRepeatsMirrorsAndKeepsTheSlope) {
  // The arm's X keys span 0.25 s to 0.75 s of the 1 s take: before and after, the curve's
  // extrapolation. Linear keys 0 -> 10 over 0.25 s to 0.75 s.
  auto with = [](const std::string& pre, const std::string& post) {
    std::string s = Scene(kRootX, kArmZ, {{0.25, 0, 4}, {0.75, 10, 4}});
    const std::string tail = "\t\tKeyAttrRefCount: *2 {\n\t\t\ta: 1,1\n\t\t}\n";
    const std::size_t at = s.rfind(tail) + tail.size();
    s.insert(at, "\t\tPre-Extrapolation:  {\n\t\t\tType: " + pre +
                     "\n\t\t\tRepetition: -1\n\t\t}\n" +
                     "\t\tPost-Extrapolation:  {\n\t\t\tType: " + post +
                     "\n\t\t\tRepetition: -1\n\t\t}\n");
    return ParseFbx(s, "extrapolated.fbx");
  };
  const auto at = [](const SampledFile& f, double t) {
    return f.samples.values[static_cast<std::size_t>(std::lround(t * 24)) * f.samples.channels() +
                            Channel(f, "Arm.Xrotation")];
  };
  const SampledFile constant = with("C", "C");
  EXPECT_NEAR(at(constant, 0), 0, 1e-9);
  EXPECT_NEAR(at(constant, 1), 10, 1e-9);
  const SampledFile repeat = with("R", "R");  // period 0.5 s
  EXPECT_NEAR(at(repeat, 1), 5, 1e-9);        // 1 s is 0.75 + 0.25: halfway through a cycle
  EXPECT_NEAR(at(repeat, 0), 5, 1e-9);
  const SampledFile mirror = with("M", "M");
  EXPECT_NEAR(at(mirror, 0.875), 7.5, 1e-9);  // going back down: 10 - 2.5
  const SampledFile offset = with("A", "A");
  EXPECT_NEAR(at(offset, 1), 15, 1e-9);  // the second cycle starts at 10
  const SampledFile slope = with("K", "K");
  EXPECT_NEAR(at(slope, 1), 15, 1e-9);  // 20 per second for 0.25 s past 10
  EXPECT_NEAR(at(slope, 0), -5, 1e-9);
  EXPECT_THROW(with("Q", "C"), UnsupportedError);
}

TEST(FbxTest, WhatKeyfitCannotCarryIsUnsupported) {
  try {
    ParseFbx(Scene(kRootX, kArmZ, kArmX, "", 2), "layers.fbx");
    FAIL() << "no exception";
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("2 animation layers with curves"), std::string::npos);
  }
}

TEST(FbxTest, TakesAreChosenByName) {
  const std::string second = "\tAnimationStack: 13, \"AnimStack::Other\", \"\" {\n\t}\n";
  const std::string text = Scene(kRootX, kArmZ, kArmX, "", 1, second);
  const FbxInfo info = ParseFbxInfo(text, "takes.fbx");
  ASSERT_EQ(info.takes.size(), 2u);
  EXPECT_EQ(info.takes[0].name, "Take 001");
  EXPECT_EQ(info.takes[0].frames, 25u);
  EXPECT_EQ(ParseFbx(text, "takes.fbx", "Take 001").samples.frames(), 25u);
  // A take with no layer animates nothing.
  try {
    ParseFbx(text, "takes.fbx", "Other");
    FAIL() << "no exception";
  } catch (const NoAnimationError& e) {  // a valid file: unsupported (exit 5), not malformed
    EXPECT_STREQ(e.what(),
                 "takes.fbx: unsupported: no animation: take 'Other' animates none of the file's 4 "
                 "nodes");
  }
  try {
    ParseFbx(text, "takes.fbx", "Missing");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'Take 001', 'Other'"), std::string::npos) << e.what();
  }
}

// --- malformed files -----------------------------------------------------------------------------

// A binary FBX 7.4 record: end offset, property count, property bytes, name, properties, children.
std::string Record(std::size_t at, const std::string& name, const std::string& props,
                   std::size_t count, const std::string& children = "") {
  std::string r(13, '\0');
  const std::uint32_t end = static_cast<std::uint32_t>(
      at + 13 + name.size() + props.size() + children.size() + (children.empty() ? 0 : 13));
  const std::uint32_t n = static_cast<std::uint32_t>(count),
                      len = static_cast<std::uint32_t>(props.size());
  std::memcpy(&r[0], &end, 4);
  std::memcpy(&r[4], &n, 4);
  std::memcpy(&r[8], &len, 4);
  r[12] = static_cast<char>(name.size());
  r += name + props + children;
  if (!children.empty()) r += std::string(13, '\0');
  return r;
}

std::string BinaryHeader() {
  std::string h("Kaydara FBX Binary  \0\x1a\0", 23);
  const std::uint32_t version = 7400;
  h.append(reinterpret_cast<const char*>(&version), 4);
  return h;
}

std::string FloatArray(const std::vector<float>& values, bool compress, bool corrupt) {
  std::string raw(reinterpret_cast<const char*>(values.data()), values.size() * 4);
  std::string stored = raw;
  if (compress) {
    uLongf size = compressBound(static_cast<uLong>(raw.size()));
    stored.resize(size);
    compress2(reinterpret_cast<Bytef*>(stored.data()), &size,
              reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()), 6);
    stored.resize(size);
    if (corrupt) stored[stored.size() / 2] ^= 0x5a, stored[stored.size() - 1] ^= 0x33;
  }
  std::string p = "f";
  const std::uint32_t header[3] = {static_cast<std::uint32_t>(values.size()), compress ? 1u : 0u,
                                   static_cast<std::uint32_t>(stored.size())};
  p.append(reinterpret_cast<const char*>(header), 12);
  return p + stored;
}

TEST(FbxTest, MalformedBinaryFilesNameTheByte) {
  const std::string header = BinaryHeader();
  const std::vector<float> v = {1, 2, 3, 4, 5, 6, 7, 8};
  // A good array parses: the document holds it.
  const std::string good = header + Record(header.size(), "Values", FloatArray(v, true, false), 1) +
                           std::string(13, '\0');
  EXPECT_THROW(ParseFbx(good, "good.fbx"), NoAnimationError);  // valid, but no animation
  const std::string bad = header + Record(header.size(), "Values", FloatArray(v, true, true), 1) +
                          std::string(13, '\0');
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseFbx(bad, "bad.fbx"); },
      "bad.fbx: byte 46: node 'Values': the zlib data of an array of 8 does not inflate to its "
      "length (" +
          std::string(zError(Z_DATA_ERROR)) + ")");
  // Cut short anywhere: an error naming a byte, never a crash.
  for (std::size_t cut = 10; cut < good.size() - 13; cut += 3) {
    try {
      ParseFbx(good.substr(0, cut), "cut.fbx");
      ADD_FAILURE() << "no error at " << cut;
    } catch (const ParseError& e) {
      EXPECT_EQ(e.message().rfind("byte ", 0), 0u) << cut << ": " << e.message();
    } catch (const NoAnimationError&) {  // a prefix that is itself a whole file, of no animation
    }
  }
  // A record that claims to end past its parent.
  std::string outside = good;
  const std::uint32_t far = 100000;
  std::memcpy(&outside[header.size()], &far, 4);
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseFbx(outside, "outside.fbx"); },
      "outside.fbx: byte 27: a record ends at byte 100000, outside its parent (27 to " +
          std::to_string(outside.size()) + ")");
}

TEST(FbxTest, MalformedAsciiFilesNameTheLine) {
  testing::ExpectThrowsWithMessage<ParseError>(
      [] {
        ParseFbx("; FBX 7.4.0 project file\nObjects:  {\n\tModel: 1, \"Model::A\", \"\" {\n",
                 "open.fbx");
      },
      "open.fbx:3:2: node 'Model' is never closed (no '}' before the end)");
  testing::ExpectThrowsWithMessage<ParseError>(
      [] {
        ParseFbx("; FBX 7.4.0 project file\nObjects:  {\n\tKeyTime: *3 {\n\t\ta: 1,2\n\t}\n}\n",
                 "count.fbx");
      },
      "count.fbx:3:11: node 'KeyTime': *3 declares 3 values and holds 2");
  testing::ExpectThrowsWithMessage<ParseError>(
      [] { ParseFbx("; FBX 7.4.0 project file\nObjects: 1, 2x\n", "number.fbx"); },
      "number.fbx:2:15: expected ':' after 'x'");
  // Curves whose keys are out of order.
  std::vector<Key> backwards = {{0.5, 0, 4}, {0.25, 1, 4}};
  try {
    ParseFbx(Scene(backwards, kArmZ, kArmX), "order.fbx");
    FAIL() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_NE(e.message().find("AnimationCurve: key 1 is not after key 0"), std::string::npos)
        << e.what();
  }
}

// --- the shared files ----------------------------------------------------------------------------

TEST(FbxTest, EverySharedFileReadsOrSaysWhyNot) {
  KEYFIT_NEEDS_MOCAP();
  const std::string dir = testing::MocapDir() + "/fbx/";
  for (const char* name : {"mixamo_jump", "mixamo_running", "mixamo_sitting_clap"}) {
    const SampledFile f = ReadFbx(dir + name + ".fbx");
    EXPECT_EQ(f.skeleton.joints.size(), 65u) << name;
    EXPECT_EQ(f.length_unit, "cm") << name;
    EXPECT_EQ(f.samples.infos[0].name, "mixamorig:Hips.Xposition") << name;
    EXPECT_TRUE(std::any_of(f.skeleton.joints.begin(), f.skeleton.joints.end(),
                            [](const Joint& j) { return j.has_frame(); }))
        << name << ": Mixamo rigs have pre-rotations";
  }
  for (const char* name :
       {"ufbx_maya_anim_interpolation_7700_ascii", "ufbx_maya_anim_extrapolation_7700_binary"}) {
    const SampledFile f = ReadFbx(dir + name + ".fbx");
    EXPECT_EQ(f.skeleton.joints.size(), 1u) << name;
    EXPECT_EQ(f.skeleton.joints[0].name, "pCube1") << name;
  }
  for (const char* name : {"ufbx_maya_human_ik_7400_binary", "ufbx_blender_279_ball_6100_ascii"}) {
    try {
      ReadFbx(dir + name + ".fbx");
      ADD_FAILURE() << name << ": no error";
    } catch (const NoAnimationError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(dir + name + ".fbx: unsupported: no animation: ", 0),
                0u)
          << e.what();
    }
  }
}

// A Mixamo fit baked to BVH (pre-rotations folded into the Euler channels) plays as the FBX does:
// every joint within the fit's world bound, by forward kinematics of both files.
TEST(FbxTest, AMixamoFitBakedToBvhKeepsTheWorldBound) {
  KEYFIT_NEEDS_MOCAP();
  const std::string in = testing::MocapDir() + "/fbx/mixamo_jump.fbx";
  const std::string dir = ::testing::TempDir();
  const std::string keys = dir + "fbx_jump.keys.json", bvh = dir + "fbx_jump.bvh";
  ASSERT_EQ(std::system((std::string(KEYFIT_CLI) + " fit '" + in + "' -o '" + keys +
                         "' --world-tolerance 1mm -q && " + KEYFIT_CLI + " bake '" + keys +
                         "' -o '" + bvh + "' -q")
                            .c_str()),
            0);
  const KeyFile file = ReadKeyFile(keys);
  EXPECT_TRUE(std::any_of(file.source.skeleton.joints.begin(), file.source.skeleton.joints.end(),
                          [](const Joint& j) { return j.has_frame(); }))
      << "the keyframe file keeps the pre-rotations";
  const SampledFile source = ReadFbx(in), baked = ReadBvh(bvh);
  ASSERT_EQ(baked.samples.frames(), source.samples.frames());
  ASSERT_EQ(baked.skeleton.joints.size(), source.skeleton.joints.size());
  const Rig a(source.skeleton, source.samples.infos), b(baked.skeleton, baked.samples.infos);
  PoseScratch sa(a), sb(b);
  const std::size_t J = source.skeleton.joints.size();
  std::vector<Eigen::Quaterniond> qa(J), qb(J);
  std::vector<Eigen::Vector3d> pa(J), pb(J);
  double worst = 0;
  for (std::size_t f = 0; f < source.samples.frames(); ++f) {
    a.Pose(&source.samples.values[f * source.samples.channels()], sa, qa.data(), pa.data());
    b.Pose(&baked.samples.values[f * baked.samples.channels()], sb, qb.data(), pb.data());
    for (std::size_t j = 0; j < J; ++j) worst = std::max(worst, (pa[j] - pb[j]).norm());
  }
  EXPECT_LE(worst, 0.1 * (1 + 1e-6) + 1e-5);  // 1 mm in centimetres, and BVH's 6 decimals
  EXPECT_GT(worst, 0);
}

TEST(FbxWriteTest, AnFbxSourcesAxisSystemIsTheOutputsAndABvhIsYUp) {
  std::string text = Scene(kRootX, kArmZ, kArmX);
  const std::string y_up = "\t\tP: \"UpAxis\", \"int\", \"Integer\", \"\",1\n";
  ASSERT_NE(text.find(y_up), std::string::npos);
  // Z up, -Y front, X right (3ds Max's).
  text.replace(text.find(y_up), y_up.size(),
               "\t\tP: \"UpAxis\", \"int\", \"Integer\", \"\",2\n"
               "\t\tP: \"FrontAxis\", \"int\", \"Integer\", \"\",1\n"
               "\t\tP: \"FrontAxisSign\", \"int\", \"Integer\", \"\",-1\n");
  const testing::TempDir dir;
  const std::string in = dir.Path("zup.fbx");
  std::ofstream(in, std::ios::binary) << text;
  const SampledFile source = ReadFbx(in);
  ASSERT_TRUE(source.axes.has_value());
  EXPECT_EQ(source.axes->up_axis, 2);
  EXPECT_EQ(source.axes->front_axis, 1);
  EXPECT_EQ(source.axes->front_sign, -1);
  FitRequest r;
  r.inputs = {in};
  r.output = dir.Path("out.fbx");
  r.tolerance.units = "cm";
  CheckFitRequest(r);
  const FitOutcome o = Fit(r, 0);
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  const std::string written = detail::ReadFile(r.output);
  EXPECT_EQ(ParseFbxInfo(written, r.output).axes, "+Z up, -Y front, +X right");
  EXPECT_EQ(ReadFbx(r.output).axes, source.axes);
  // A BVH has no axis system of its own: Y up, as BVH's convention is.
  r.inputs = {std::string(KEYFIT_TESTDATA) + "/walk.bvh"};
  r.output = dir.Path("walk.fbx");
  const FitOutcome w = Fit(r, 0);
  ASSERT_EQ(w.status, Status::kOk) << w.message;
  EXPECT_EQ(ParseFbxInfo(detail::ReadFile(r.output), r.output).axes, "+Y up, +Z front, +X right");
}

}  // namespace
}  // namespace keyfit

namespace keyfit {
namespace {

// --- FBX out -------------------------------------------------------------------------------------

// Keys written as FBX and read back by keyfit's reader: at every frame, the curves' values are the
// clip's to float32 (the file's KeyValueFloat), pre-rotations and rotation orders kept, a jump kept
// at the frames, a step a step.
TEST(FbxWriteTest, WrittenCurvesReadBackAsTheClipAtEveryFrame) {
  SampledFile src = ParseFbx(Scene(kRootX, kArmZ, kArmX), "scene.fbx");
  // The clip: the source's channels as keys, with a step and a jump put in by hand.
  PoseArray poses(src.samples.times_s, src.samples.channels());
  poses.values() = src.samples.values;
  Clip clip = ToKeyframes(poses, src.samples.infos);
  std::vector<Keyframe> keys = clip.channels[0].keys();  // Root.Xposition
  keys[12].has_jump = true;
  keys[12].in_value = keys[12].value - 3;
  keys[5].out_rule = TangentRule::kStep;
  keys[6].in_rule = TangentRule::kStep;
  clip.channels[0].SetKeys(keys);
  const std::string bytes = FormatFbx(SceneOutput(src, clip));
  const SampledFile back = ParseFbx(bytes, "out.fbx");
  ASSERT_EQ(back.samples.frames(), src.samples.frames());
  ASSERT_EQ(back.samples.channels(), src.samples.channels());
  for (std::size_t c = 0; c < src.samples.channels(); ++c) {
    EXPECT_EQ(back.samples.infos[c].name, src.samples.infos[c].name);
    for (std::size_t f = 0; f < src.samples.frames(); ++f) {
      const double t = src.samples.times_s[f], want = clip.channels[c].Evaluate(t);
      EXPECT_NEAR(back.samples.values[f * back.samples.channels() + c], want,
                  1e-6 * std::max(1.0, std::abs(want)))
          << back.samples.infos[c].name << " at " << t;
    }
  }
  // Between frames (read at 48 fps): the step holds key 5's value up to key 6, the jump's
  // arriving value is reached just before key 12.
  const SampledFile fine = ParseFbx(bytes, "out.fbx", "", 1.0 / 48);
  const std::size_t n = fine.samples.channels();
  EXPECT_EQ(fine.samples.values[11 * n], static_cast<float>(keys[5].value));
  EXPECT_NE(keys[5].value, keys[6].value);
  EXPECT_NEAR(fine.samples.values[23 * n], clip.channels[0].Evaluate(23.0 / 48), 1e-5);
  const Rig a(src.skeleton, src.samples.infos), b(back.skeleton, back.samples.infos);
  PoseScratch sa(a), sb(b);
  std::vector<Eigen::Quaterniond> qa(3), qb(3);
  std::vector<Eigen::Vector3d> pa(3), pb(3);
  for (std::size_t f = 0; f < src.samples.frames(); ++f) {
    a.Pose(&back.samples.values[f * 6], sa, qa.data(), pa.data());
    b.Pose(&back.samples.values[f * 6], sb, qb.data(), pb.data());
    for (std::size_t j = 0; j < 3; ++j) EXPECT_LT((pa[j] - pb[j]).norm(), 1e-9) << f;
  }
  // The take, its frame rate and the unit.
  const FbxInfo info = ParseFbxInfo(bytes, "out.fbx");
  ASSERT_EQ(info.takes.size(), 1u);
  EXPECT_EQ(info.takes[0].name, "written");
  EXPECT_EQ(info.fps, 24);
  EXPECT_EQ(info.version, 7400);
  EXPECT_EQ(back.length_unit, "cm");
}

// A BVH's joints (an ASF's axis frames folded into pre- and post-rotations) written as FBX: the
// same world positions at every frame, by keyfit's forward kinematics of both skeletons.
TEST(FbxWriteTest, BvhAndAsfSkeletonsKeepTheirWorldPositions) {
  KEYFIT_NEEDS_MOCAP();
  const std::string m = testing::MocapDir();
  std::vector<SampledFile> sources = {
      ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh"),
      ReadBvh(m + "/pybvh_test3_mixed_orders_fingers.bvh"),
      ReadAmc(m + "/other/cmu_01_01.amc", ReadAsf(m + "/other/cmu_01.asf"), 1.0 / 120)};
  for (const SampledFile& src : sources) {
    const std::string& in = src.path;
    PoseArray poses(src.samples.times_s, src.samples.channels());
    poses.values() = src.samples.values;
    const Clip clip = ToKeyframes(poses, src.samples.infos);
    FbxOutput out;
    out.skeleton = src.skeleton;
    out.clip = &clip;
    out.start_s = src.samples.times_s.front();
    out.stop_s = src.samples.times_s.back();
    out.fps = 1 / src.samples.frame_time_s;
    const SampledFile back = ParseFbx(FormatFbx(out), "out.fbx", "", src.samples.frame_time_s);
    ASSERT_EQ(back.samples.frames(), src.samples.frames()) << in;
    const Rig a(src.skeleton, src.samples.infos), b(back.skeleton, back.samples.infos);
    PoseScratch sa(a), sb(b);
    const std::size_t J = src.skeleton.joints.size();
    ASSERT_EQ(back.skeleton.joints.size(), J) << in;  // End Sites as PARENT_End nodes
    std::vector<Eigen::Quaterniond> qa(J), qb(J);
    std::vector<Eigen::Vector3d> pa(J), pb(J);
    double worst = 0, extent = 0;
    for (std::size_t f = 0; f < src.samples.frames(); ++f) {
      a.Pose(&src.samples.values[f * src.samples.channels()], sa, qa.data(), pa.data());
      b.Pose(&back.samples.values[f * back.samples.channels()], sb, qb.data(), pb.data());
      for (std::size_t j = 0; j < J; ++j) {
        worst = std::max(worst, (pa[j] - pb[j]).norm());
        extent = std::max(extent, pa[j].norm());
      }
    }
    EXPECT_LT(worst, 1e-5 * extent) << in;  // float32 keys
  }
}

TEST(FbxWriteTest, WhatFbxCurvesCannotHoldIsUnsupported) {
  Skeleton s;
  Joint j;
  j.name = "Root";
  j.channels = {Dof::kQuatW, Dof::kQuatX, Dof::kQuatY, Dof::kQuatZ};
  s.joints.push_back(j);
  Clip clip;
  for (const char* n : {"Root.qw", "Root.qx", "Root.qy", "Root.qz"}) {
    clip.infos.push_back({n, "Root", Dof::kOther});
    clip.channels.emplace_back(std::vector<Keyframe>{{0, 1}});
  }
  clip.infos[0].dof = Dof::kQuatW;
  clip.infos[1].dof = Dof::kQuatX;
  clip.infos[2].dof = Dof::kQuatY;
  clip.infos[3].dof = Dof::kQuatZ;
  FbxOutput out;
  out.path = "q.fbx";
  out.skeleton = s;
  out.clip = &clip;
  EXPECT_THROW(FormatFbx(out), UnsupportedError);
}

}  // namespace
}  // namespace keyfit

namespace keyfit {
namespace {

// An FBX of two takes: the scene's, and "Up high", which moves the root up 30 in 0.5 s.
std::string TwoTakes() {
  std::string text = Scene(kRootX, kArmZ, kArmX);
  const std::string objects =
      "\tAnimationStack: 40, \"AnimStack::Up high\", \"\" {\n\t\tProperties70:  {\n"
      "\t\t\tP: \"LocalStop\", \"KTime\", \"Time\", \"\"," +
      Ticks(0.5) +
      "\n\t\t}\n\t}\n"
      "\tAnimationLayer: 41, \"AnimLayer::Up\", \"\" {\n\t}\n"
      "\tAnimationCurveNode: 42, \"AnimCurveNode::T\", \"\" {\n\t}\n" +
      CurveText(43, {{0, 0, 4}, {0.5, 30, 4}});
  text.insert(text.find("}\nConnections:"), objects);
  text.insert(text.rfind("}\n"),
              "\tC: \"OO\",41,40\n\tC: \"OO\",42,41\n"
              "\tC: \"OP\",42,1, \"Lcl Translation\"\n\tC: \"OP\",43,42, \"d|Y\"\n");
  return text;
}

// With no --take, each take fitted to its own output, FILE.TAKE.keys.json; with --take, the one
// named, to OUT itself.
TEST(FbxTakesTest, EveryTakeIsFittedToItsOwnOutput) {
  const std::string text = TwoTakes();
  const testing::TempDir dir;
  const std::string in = dir.Path("two.fbx");
  std::ofstream(in, std::ios::binary) << text;
  ASSERT_EQ(ParseFbxInfo(text, in).takes.size(), 2u);
  FitRequest r;
  r.inputs = {in};
  r.output = dir.Path("two.keys.json");
  CheckFitRequest(r);
  const FitOutcome o = Fit(r, 0);
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  ASSERT_EQ(o.files.size(), 2u);
  EXPECT_EQ(TakeOutputPath(r.output, "Up high"), dir.Path("two.Up_high.keys.json"));
  const KeyFile first = ReadKeyFile(dir.Path("two.Take_001.keys.json"));
  const KeyFile second = ReadKeyFile(dir.Path("two.Up_high.keys.json"));
  EXPECT_FALSE(std::ifstream(r.output).good()) << "no file at OUT itself";
  // The second take moves the root up 30 in 0.5 s; the first holds it at 0.
  const auto y = [](const KeyFile& f, double t) {
    for (std::size_t c = 0; c < f.clip.size(); ++c)
      if (f.clip.infos[c].name == "Root.Yposition") return f.clip.channels[c].Evaluate(t);
    return std::nan("");
  };
  EXPECT_NEAR(y(first, 0.5), 0, 1e-9);
  EXPECT_NEAR(y(second, 0.5), 30, 0.1);
  EXPECT_NEAR(second.clip.end_time_s(), 0.5, 1e-9);
  // --take: that one, to OUT.
  r.tolerance.take = "Up high";
  r.output = dir.Path("up.keys.json");
  const FitOutcome one = Fit(r, 0);
  ASSERT_EQ(one.status, Status::kOk) << one.message;
  EXPECT_NEAR(y(ReadKeyFile(r.output), 0.5), 30, 0.1);
}

// A named pipe that gives `bytes` to its first reader and an empty file to any later one: a file
// read from disk twice reads nothing the second time.
class OnceReadPipe {
 public:
  OnceReadPipe(std::string path, std::string bytes) : path_(std::move(path)) {
    // A reader that stops early makes a write fail (EPIPE) rather than end the test's process.
    std::signal(SIGPIPE, SIG_IGN);
    if (mkfifo(path_.c_str(), 0600) != 0) throw std::runtime_error("mkfifo " + path_);
    writer_ = std::thread([this, bytes = std::move(bytes)] {
      const int fd = open(path_.c_str(), O_WRONLY);  // waits for the first reader
      for (std::size_t at = 0; fd >= 0 && at < bytes.size();) {
        const ssize_t n = write(fd, bytes.data() + at, bytes.size() - at);
        if (n <= 0) break;
        at += static_cast<std::size_t>(n);
      }
      if (fd >= 0) close(fd);
      first_done_ = true;
      while (!stop_) {  // a later reader waiting to open is given end of file at once
        const int again = open(path_.c_str(), O_WRONLY | O_NONBLOCK);
        if (again >= 0) close(again);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
  }
  OnceReadPipe(const OnceReadPipe&) = delete;
  OnceReadPipe& operator=(const OnceReadPipe&) = delete;
  ~OnceReadPipe() {
    stop_ = true;
    if (!first_done_) {  // never read: read it here, so that the writer finishes
      const int fd = open(path_.c_str(), O_RDONLY | O_NONBLOCK);
      char buf[4096];
      while (fd >= 0 && !first_done_)
        if (read(fd, buf, sizeof buf) <= 0)
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (fd >= 0) close(fd);
    }
    writer_.join();
    std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::atomic<bool> stop_{false}, first_done_{false};
  std::thread writer_;
};

// An FBX is read from disk once by fit (every take, one take, its curves between frames for a
// glTF or FBX output), verify (the source, and FBX keys read at their frames and between them)
// and info: each reads it here from a pipe that has the file once (a second read finds it empty).
TEST(FbxTakesTest, AnFbxIsReadFromDiskOnce) {
  const std::string text = TwoTakes();
  const testing::TempDir dir;
  {
    const OnceReadPipe in(dir.Path("every.fbx"), text);
    FitRequest r;
    r.inputs = {in.path()};
    r.output = dir.Path("every.keys.json");
    CheckFitRequest(r);
    const FitOutcome o = Fit(r, 0);
    ASSERT_EQ(o.status, Status::kOk) << o.message;
    EXPECT_EQ(o.files.size(), 2u);
  }
  for (const char* out : {"up.glb", "up.fbx"}) {
    SCOPED_TRACE(out);
    const OnceReadPipe in(dir.Path(std::string(out) + ".in.fbx"), text);
    FitRequest r;
    r.inputs = {in.path()};
    r.output = dir.Path(out);
    r.tolerance.take = "Up high";
    r.tolerance.units = "cm";
    CheckFitRequest(r);
    const FitOutcome o = Fit(r, 0);
    ASSERT_EQ(o.status, Status::kOk) << o.message;
  }
  // The source from a pipe against the keys fitted above: the .glb from its file, the .fbx from a
  // pipe too.
  for (const char* keys : {"up.glb", "up.fbx"}) {
    SCOPED_TRACE(keys);
    const OnceReadPipe source(dir.Path(std::string(keys) + ".source.fbx"), text);
    const bool fbx = std::string(keys) == "up.fbx";
    const OnceReadPipe piped(dir.Path("piped.fbx"), fbx ? testing::ReadText(dir.Path(keys)) : "");
    VerifyRequest v;
    v.source = source.path();
    v.keys = fbx ? piped.path() : dir.Path(keys);
    v.tolerance.take = "Up high";
    v.tolerance.units = "cm";
    const VerifyOutcome o = Verify(v);
    EXPECT_EQ(o.status, Status::kOk) << o.message;
  }
  {
    const OnceReadPipe in(dir.Path("info.fbx"), text);
    InfoRequest i;
    i.input = in.path();
    i.take = "Up high";
    const InfoOutcome o = Info(i);
    ASSERT_EQ(o.status, Status::kOk) << o.message;
    EXPECT_NE(o.text.find("takes: 2"), std::string::npos) << o.text;
  }
}

}  // namespace
}  // namespace keyfit
