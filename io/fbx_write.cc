// FBX out: a binary FBX 7.4 of a skeleton and its keys, laid out as the FBX SDK and Blender's
// exporter write one (records with 32-bit offsets, zlib-compressed arrays, the footer).
#include <zlib.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "io/atomic_file.h"
#include "io/bvh.h"
#include "io/error.h"
#include "io/fbx.h"

namespace keyfit {

namespace {

constexpr double kTicksPerSecond = 46186158000.0;
constexpr double kPi = 3.14159265358979323846;
constexpr std::uint32_t kVersion = 7400;
// Fixed values the SDK checks together (as Blender's exporter writes them).
constexpr unsigned char kFileId[16] = {0x28, 0xb3, 0x2a, 0xeb, 0xb6, 0x24, 0xcc, 0xc2,
                                       0xbf, 0xc8, 0xb0, 0x2a, 0xa9, 0x2b, 0xfc, 0xf1};
constexpr const char* kCreationTime = "1970-01-01 10:00:00:000";
constexpr unsigned char kFooterId[16] = {0xfa, 0xbc, 0xab, 0x09, 0xd0, 0xc8, 0xd4, 0x66,
                                         0xb1, 0x76, 0xfb, 0x83, 0x1c, 0xf7, 0x26, 0x7e};
constexpr unsigned char kFooterMagic[16] = {0xf8, 0x5a, 0x8c, 0x6a, 0xde, 0xf5, 0xd9, 0x7e,
                                            0xec, 0xe9, 0x0c, 0xe3, 0x75, 0x8f, 0x29, 0x0b};

// A record being built: its properties encoded, its children.
struct Node {
  std::string name;
  std::string properties;
  std::uint32_t count = 0;
  std::vector<Node> children;

