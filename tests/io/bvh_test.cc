#include "io/bvh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "io/error.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::TestData;

using BadCase = testing::BadFileCase;

// One malformed file per error (testdata/bad, written by testdata/make_testdata.py).
const BadCase kBadBvh[] = {
    {"empty.bvh", 1, 1, "empty file: expected HIERARCHY"},
    {"no_hierarchy.bvh", 1, 1, "expected HIERARCHY, got 'ROOT'"},
    {"no_root.bvh", 2, 1, "no ROOT in HIERARCHY"},
    {"no_motion.bvh", 16, 1, "missing MOTION section"},
    {"unclosed_joint.bvh", 15, 1, "unexpected MOTION: joint 'Hips' is not closed (missing '}')"},
    {"extra_brace.bvh", 16, 1, "'}' without a matching '{'"},
    {"unknown_keyword.bvh", 8, 3, "unknown keyword 'OFFSETS'"},
    {"unknown_channel.bvh", 9, 14,
     "unknown channel 'Zrot' (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or "
     "Zrotation)"},
    {"channels_too_few_names.bvh", 9, 12, "CHANNELS 3 lists 2 channel names"},
    {"channels_too_many_names.bvh", 9, 12, "CHANNELS 2 lists more than 2 channel names"},
    {"duplicate_joint.bvh", 6, 8, "duplicate joint name 'Hips'"},
    {"offset_two_numbers.bvh", 8, 3, "OFFSET needs three numbers, got 2"},
    {"frames_negative.bvh", 17, 9, "Frames: must be a non-negative whole number, got '-2'"},
    {"frames_not_a_number.bvh", 17, 9, "Frames: must be a non-negative whole number, got 'two'"},
    {"frame_time_missing.bvh", 18, 1, "missing 'Frame Time:' after 'Frames:'"},
    {"frame_time_zero.bvh", 18, 13,
     "Frame Time: must be a positive finite number of seconds, got '0'"},
    {"frame_time_negative.bvh", 18, 13,
     "Frame Time: must be a positive finite number of seconds, got '-0.1'"},
    {"frame_time_nan.bvh", 18, 13,
     "Frame Time: must be a positive finite number of seconds, got 'nan'"},
    {"row_too_short.bvh", 20, 1, "expected 9 values, got 7"},
    {"row_too_long.bvh", 19, 19, "expected 9 values, got 10"},
    {"value_not_a_number.bvh", 20, 7, "value 'x4' is not a number"},
    {"value_nan.bvh", 20, 7, "value 'nan' is not a finite number"},
    {"value_overflow.bvh", 20, 7, "value '1e400' is not a finite number"},
    {"fewer_rows.bvh", 21, 1, "expected 3 frames ('Frames:'), got 2 rows"},
    {"lying_frames.bvh", 21, 1, "expected 999999999999 frames ('Frames:'), got 2 rows"},
    {"more_rows.bvh", 20, 1, "more rows than 'Frames: 1'"},
};

class BadBvhTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadBvhTest, ExactMessageAndPlace) {
  const BadCase& c = GetParam();
  const std::string path = TestData(std::string("bad/") + c.file);
  try {
    ReadBvh(path);
    FAIL() << c.file << " parsed";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.message(), c.message) << c.file;
    EXPECT_EQ(e.line(), c.line) << c.file;
    EXPECT_EQ(e.column(), c.column) << c.file;
    EXPECT_EQ(e.path(), path);
    EXPECT_EQ(std::string(e.what()), path + ":" + std::to_string(c.line) + ":" +
                                         std::to_string(c.column) + ": " + c.message);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryError, BadBvhTest, ::testing::ValuesIn(kBadBvh),
                         [](const auto& info) {
                           std::string n = info.param.file;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

TEST(BvhTest, UnreadableFileIsAnIoErrorNamingIt) {
  try {
    ReadBvh("/nonexistent/dir/x.bvh");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/dir/x.bvh: cannot open: No such file or directory");
  }
}

TEST(BvhTest, DeepNestingIsAnErrorNotACrash) {
  std::string text = "HIERARCHY\n";
  for (int i = 0; i < 5000; ++i) text += (i ? "JOINT j" : "ROOT j") + std::to_string(i) + " {\n";
  try {
    ParseBvh(text, "deep.bvh");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.message(), "joints nested more than 512 deep");
    EXPECT_EQ(e.line(), 514u);
  }
}

TEST(BvhTest, CrlfTabsScientificNoLeadingZeroNoFinalNewline) {
  const SampledFile s_file = ReadBvh(TestData("bvh/crlf_tabs.bvh"));
  const Samples& s = s_file.samples;
  EXPECT_EQ(s.frame_time_s, 0.0083333);
  ASSERT_EQ(s.frames(), 5u);
  ASSERT_EQ(s.channels(), 9u);
  EXPECT_EQ(s.infos[0].name, "Hips.Xposition");
  EXPECT_EQ(s.infos[8].name, "Spine.Xrotation");
  EXPECT_EQ(s_file.skeleton.joints.size(), 3u);  // Hips, Spine, End Site
  EXPECT_TRUE(s_file.skeleton.joints[2].end_site);
  EXPECT_EQ(s_file.skeleton.joints[1].offset[1], 5.5);
  // Values are 10 sin(0.1 frame + channel) plus noise of 0.01, some in scientific notation.
  EXPECT_NEAR(s.at(0, 0), 10 * std::sin(0.0), 0.02);
  EXPECT_NEAR(s.at(4, 3), 10 * std::sin(0.4 + 3), 0.02);
  EXPECT_DOUBLE_EQ(s.times_s[4], 4 * 0.0083333);
}

TEST(BvhTest, SeveralRootsOrdersColonsSixChannelsAndOddFrameTime) {
  const SampledFile s_file = ReadBvh(TestData("bvh/multiroot_orders.bvh"));
  const Samples& s = s_file.samples;
  EXPECT_EQ(s.frame_time_s, 0.00833347222);  // exactly as written
  EXPECT_EQ(s.channels(), 24u);
  int roots = 0;
  std::vector<std::string> orders;
  for (const Joint& j : s_file.skeleton.joints) {
    roots += j.parent < 0;
    if (!j.end_site) orders.push_back(Skeleton::RotationOrder(j));
  }
  EXPECT_EQ(roots, 2);
  EXPECT_EQ(orders, (std::vector<std::string>{"XYZ", "ZXY", "YZX", "ZYX"}));
  EXPECT_EQ(s.infos[6].name, "mixamorig:Spine.Xposition");
  EXPECT_EQ(s.infos[6].joint, "mixamorig:Spine");
  EXPECT_EQ(s_file.skeleton.joints[3].offset, (std::array<double, 3>{0, 0, 0}));  // zero End Site
}

TEST(BvhTest, OneJointOneFrame) {
  const SampledFile s_file = ReadBvh(TestData("bvh/one_joint.bvh"));
  const Samples& s = s_file.samples;
  ASSERT_EQ(s.frames(), 1u);
  EXPECT_EQ(s.at(0, 1), -2.25);
}

// Write then read: the identical hierarchy, values within 1e-6.
void ExpectRoundTrip(const SampledFile& s_file) {
  const Samples& s = s_file.samples;
  const std::string text = FormatBvh(s_file.skeleton, s.frame_time_s, s.values.data(), s.frames());
  const SampledFile back_file = ParseBvh(text, "roundtrip.bvh");
  const Samples& back = back_file.samples;
  testing::ExpectSameSkeleton(s_file.skeleton, back_file.skeleton);
  EXPECT_EQ(back.frame_time_s, s.frame_time_s);
  ASSERT_EQ(back.values.size(), s.values.size());
  double worst = 0;
  for (std::size_t i = 0; i < s.values.size(); ++i)
    worst = std::max(worst, std::fabs(back.values[i] - s.values[i]));
  EXPECT_LE(worst, 1e-6);
}

TEST(BvhTest, RoundTripsTheProjectsFiles) {
  for (const char* f :
       {"walk.bvh", "bvh/crlf_tabs.bvh", "bvh/multiroot_orders.bvh", "bvh/one_joint.bvh"})
    ExpectRoundTrip(ReadBvh(TestData(f)));
}

// A random hierarchy: joints under random earlier joints, random channel subsets in random
// orders, End Sites on some leaves, offsets of any sign and size.
SampledFile RandomBvh(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> joints(1, 25), frames(1, 40), coin(0, 1), exponent(-3, 3);
  std::uniform_real_distribution<double> u(-1, 1);
  const Dof rotations[] = {Dof::kXRotation, Dof::kYRotation, Dof::kZRotation};
  const Dof positions[] = {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition};
  SampledFile file;
  Skeleton& skel = file.skeleton;
  // Depth-first order: each new joint's parent is on the path from the root to the last joint.
  std::vector<int> path;
  const int n = joints(rng);
  for (int j = 0; j < n; ++j) {
    while (!path.empty() && coin(rng) && coin(rng)) path.pop_back();
    Joint joint;
    joint.name = "joint_" + std::to_string(j) + (j % 4 == 1 ? ":x" : "");
    joint.parent = path.empty() ? -1 : path.back();
    for (double& o : joint.offset) o = u(rng) * std::pow(10.0, exponent(rng));
    std::vector<Dof> dofs;
    if (joint.parent < 0 || coin(rng)) dofs.insert(dofs.end(), positions, positions + 3);
    dofs.insert(dofs.end(), rotations, rotations + 3);
    std::shuffle(dofs.begin(), dofs.end(), rng);
    dofs.resize(1 + rng() % dofs.size());
    joint.channels = dofs;
    skel.joints.push_back(joint);
    path.push_back(static_cast<int>(skel.joints.size()) - 1);
    if (coin(rng)) {  // an End Site closes this joint
      Joint end;
      end.name = "End Site";
      end.parent = path.back();
      end.end_site = true;
      for (double& o : end.offset) o = u(rng);
      skel.joints.push_back(end);
      path.pop_back();
    }
  }
  file.samples.infos = BvhChannelInfos(skel);
  file.samples.frame_time_s = 1.0 / (24 + static_cast<double>(rng() % 217));
  const int f = frames(rng);
  for (int i = 0; i < f; ++i) file.samples.times_s.push_back(i * file.samples.frame_time_s);
  file.samples.values.resize(f * file.samples.channels());
  for (double& v : file.samples.values) v = u(rng) * 720;
  return file;
}

TEST(BvhTest, RandomWriteThenReadRoundTrips) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    const SampledFile file = RandomBvh(rng);
    SCOPED_TRACE(seed);
    ExpectRoundTrip(file);
    const SampledFile back = ParseBvh(FormatBvh(file.skeleton, file.samples.frame_time_s,
                                                file.samples.values.data(), file.samples.frames()),
                                      "random.bvh");
    ASSERT_EQ(back.samples.channels(), file.samples.channels());
    for (std::size_t c = 0; c < back.samples.channels(); ++c) {
      EXPECT_EQ(back.samples.infos[c].name, file.samples.infos[c].name);
      EXPECT_EQ(back.samples.infos[c].dof, file.samples.infos[c].dof);
    }
  }
}

