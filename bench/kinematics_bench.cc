// Forward kinematics: world positions of a 60-joint skeleton over 10,000 frames, one core.
#include <benchmark/benchmark.h>

#include <random>

#include "fit/kinematics.h"

namespace keyfit {
namespace {

struct FkFixture {
  Skeleton skeleton;
  std::vector<ChannelInfo> infos;
  std::vector<double> values;
  std::size_t frames = 10000;
  FkFixture() {
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> u(-1, 1);
    const char* names[] = {"Xposition", "Yposition", "Zposition",
                           "Xrotation", "Yrotation", "Zrotation"};
    for (int j = 0; j < 60; ++j) {
      Joint joint;
      joint.name = "j" + std::to_string(j);
      joint.parent = j == 0 ? -1 : static_cast<int>(rng() % static_cast<unsigned>(j));
      joint.offset = {u(rng) * 10, u(rng) * 10, u(rng) * 10};
      if (j == 0) joint.channels = {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition};
      for (Dof d : {Dof::kZRotation, Dof::kXRotation, Dof::kYRotation}) joint.channels.push_back(d);
      for (Dof d : joint.channels)
        infos.push_back({joint.name + "." + names[static_cast<int>(d)], joint.name, d, "deg"});
      skeleton.joints.push_back(joint);
    }
    values.resize(frames * infos.size());
    for (double& v : values) v = u(rng) * 180;
  }
};

void BM_ForwardKinematics(benchmark::State& state) {
  const FkFixture fx;
  const Rig rig(fx.skeleton, fx.infos);
  std::vector<Eigen::Quaterniond> rotation(rig.joints());
  std::vector<Eigen::Vector3d> position(rig.joints());
  PoseScratch scratch(rig);
  std::size_t joint_frames = 0;
  for (auto _ : state) {
    for (std::size_t f = 0; f < fx.frames; ++f) {
      rig.Pose(fx.values.data() + f * fx.infos.size(), scratch, rotation.data(), position.data());
      benchmark::DoNotOptimize(position.data());
    }
    joint_frames += fx.frames * rig.joints();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(joint_frames));
}
BENCHMARK(BM_ForwardKinematics)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace keyfit