  explicit Node(std::string n) : name(std::move(n)) {}
  template <typename T>
  void Put(char type, T v) {
    properties += type;
    properties.append(reinterpret_cast<const char*>(&v), sizeof v);
    ++count;
  }
  Node& I(std::int32_t v) { return Put('I', v), *this; }
  Node& L(std::int64_t v) { return Put('L', v), *this; }
  Node& D(double v) { return Put('D', v), *this; }
  Node& C(char v) { return Put('C', v), *this; }
  Node& S(const std::string& s, char type = 'S') {
    properties += type;
    const std::uint32_t n = static_cast<std::uint32_t>(s.size());
    properties.append(reinterpret_cast<const char*>(&n), 4);
    properties += s;
    ++count;
    return *this;
  }
  template <typename T>
  Node& Array(char type, const std::vector<T>& values) {
    const std::string raw(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    std::string stored = raw;
    std::uint32_t encoding = 0;
    if (raw.size() > 128) {  // small arrays stay raw, as the SDK writes them
      uLongf size = compressBound(static_cast<uLong>(raw.size()));
      std::string z(size, '\0');
      if (compress2(reinterpret_cast<Bytef*>(z.data()), &size,
                    reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()),
                    6) == Z_OK &&
          size < raw.size()) {
        z.resize(size);
        stored = std::move(z);
        encoding = 1;
      }
    }
    properties += type;
    const std::uint32_t head[3] = {static_cast<std::uint32_t>(values.size()), encoding,
                                   static_cast<std::uint32_t>(stored.size())};
    properties.append(reinterpret_cast<const char*>(head), 12);
    properties += stored;
    ++count;
    return *this;
  }
  Node& Add(Node child) {
    children.push_back(std::move(child));
    return children.back();
  }
  Node& Add(const std::string& n) { return Add(Node(n)); }
};

// A record, its children and the null record that ends them. As the SDK writes them, a record
// without children ends with one too when it has no properties, or is an animation stack or
// layer (the SDK does not read a layer without it), unless it is the last of its parent's.
void Encode(const Node& node, bool last, std::string* out) {
  const std::size_t start = out->size();
  out->append(12, '\0');
  out->push_back(static_cast<char>(node.name.size()));
  *out += node.name;
  *out += node.properties;
  for (std::size_t k = 0; k < node.children.size(); ++k)
    Encode(node.children[k], k + 1 == node.children.size(), out);
  const bool always = node.name == "AnimationStack" || node.name == "AnimationLayer";
  if (!node.children.empty() || ((node.properties.empty() || always) && !last))
    out->append(13, '\0');
  const std::uint32_t head[3] = {static_cast<std::uint32_t>(out->size()), node.count,
                                 static_cast<std::uint32_t>(node.properties.size())};
  std::memcpy(&(*out)[start], head, 12);
}

// P: name, type, label, flags, values.
Node& P(Node& p70, const std::string& name, const std::string& type, const std::string& label,
        const std::string& flags) {
  return p70.Add("P").S(name).S(type).S(label).S(flags);
}
void PVector(Node& p70, const std::string& name, const std::string& type, const std::string& label,
             const std::string& flags, const std::array<double, 3>& v) {
  P(p70, name, type, label, flags).D(v[0]).D(v[1]).D(v[2]);
}

std::string Named(const std::string& name, const std::string& cls) {
  return name + std::string("\0\1", 2) + cls;
}

// A unit quaternion (w, x, y, z) as FBX's XYZ Euler angles in degrees (R = Rz Ry Rx).
std::array<double, 3> EulerXyzDegrees(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d zyx = q.normalized().toRotationMatrix().eulerAngles(2, 1, 0);
  std::array<double, 3> d{zyx[2] * 180 / kPi, zyx[1] * 180 / kPi, zyx[0] * 180 / kPi};
  for (double& x : d)
    if (std::abs(x) < 1e-12) x = 0;
  return d;
}

int PositionAxis(Dof d) {
  return d == Dof::kXPosition ? 0 : d == Dof::kYPosition ? 1 : d == Dof::kZPosition ? 2 : -1;
}

Eigen::Quaterniond Q(const std::array<double, 4>& w) { return {w[0], w[1], w[2], w[3]}; }

std::int64_t Ticks(double seconds) { return std::llround(seconds * kTicksPerSecond); }

int TimeMode(double fps) {
  static const std::pair<double, int> kModes[] = {{120, 1},   {100, 2}, {60, 3},  {50, 4},
                                                  {48, 5},    {30, 6},  {25, 10}, {24, 11},
                                                  {1000, 12}, {96, 15}, {72, 16}};
  for (const auto& [rate, mode] : kModes)
    if (std::abs(fps - rate) <= 1e-9 * rate) return mode;
  return 14;  // custom: CustomFrameRate
}

Node Curve(std::int64_t id, const Channel& channel, double default_value) {
  Node c("AnimationCurve");
  c.L(id).S(Named("", "AnimCurve")).S("");
  c.Add("Default").D(default_value);
  c.Add("KeyVer").I(4008);
  const std::vector<Keyframe>& keys = channel.keys();
  std::vector<std::int64_t> times;
  std::vector<float> values, data;
  std::vector<std::int32_t> flags, counts;
  float weights;
  const std::uint32_t third = 3333u | (3333u << 16);  // both weights 1/3, as unweighted keys hold
  std::memcpy(&weights, &third, 4);
  const auto add = [&](std::int64_t tick, double value, std::uint32_t f, double right,
                       double next_left) {
    times.push_back(tick);
    values.push_back(static_cast<float>(value));
    flags.push_back(static_cast<std::int32_t>(f));
    data.insert(data.end(),
                {static_cast<float>(right), static_cast<float>(next_left), weights, 0.f});
    counts.push_back(1);
  };
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const Keyframe& key = keys[k];
    std::int64_t tick = Ticks(key.time_s);
    if (key.has_jump && k > 0) {
      // FBX keys hold one value: the value arriving goes on a key one tick before, joined to
      // this one by a linear span (at any sampled time the curve is keyfit's).
      add(tick - 1, key.in_value, 0x4, 0, 0);
    }
    std::uint32_t f = 0x8 | 0x400 | 0x800;  // cubic, user tangents, broken
    double next_left = 0;
    if (k + 1 < keys.size()) {
      const Keyframe& next = keys[k + 1];
      next_left = next.in_slope_per_s;
      if (key.out_rule == TangentRule::kStep || next.in_rule == TangentRule::kStep)
        f = 0x2;  // constant
      else if (key.out_rule == TangentRule::kLinear && next.in_rule == TangentRule::kLinear &&
               !next.has_jump)
        f = 0x4;  // linear
      // A jump after: the span ends on the extra key a tick before the next (its arriving value),
      // whose left slope is the next key's in slope; spans are measured in seconds, so the
      // slopes stay.
    }
    add(tick, key.value, f, key.out_slope_per_s, next_left);
  }
  c.Add("KeyTime").Array('l', times);
  c.Add("KeyValueFloat").Array('f', values);
  c.Add("KeyAttrFlags").Array('i', flags);
  c.Add("KeyAttrDataFloat").Array('f', data);
  c.Add("KeyAttrRefCount").Array('i', counts);
  const auto extrapolation = [&](const char* side, Extrapolation e) {
    if (e == Extrapolation::kConstant) return;
    Node& x = c.Add(side);
    x.Add("Type").C(e == Extrapolation::kLinear        ? 'K'
                    : e == Extrapolation::kCycle       ? 'R'
                    : e == Extrapolation::kCycleOffset ? 'A'
                                                       : 'M');
    x.Add("Repetition").I(-1);
  };
  extrapolation("Pre-Extrapolation", channel.pre());
  extrapolation("Post-Extrapolation", channel.post());
  return c;
}

}  // namespace