TEST(BvhTest, LargeSkeletonAndManyFrames) {
  // 170 joints in a chain of chains, 20000 frames.
  std::string text =
      "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition "
      "Zposition Zrotation Xrotation Yrotation\n";
  int open = 1;
  for (int j = 1; j < 170; ++j) {
    text += "JOINT j" + std::to_string(j) +
            "\n{\nOFFSET 1 2 3\nCHANNELS 3 Zrotation Xrotation "
            "Yrotation\n";
    ++open;
    if (j % 10 == 0) {
      text += "End Site\n{\nOFFSET 0 0 1\n}\n";
      for (int k = 0; k < 9; ++k, --open) text += "}\n";
    }
  }
  for (; open > 0; --open) text += "}\n";
  const std::size_t channels = 6 + 169 * 3;
  text += "MOTION\nFrames: 20000\nFrame Time: 0.008333\n";
  std::string row;
  for (std::size_t c = 0; c < channels; ++c) row += (c ? " " : "") + std::to_string(c % 17) + ".25";
  for (int f = 0; f < 20000; ++f) text += row + "\n";
  const SampledFile s_file = ParseBvh(text, "big.bvh");
  const Samples& s = s_file.samples;
  EXPECT_EQ(s.frames(), 20000u);
  EXPECT_EQ(s.channels(), channels);
  EXPECT_EQ(s.at(19999, channels - 1), static_cast<double>((channels - 1) % 17) + 0.25);
}

TEST(BvhTest, WritesAreAtomicAndNeverReplaceAnInput) {
  testing::TempDir dir;
  const SampledFile s_file = ReadBvh(TestData("bvh/one_joint.bvh"));
  const Samples& s = s_file.samples;
  // Into a folder that does not exist: an error, and nothing is left behind.
  EXPECT_THROW(WriteBvh(dir.Path("missing/out.bvh"), s_file.skeleton, 0.04, s.values.data(), 1, {}),
               IoError);
  // Over an input: refused, the input untouched.
  const std::string input = dir.Path("in.bvh");
  testing::WriteText(input, "original");
  try {
    WriteBvh(input, s_file.skeleton, 0.04, s.values.data(), 1, {input});
    FAIL();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), input + ": refusing to write over the input file " + input);
  }
  EXPECT_EQ(testing::ReadText(input), "original");
  // A normal write leaves exactly the file.
  WriteBvh(dir.Path("out.bvh"), s_file.skeleton, 0.04, s.values.data(), 1, {input});
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    files += e.is_regular_file();
  EXPECT_EQ(files, 2u);
  EXPECT_EQ(ReadBvh(dir.Path("out.bvh")).samples.at(0, 2), 3.0);
}

}  // namespace
}  // namespace keyfit
