// The batch's parts that a run's end-to-end test (tests/cli/batch_test.sh) cannot pin: the shard
// hash, the shard option, SHA-256, the manifest reader, the request's refusals.
#include "convert/batch.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "io/error.h"
#include "test_util.h"

namespace keyfit {
namespace {

TEST(BatchTest, ShardsPartitionThePathsByAStableHash) {
  // FNV-1a 64 of "a" is 0xaf63dc4c8601ec8c (the published test vector): the hash every worker
  // computes alike.
  EXPECT_EQ(ShardOf("a", 1000000007), 0xaf63dc4c8601ec8cull % 1000000007);
  EXPECT_EQ(ShardOf("", 1000000007), 14695981039346656037ull % 1000000007);
  std::set<std::size_t> used;
  for (int i = 0; i < 200; ++i) {
    const std::string path =
        "subject" + std::to_string(i % 17) + "/take_" + std::to_string(i) + ".bvh";
    const std::size_t s = ShardOf(path, 7);
    EXPECT_LT(s, 7u);
    EXPECT_EQ(s, ShardOf(path, 7));  // the same every time
    used.insert(s);
  }
  EXPECT_EQ(used.size(), 7u);  // and every shard gets some
}

TEST(BatchTest, ShardOptionIsIOfN) {
  std::size_t i = 9, n = 9;
  ParseShard("2/5", &i, &n);
  EXPECT_EQ(i, 2u);
  EXPECT_EQ(n, 5u);
  testing::ExpectThrowsWithMessage<UsageError>(
      [&] { ParseShard("3/2", &i, &n); },
      "--shard 3/2: part 3 of 2 does not exist (parts are 0 to 1)");
  testing::ExpectThrowsWithMessage<UsageError>(
      [&] { ParseShard("0/0", &i, &n); },
      "--shard 0/0: N, the number of parts, must be at least 1");
  for (const char* bad : {"", "1", "a/b", "-1/2", "1/2/3", "1.5/2"})
    EXPECT_THROW(ParseShard(bad, &i, &n), UsageError) << bad;
}

TEST(BatchTest, Sha256OfTheStandardVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(BatchTest, ManifestLeavesOutALastLineCutShortAndRefusesAGarbledOne) {
  const testing::TempDir dir;
  const std::string path = dir.Path("manifest.jsonl");
  const std::string a = R"({"input":"a.bvh","status":"ok","keys":3})";
  const std::string b = R"({"input":"b.bvh","status":"failed","message":"b.bvh:1:1: x"})";
  testing::WriteText(path, a + "\n" + b + "\n" + R"({"input":"c.bv)");
  std::string note;
  const std::vector<ClipRecord> r = ReadManifest(path, &note);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].input, "a.bvh");
  EXPECT_EQ(r[0].keys, 3u);
  EXPECT_EQ(r[1].message, "b.bvh:1:1: x");
  EXPECT_EQ(note, path + ": line 3 was cut short (a run stopped while writing it): left out");
  testing::WriteText(path, a + "\n{\"input\": 3}\n" + b + "\n");
  EXPECT_THROW(ReadManifest(path, &note), ParseError);
  testing::WriteText(path, a + "\nnot json\n");
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ReadManifest(path, &note); },
      path + ":2: not a manifest record (not JSON): remove the line, or --refresh to start again");
  EXPECT_TRUE(ReadManifest(dir.Path("none.jsonl"), &note).empty());
}

TEST(BatchTest, RefusesWhatCannotWorkBeforeAnyClip) {
  const testing::TempDir dir;
  BatchRequest r;
  r.output = dir.Path("out");
  testing::ExpectThrowsWithMessage<UsageError>([&] { RunBatch(r); },
                                               "no inputs: give files or directories");
  r.inputs = {dir.Path("nothing")};
  testing::ExpectThrowsWithMessage<UsageError>([&] { RunBatch(r); },
                                               dir.Path("nothing") + ": no such file or directory");
  std::filesystem::create_directories(dir.Path("empty"));
  r.inputs = {dir.Path("empty")};
  testing::ExpectThrowsWithMessage<UsageError>(
      [&] { RunBatch(r); }, "no motion files (BVH, CSV, C3D, AMC, glTF) in the inputs");
  r.inputs = {std::string(KEYFIT_TESTDATA) + "/walk.bvh"};
  r.per_path = {{"*", "keys=per-frame"}};
  testing::ExpectThrowsWithMessage<UsageError>(
      [&] { RunBatch(r); }, "keys: 'per-frame' is not one of per-channel, per-joint");
  EXPECT_FALSE(std::filesystem::exists(dir.Path("out")));
}

}  // namespace
}  // namespace keyfit