std::string FormatFbx(const FbxOutput& out) {
  const Skeleton& skeleton = out.skeleton;
  const Clip& clip = *out.clip;
  std::map<std::pair<std::string, Dof>, std::size_t> channel_of;  // by joint and DOF
  for (std::size_t c = 0; c < clip.size(); ++c)
    channel_of.emplace(std::make_pair(clip.infos[c].joint, clip.infos[c].dof), c);

  Node objects("Objects"), connections("Connections");
  std::int64_t next_id = 1000000000;
  const auto id = [&] { return next_id++; };
  const auto oo = [&](std::int64_t child, std::int64_t parent) {
    connections.Add("C").S("OO").L(child).L(parent);
  };
  const auto op = [&](std::int64_t child, std::int64_t parent, const std::string& property) {
    connections.Add("C").S("OP").L(child).L(parent).S(property);
  };
  const std::int64_t stack = id(), layer = id();
  std::vector<std::int64_t> model_ids;
  std::set<std::string> names;
  std::size_t counts[4] = {0, 0, 0, 0};  // models, attributes, curve nodes, curves
  struct Pending {
    std::int64_t model;
    std::string property;  // "Lcl Translation", "Lcl Rotation"
    std::array<int, 3> channel{-1, -1, -1};
    std::array<double, 3> still{0, 0, 0};
  };
  std::vector<Pending> animated;
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    std::string name = joint.end_site && joint.parent >= 0
                           ? skeleton.joints[static_cast<std::size_t>(joint.parent)].name + "_End"
                           : joint.name;
    for (int k = 2; !names.insert(name).second; ++k) name = joint.name + "_" + std::to_string(k);
    auto unsupported = [&](const std::string& what) -> void {
      throw UnsupportedError(out.path + ": joint '" + joint.name +
                             "': unsupported in FBX output: " + what);
    };
    Pending t{0, "Lcl Translation"}, r{0, "Lcl Rotation"};
    std::vector<int> listed;  // rotation axes in listed order
    for (Dof d : joint.channels) {
      const auto it = channel_of.find({joint.name, d});
      if (ScaleAxis(d) >= 0) unsupported("scale channels");
      if (QuaternionComponent(d) >= 0)
        unsupported("quaternion channels (FBX curves are Euler angles)");
      if (it == channel_of.end()) unsupported("no keys for its " + std::string(BvhChannelName(d)));
      const int c = static_cast<int>(it->second);
      if (PositionAxis(d) >= 0) t.channel[static_cast<std::size_t>(PositionAxis(d))] = c;
      if (IsRotation(d)) {
        const int axis = static_cast<int>(d) - static_cast<int>(Dof::kXRotation);
        for (int a : listed)
          if (a == axis) unsupported("two rotation channels about one axis");
        listed.push_back(axis);
        r.channel[static_cast<std::size_t>(axis)] = c;
      }
    }
    // FBX's rotation order "ABC" applies A first: R = R_C R_B R_A, so the listed product
    // R_l0 R_l1 R_l2 is the order (l2, l1, l0); axes not listed are 0 and go last.
    static const char* kOrders[6] = {"XYZ", "XZY", "YZX", "YXZ", "ZXY", "ZYX"};
    std::string order;
    for (auto it = listed.rbegin(); it != listed.rend(); ++it)
      order += static_cast<char>('X' + *it);
    for (char a : std::string("XYZ"))
      if (order.find(a) == std::string::npos) order += a;
    int rotation_order = 0;
    for (int k = 0; k < 6; ++k)
      if (order == kOrders[k]) rotation_order = k;
    const std::int64_t attribute = id(), model = id();
    model_ids.push_back(model);
    Node& a = objects.Add("NodeAttribute");
    a.L(attribute).S(Named("", "NodeAttribute")).S("LimbNode");
    a.Add("TypeFlags").S("Skeleton");
    Node& m = objects.Add("Model");
    m.L(model).S(Named(name, "Model")).S("LimbNode");
    m.Add("Version").I(232);
    Node& p70 = m.Add("Properties70");
    P(p70, "RotationActive", "bool", "", "").I(1);
    P(p70, "InheritType", "enum", "", "").I(1);
    if (rotation_order) P(p70, "RotationOrder", "enum", "", "").I(rotation_order);
    // local = P (A R A^-1) Q = Rpre R Rpost^-1: Rpre = P A, Rpost = Q^-1 A.
    std::array<double, 3> rest_rotation{0, 0, 0};
    if (!listed.empty()) {
      const Eigen::Quaterniond axis = Q(joint.axis);
      const std::array<double, 3> pre = EulerXyzDegrees(Q(joint.pre_rotation) * axis);
      const std::array<double, 3> post = EulerXyzDegrees(Q(joint.post_rotation).conjugate() * axis);
      if (pre != std::array<double, 3>{0, 0, 0})
        PVector(p70, "PreRotation", "Vector3D", "Vector", "", pre);
      if (post != std::array<double, 3>{0, 0, 0})
        PVector(p70, "PostRotation", "Vector3D", "Vector", "", post);
    } else if (joint.has_rest_rotation()) {
      rest_rotation = EulerXyzDegrees(Q(joint.rotation));
    }
    std::array<double, 3> translation = joint.offset;
    for (std::size_t k = 0; k < 3; ++k) {
      if (t.channel[k] >= 0)
        translation[k] =
            clip.channels[static_cast<std::size_t>(t.channel[k])].Evaluate(clip.start_time_s());
      if (r.channel[k] >= 0)
        rest_rotation[k] =
            clip.channels[static_cast<std::size_t>(r.channel[k])].Evaluate(clip.start_time_s());
    }
    t.still = translation;
    r.still = rest_rotation;
    PVector(p70, "Lcl Translation", "Lcl Translation", "", "A", translation);
    PVector(p70, "Lcl Rotation", "Lcl Rotation", "", "A", rest_rotation);
    PVector(p70, "Lcl Scaling", "Lcl Scaling", "", "A", joint.scale);
    P(p70, "DefaultAttributeIndex", "int", "Integer", "").I(0);
    m.Add("Shading").C('Y');
    m.Add("Culling").S("CullingOff");
    oo(attribute, model);
    oo(model, joint.parent < 0 ? 0 : model_ids[static_cast<std::size_t>(joint.parent)]);
    counts[0] += 1;
    counts[1] += 1;
    for (Pending* p : {&t, &r}) {
      p->model = model;
      if (p->channel[0] >= 0 || p->channel[1] >= 0 || p->channel[2] >= 0) animated.push_back(*p);
    }
  }
  Node& s = objects.Add("AnimationStack");
  s.L(stack).S(Named(out.take, "AnimStack")).S("");
  {
    Node& p70 = s.Add("Properties70");
    P(p70, "LocalStart", "KTime", "Time", "").L(Ticks(out.start_s));
    P(p70, "LocalStop", "KTime", "Time", "").L(Ticks(out.stop_s));
    P(p70, "ReferenceStart", "KTime", "Time", "").L(Ticks(out.start_s));
    P(p70, "ReferenceStop", "KTime", "Time", "").L(Ticks(out.stop_s));
  }
  objects.Add("AnimationLayer").L(layer).S(Named("BaseLayer", "AnimLayer")).S("");
  oo(layer, stack);
  for (const Pending& p : animated) {
    const std::int64_t node = id();
    Node& cn = objects.Add("AnimationCurveNode");
    cn.L(node).S(Named(p.property == "Lcl Translation" ? "T" : "R", "AnimCurveNode")).S("");
    Node& p70 = cn.Add("Properties70");
    const char* axes[3] = {"d|X", "d|Y", "d|Z"};
    for (int k = 0; k < 3; ++k)
      P(p70, axes[k], "Number", "", "A").D(p.still[static_cast<std::size_t>(k)]);
    oo(node, layer);
    op(node, p.model, p.property);
    counts[2] += 1;
    for (int k = 0; k < 3; ++k) {
      const int c = p.channel[static_cast<std::size_t>(k)];
      if (c < 0) continue;
      const std::int64_t curve = id();
      objects.Add(Curve(curve, clip.channels[static_cast<std::size_t>(c)],
                        p.still[static_cast<std::size_t>(k)]));
      op(curve, node, axes[k]);
      counts[3] += 1;
    }
  }

  // The document around them.
  std::vector<Node> top;
  {
    Node h("FBXHeaderExtension");
    h.Add("FBXHeaderVersion").I(1003);
    h.Add("FBXVersion").I(static_cast<std::int32_t>(kVersion));
    h.Add("EncryptionType").I(0);
    Node& stamp = h.Add("CreationTimeStamp");
    stamp.Add("Version").I(1000);
    for (const char* f : {"Year", "Month", "Day", "Hour", "Minute", "Second", "Millisecond"})
      stamp.Add(f).I(std::string(f) == "Year"                               ? 1970
                     : std::string(f) == "Month" || std::string(f) == "Day" ? 1
                                                                            : 0);
    h.Add("Creator").S(out.creator);
    top.push_back(std::move(h));
  }
  top.emplace_back("FileId");
  top.back().S(std::string(reinterpret_cast<const char*>(kFileId), 16), 'R');
  top.emplace_back("CreationTime");
  top.back().S(kCreationTime);
  top.emplace_back("Creator");
  top.back().S(out.creator);
  {
    Node g("GlobalSettings");
    g.Add("Version").I(1000);
    Node& p70 = g.Add("Properties70");
    P(p70, "UpAxis", "int", "Integer", "").I(out.axes.up_axis);
    P(p70, "UpAxisSign", "int", "Integer", "").I(out.axes.up_sign);
    P(p70, "FrontAxis", "int", "Integer", "").I(out.axes.front_axis);
    P(p70, "FrontAxisSign", "int", "Integer", "").I(out.axes.front_sign);
    P(p70, "CoordAxis", "int", "Integer", "").I(out.axes.coord_axis);
    P(p70, "CoordAxisSign", "int", "Integer", "").I(out.axes.coord_sign);
    P(p70, "OriginalUpAxis", "int", "Integer", "").I(-1);
    P(p70, "OriginalUpAxisSign", "int", "Integer", "").I(1);
    P(p70, "UnitScaleFactor", "double", "Number", "").D(out.unit_cm);
    P(p70, "OriginalUnitScaleFactor", "double", "Number", "").D(out.unit_cm);
    const int mode = TimeMode(out.fps);
    P(p70, "TimeMode", "enum", "", "").I(mode);
    P(p70, "TimeSpanStart", "KTime", "Time", "").L(Ticks(out.start_s));
    P(p70, "TimeSpanStop", "KTime", "Time", "").L(Ticks(out.stop_s));
    P(p70, "CustomFrameRate", "double", "Number", "").D(mode == 14 ? out.fps : -1);
    top.push_back(std::move(g));
  }
  {
    Node d("Documents");
    d.Add("Count").I(1);
    Node& doc = d.Add("Document");
    doc.L(next_id++).S("").S("Scene");
    Node& p70 = doc.Add("Properties70");
    P(p70, "SourceObject", "object", "", "");
    P(p70, "ActiveAnimStackName", "KString", "", "").S(out.take);
    doc.Add("RootNode").L(0);
    top.push_back(std::move(d));
  }
  top.emplace_back("References");
  {
    Node defs("Definitions");
    defs.Add("Version").I(100);
    const std::pair<const char*, std::size_t> types[] = {
        {"GlobalSettings", 1},        {"Model", counts[0]},  {"NodeAttribute", counts[1]},
        {"AnimationStack", 1},        {"AnimationLayer", 1}, {"AnimationCurveNode", counts[2]},
        {"AnimationCurve", counts[3]}};
    std::size_t total = 0;
    for (const auto& [type, n] : types) total += n;
    defs.Add("Count").I(static_cast<std::int32_t>(total));
    for (const auto& [type, n] : types) {
      Node& t = defs.Add("ObjectType");
      t.S(type);
      t.Add("Count").I(static_cast<std::int32_t>(n));
      // The templates the SDK needs to make these objects' properties (a curve node's d|X is a
      // member of its compound d; a layer's weight is 100%).
      const std::string kind = type;
      if (kind == "AnimationStack") {
        Node& p70 = t.Add("PropertyTemplate").S("FbxAnimStack").Add("Properties70");
        P(p70, "Description", "KString", "", "").S("");
        for (const char* time : {"LocalStart", "LocalStop", "ReferenceStart", "ReferenceStop"})
          P(p70, time, "KTime", "Time", "").L(0);
      } else if (kind == "AnimationLayer") {
        Node& p70 = t.Add("PropertyTemplate").S("FbxAnimLayer").Add("Properties70");
        P(p70, "Weight", "Number", "", "A").D(100);
        for (const char* flag : {"Mute", "Solo", "Lock"}) P(p70, flag, "bool", "", "").I(0);
        PVector(p70, "Color", "ColorRGB", "Color", "", {0.8, 0.8, 0.8});
        for (const char* mode : {"BlendMode", "RotationAccumulationMode", "ScaleAccumulationMode"})
          P(p70, mode, "enum", "", "").I(0);
        P(p70, "BlendModeBypass", "ULongLong", "", "").L(0);
      } else if (kind == "AnimationCurveNode") {
        Node& p70 = t.Add("PropertyTemplate").S("FbxAnimCurveNode").Add("Properties70");
        P(p70, "d", "Compound", "", "");
      }
    }
    top.push_back(std::move(defs));
  }
  top.push_back(std::move(objects));
  top.push_back(std::move(connections));
  {
    Node takes("Takes");
    takes.Add("Current").S(out.take);
    Node& take = takes.Add("Take");
    take.S(out.take);
    take.Add("FileName").S(out.take + ".tak");
    take.Add("LocalTime").L(Ticks(out.start_s)).L(Ticks(out.stop_s));
    take.Add("ReferenceTime").L(Ticks(out.start_s)).L(Ticks(out.stop_s));
    top.push_back(std::move(takes));
  }

  std::string bytes("Kaydara FBX Binary  \0\x1a\0", 23);
  bytes.append(reinterpret_cast<const char*>(&kVersion), 4);
  for (std::size_t k = 0; k < top.size(); ++k) Encode(top[k], false, &bytes);
  bytes.append(13, '\0');
  bytes.append(reinterpret_cast<const char*>(kFooterId), 16);
  bytes.append(4, '\0');
  std::size_t pad = ((bytes.size() + 15) & ~static_cast<std::size_t>(15)) - bytes.size();
  bytes.append(pad == 0 ? 16 : pad, '\0');
  bytes.append(reinterpret_cast<const char*>(&kVersion), 4);
  bytes.append(120, '\0');
  bytes.append(reinterpret_cast<const char*>(kFooterMagic), 16);
  return bytes;
}

double FbxCentimetresPer(const std::string& length_unit) noexcept {
  return length_unit == "cm"   ? 1
         : length_unit == "m"  ? 100
         : length_unit == "mm" ? 0.1
         : length_unit == "in" ? 2.54
                               : 0;
}

void WriteFbx(const std::string& path, const FbxOutput& out, const std::vector<std::string>& inputs,
              const std::function<void(const std::string& temporary)>& check) {
  WriteFileAtomically(path, FormatFbx(out), inputs, check);
}

}  // namespace keyfit
