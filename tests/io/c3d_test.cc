#include "io/c3d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include "fit/fitter.h"
#include "fit/measure.h"
#include "io/error.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::ExpectThrowsWithMessage;

// --- a C3D written here by hand, byte by byte, in any processor type ---------------------------

struct Motion {
  std::vector<std::string> labels;
  std::size_t frames = 0;
  std::vector<double> xyz;    // frames x points x 3
  std::vector<bool> missing;  // frames x points: residual -1
  double rate = 100;
  std::size_t first_frame = 1;
  std::string units = "mm";
  std::size_t analog = 0;  // analog samples per frame (values written, to be skipped)
};

struct Layout {
  C3dProcessor processor = C3dProcessor::kIntel;
  bool floats = true;
  double scale = 0.5;            // int16 points: value = word * scale
  bool zero_blocks = false;      // the parameter section's block count 0 (a known-broken writer)
  bool zero_data_start = false;  // POINT:DATA_START 0 (likewise)
  int declared_blocks = 2;       // the parameter section's block count as the header states it
};

class Writer {
 public:
  explicit Writer(C3dProcessor p) : p_(p) {}
  void U16(std::string& out, std::size_t at, std::uint16_t v) const {
    if (p_ == C3dProcessor::kSgi) {
      out[at] = static_cast<char>(v >> 8), out[at + 1] = static_cast<char>(v & 0xff);
    } else {
      out[at] = static_cast<char>(v & 0xff), out[at + 1] = static_cast<char>(v >> 8);
    }
  }
  void F32(std::string& out, std::size_t at, float f) const {
    unsigned char b[4];
    if (p_ == C3dProcessor::kDec) f *= 4;  // VAX F: bias 129, words swapped
    std::memcpy(b, &f, 4);                 // little-endian IEEE here
    if (p_ == C3dProcessor::kSgi) {
      for (int k = 0; k < 4; ++k) out[at + k] = static_cast<char>(b[3 - k]);
    } else if (p_ == C3dProcessor::kDec) {
      out[at] = static_cast<char>(b[2]), out[at + 1] = static_cast<char>(b[3]);
      out[at + 2] = static_cast<char>(b[0]), out[at + 3] = static_cast<char>(b[1]);
    } else {
      for (int k = 0; k < 4; ++k) out[at + k] = static_cast<char>(b[k]);
    }
  }
  std::string Word(int v) const {
    std::string s(2, '\0');
    U16(s, 0, static_cast<std::uint16_t>(v));
    return s;
  }
  std::string Float(float f) const {
    std::string s(4, '\0');
    F32(s, 0, f);
    return s;
  }

 private:
  C3dProcessor p_;
};

std::string Record(const Writer& w, int id, const std::string& name, const std::string& body,
                   bool last = false) {
  std::string r;
  r += static_cast<char>(name.size());
  r += static_cast<char>(id);
  r += name;
  r += w.Word(last ? 0 : static_cast<int>(2 + body.size()));
  return r + body;
}
std::string Param(const Writer& w, int group, const std::string& name, int type,
                  const std::vector<int>& dims, const std::string& data) {
  std::string body;
  body += static_cast<char>(type);
  body += static_cast<char>(dims.size());
  for (int d : dims) body += static_cast<char>(d);
  return Record(w, group, name, body + data + '\0');
}

std::string Build(const Motion& m, const Layout& l) {
  const Writer w(l.processor);
  const std::size_t points = m.labels.size();
  std::string params;
  params += Record(w, -1, "POINT", std::string(1, '\0'));
  params += Param(w, 1, "USED", 2, {}, w.Word(static_cast<int>(points)));
  params += Param(w, 1, "SCALE", 4, {}, w.Float(static_cast<float>(l.floats ? -l.scale : l.scale)));
  params += Param(w, 1, "RATE", 4, {}, w.Float(static_cast<float>(m.rate)));
  params += Param(w, 1, "DATA_START", 2, {}, w.Word(l.zero_data_start ? 0 : 4));
  std::string labels;
  for (const std::string& s : m.labels)
    labels += s.substr(0, 8) + std::string(8 - std::min<std::size_t>(s.size(), 8), ' ');
  params += Param(w, 1, "LABELS", -1, {8, static_cast<int>(points)}, labels);
  params += Param(w, 1, "UNITS", -1, {static_cast<int>(m.units.size())}, m.units);
  params += Record(w, -2, "ANALOG", std::string(1, '\0'));
  params += Param(w, 2, "RATE", 4, {}, w.Float(static_cast<float>(m.rate * 2)));
  params += Record(w, 0, "", "", true);  // the end: name length 0
  EXPECT_LE(params.size() + 4, 2u * 512);

  std::string out(3 * 512, '\0');  // header, two parameter blocks; the data from block 4
  out[0] = 2;
  out[1] = 0x50;
  w.U16(out, 2, static_cast<std::uint16_t>(points));
  w.U16(out, 4, static_cast<std::uint16_t>(m.analog));
  w.U16(out, 6, static_cast<std::uint16_t>(m.first_frame));
  w.U16(out, 8, static_cast<std::uint16_t>(m.first_frame + m.frames - 1));
  w.F32(out, 12, static_cast<float>(l.floats ? -l.scale : l.scale));
  w.U16(out, 16, 4);
  w.F32(out, 20, static_cast<float>(m.rate));
  out[512] = 1;
  out[513] = 0x50;
  out[514] = static_cast<char>(l.zero_blocks ? 0 : l.declared_blocks);
  out[515] = static_cast<char>(static_cast<int>(l.processor));
  std::memcpy(&out[516], params.data(), params.size());
  for (std::size_t f = 0; f < m.frames; ++f) {
    for (std::size_t p = 0; p < points; ++p) {
      const double* v = &m.xyz[(f * points + p) * 3];
      const bool gone = m.missing[f * points + p];
      if (l.floats) {
        for (int k = 0; k < 3; ++k) out += w.Float(gone ? 0.0f : static_cast<float>(v[k]));
        out += w.Float(gone ? -1.0f : 2.0f);
      } else {
        for (int k = 0; k < 3; ++k)
          out += w.Word(gone ? 0 : static_cast<int>(std::lround(v[k] / l.scale)));
        out += w.Word(gone ? -1 : 3);
      }
    }
    for (std::size_t a = 0; a < m.analog; ++a)
      out += l.floats ? w.Float(1234.5f) : w.Word(-7);  // must be skipped
  }
  out.resize((out.size() + 511) / 512 * 512, '\0');
  return out;
}

// Three markers over 40 frames; values on the int16 grid of scale 0.5 so that every layout holds
// them exactly; marker B missing for frames 10..19.
Motion Sample() {
  Motion m;
  m.labels = {"A", "B", "LKNE"};
  m.frames = 40;
  m.first_frame = 7;
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> word(-3000, 3000);
  for (std::size_t f = 0; f < m.frames; ++f)
    for (std::size_t p = 0; p < 3; ++p) {
      for (int k = 0; k < 3; ++k) m.xyz.push_back(0.5 * word(rng));
      m.missing.push_back(p == 1 && f >= 10 && f < 20);
    }
  return m;
}

void ExpectMotion(const Motion& m, const C3dFile& c) {
  ASSERT_EQ(c.labels, m.labels);
  ASSERT_EQ(c.frames, m.frames);
  EXPECT_EQ(c.first_frame, m.first_frame);
  EXPECT_EQ(c.rate_hz, m.rate);
  EXPECT_EQ(c.units, m.units);
  for (std::size_t f = 0; f < m.frames; ++f)
    for (std::size_t p = 0; p < m.labels.size(); ++p)
      for (int k = 0; k < 3; ++k) {
        const std::size_t i = (f * m.labels.size() + p) * 3 + k;
        if (m.missing[f * m.labels.size() + p])
          EXPECT_TRUE(std::isnan(c.xyz[i])) << f << " " << p;
        else
          EXPECT_EQ(c.xyz[i], m.xyz[i]) << f << " " << p << " " << k;
      }
}

TEST(C3dTest, EveryProcessorTypeAndPointFormatGivesTheSamePoints) {
  const Motion m = Sample();
  for (const C3dProcessor p : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kSgi})
    for (const bool floats : {true, false}) {
      SCOPED_TRACE(::testing::Message() << static_cast<int>(p) << (floats ? " float" : " int16"));
      Layout l;
      l.processor = p;
      l.floats = floats;
      const C3dFile c = ParseC3d(Build(m, l), "m.c3d");
      EXPECT_EQ(c.processor, p);
      EXPECT_EQ(c.float_points, floats);
      ExpectMotion(m, c);
    }
}

TEST(C3dTest, AnalogDataIsSkippedAndSaid) {
  Motion m = Sample();
  m.analog = 5;
  for (const bool floats : {true, false}) {
    Layout l;
    l.floats = floats;
    const C3dFile c = ParseC3d(Build(m, l), "m.c3d");
    ExpectMotion(m, c);
    ASSERT_EQ(c.repairs.size(), 1u);
    EXPECT_EQ(c.repairs[0], "analog data (5 samples per frame, 200 Hz) skipped");
  }
}

TEST(C3dTest, SamplesAreChannelsPerMarkerWithTheFirstFramesTimeAndTheUnit) {
  const Motion m = Sample();
  const SampledFile s = C3dSamples(ParseC3d(Build(m, Layout()), "m.c3d"), "m.c3d");
  EXPECT_EQ(s.format, SampleFormat::kC3d);
  EXPECT_EQ(s.length_unit, "mm");
  ASSERT_EQ(s.samples.channels(), 9u);
  EXPECT_EQ(s.samples.infos[3].name, "B.x");
  EXPECT_EQ(s.samples.infos[5].name, "B.z");
  EXPECT_EQ(s.samples.infos[5].joint, "B");
  EXPECT_EQ(s.samples.infos[5].dof, Dof::kZPosition);
  EXPECT_FALSE(s.samples.infos[5].is_angle());
  EXPECT_DOUBLE_EQ(s.samples.times_s[0], 6 / 100.0);  // first frame 7
  EXPECT_EQ(s.samples.frame_time_s, 0.01);
  EXPECT_EQ(s.samples.Missing(4), 10u);
  EXPECT_EQ(s.samples.Missing(0), 0u);
  s.samples.Validate();
}

TEST(C3dTest, KnownBrokenFilesAreReadAndTheRepairSaid) {
  const Motion m = Sample();
  Layout l;
  l.zero_blocks = true;
  l.zero_data_start = true;
  const C3dFile c = ParseC3d(Build(m, l), "m.c3d");
  ExpectMotion(m, c);
  ASSERT_EQ(c.repairs.size(), 2u);
  EXPECT_EQ(c.repairs[0], "the parameter section says 0 blocks: read 1 (up to its end marker)");
  EXPECT_EQ(c.repairs[1], "POINT:DATA_START is 0: used the header's block 4");
}

// Phoenix Technologies' writer (c3d.org sample 13): a parameter section that states fewer blocks
// than its records fill, the data where the header says. Read as BTK and ezc3d read it.
TEST(C3dTest, AParameterSectionLongerThanItsStatedBlocksIsReadToItsEndMarker) {
  Motion m = Sample();
  m.labels.clear();
  for (int i = 0; i < 80; ++i) m.labels.push_back("M" + std::to_string(i));  // 640 label bytes
  m.xyz.clear();
  m.missing.assign(m.frames * m.labels.size(), false);
  for (std::size_t i = 0; i < m.frames * m.labels.size() * 3; ++i)
    m.xyz.push_back(0.5 * static_cast<double>(i % 997));
  for (const C3dProcessor p : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kSgi}) {
    Layout l;
    l.processor = p;
    l.declared_blocks = 1;
    const C3dFile c = ParseC3d(Build(m, l), "phoenix.c3d");
    ExpectMotion(m, c);
    ASSERT_EQ(c.repairs.size(), 1u);
    EXPECT_EQ(c.repairs[0],
              "the parameter section says 1 blocks, its parameters fill 2: read them all (up to "
              "the data at block 4)");
  }
  // Stated right, nothing is said.
  EXPECT_TRUE(ParseC3d(Build(m, Layout()), "m.c3d").repairs.empty());
}

// A header whose first frame is 0 (C3D counts from 1): read as frame 1, at time 0, said.
TEST(C3dTest, AFirstFrameOfZeroIsReadAsFrameOneAtTimeZero) {
  Motion m = Sample();
  m.first_frame = 0;
  Layout l;
  l.processor = C3dProcessor::kDec;
  const std::string bytes = Build(m, l);
  const C3dFile c = ParseC3d(bytes, "dec.c3d");
  EXPECT_EQ(c.first_frame, 1u);
  EXPECT_EQ(c.frames, m.frames);
  ASSERT_EQ(c.repairs.size(), 1u);
  EXPECT_EQ(c.repairs[0], "the header's first frame is 0 (C3D counts from 1): read as frame 1");
  const SampledFile s = C3dSamples(c, "dec.c3d");
  EXPECT_EQ(s.samples.times_s.front(), 0.0);
  EXPECT_DOUBLE_EQ(s.samples.times_s.back(), (m.frames - 1) / m.rate);
  s.samples.Validate();
}

TEST(C3dTest, AllZeroCoordinatesAreMissing) {
  Motion m = Sample();
  for (int k = 0; k < 3; ++k) m.xyz[(5 * 3 + 2) * 3 + k] = 0;  // frame 5, LKNE at the origin
  const C3dFile c = ParseC3d(Build(m, Layout()), "m.c3d");
  EXPECT_TRUE(std::isnan(c.xyz[(5 * 3 + 2) * 3]));
  ASSERT_EQ(c.repairs.size(), 1u);
  EXPECT_EQ(c.repairs[0],
            "1 sample(s) at exactly (0, 0, 0) with a valid residual taken as missing");
}

TEST(C3dTest, WrittenAndReadBackGivesTheSamePointsAndGaps) {
  const Motion m = Sample();
  std::vector<double> values = m.xyz;
  for (std::size_t i = 0; i < m.missing.size(); ++i)
    if (m.missing[i])
      for (int k = 0; k < 3; ++k) values[i * 3 + k] = NAN;
  const std::string bytes = FormatC3d(m.labels, "mm", 100, 7, m.frames, values.data());
  EXPECT_EQ(bytes.size() % 512, 0u);
  const C3dFile c = ParseC3d(bytes, "w.c3d");
  EXPECT_TRUE(c.float_points);
  EXPECT_TRUE(c.repairs.empty());
  ExpectMotion(m, c);
}

TEST(C3dTest, ChannelsMustBePointsToBeWritten) {
  EXPECT_EQ(C3dLabels({"A.x", "A.y", "A.z", "B.C.x", "B.C.y", "B.C.z"}),
            (std::vector<std::string>{"A", "B.C"}));
  ExpectThrowsWithMessage<InvalidArgument>(
      [] {
        C3dLabels({"A.x", "A.z", "A.y"});
      },
      "channel 'A.z': C3D holds points, channels LABEL.x, LABEL.y, LABEL.z in that order");
  ExpectThrowsWithMessage<InvalidArgument>(
      [] {
        C3dLabels({"A.x", "B.y", "B.z"});
      },
      "channel 'B.y': C3D holds points, channels LABEL.x, LABEL.y, LABEL.z in that order");
}

// --- malformed files: exact messages, byte offsets ------------------------------------------

TEST(C3dTest, MalformedFilesGetTheirPlaceAndNeverAnAllocationTheyDoNotHold) {
  const std::string good = Build(Sample(), Layout());
  ExpectThrowsWithMessage<ParseError>([&] { ParseC3d(good.substr(0, 100), "t.c3d"); },
                                      "t.c3d: byte 100: the header needs 512 bytes, the file has "
                                      "100");
  std::string not_c3d = good;
  not_c3d[1] = 0x51;
  ExpectThrowsWithMessage<ParseError>([&] { ParseC3d(not_c3d, "t.c3d"); },
                                      "t.c3d: byte 1: not a C3D file: byte 2 of the header is 81, "
                                      "not 80");
  std::string past = good;
  past[0] = 90;  // parameters in block 90
  ExpectThrowsWithMessage<ParseError>(
      [&] { ParseC3d(past, "t.c3d"); },
      "t.c3d: byte 45568: the parameter section (block 90) (4 bytes) runs past the end of the "
      "file (3584 bytes)");
  std::string processor = good;
  processor[515] = 99;
  ExpectThrowsWithMessage<ParseError>(
      [&] { ParseC3d(processor, "t.c3d"); },
      "t.c3d: byte 515: unknown processor type 99 (84 Intel, 85 DEC, 86 SGI)");
  // A frame count that lies: 65,017 frames of 48 bytes in a 3,584-byte file.
  std::string lies = good;
  lies[8] = static_cast<char>(0xff), lies[9] = static_cast<char>(0xfd);
  ExpectThrowsWithMessage<ParseError>(
      [&] { ParseC3d(lies, "t.c3d"); },
      "t.c3d: byte 1536: 65017 frames of 48 bytes need 3120816 bytes from here, the file has "
      "2048");
  ExpectThrowsWithMessage<ParseError>(
      [&] { ParseC3d(good.substr(0, 1536 + 100), "t.c3d"); },
      "t.c3d: byte 1536: 40 frames of 48 bytes need 1920 bytes from here, the file has 100");
  // No points, or no frames: refused before any label or point is made (a point count of 65535
  // with no frames would otherwise cost 65535 labels for a few bytes).
  std::string none = good;
  none[2] = 0, none[3] = 0;
  ExpectThrowsWithMessage<ParseError>([&] { ParseC3d(none, "t.c3d"); },
                                      "t.c3d: byte 2: no points (markers) in the file");
  std::string empty = good;
  empty[8] = 6, empty[9] = 0;  // the last frame 6, before the first (7)
  empty[2] = static_cast<char>(0xff), empty[3] = static_cast<char>(0xff);
  ExpectThrowsWithMessage<ParseError>(
      [&] { ParseC3d(empty, "t.c3d"); },
      "t.c3d: byte 8: no frames of point data (the last frame is before the first)");
  std::string type = good;
  type[516 + 2 + 5 + 2 + 1 + 2 + 4 + 2] = 3;  // USED's data type
  ExpectThrowsWithMessage<ParseError>([&] { ParseC3d(type, "t.c3d"); },
                                      "t.c3d: byte 534: parameter 'USED': unknown data type 3");
}

// Any prefix and any single corrupted byte: data or a ParseError, nothing else.
TEST(C3dTest, AnyTruncationOrCorruptByteIsDataOrAParseError) {
  const std::string good = Build(Sample(), Layout());
  std::mt19937_64 rng(11);
  for (std::size_t n = 0; n < good.size(); n += 37) {
    try {
      ParseC3d(good.substr(0, n), "t.c3d");
    } catch (const ParseError&) {
    }
  }
  for (int i = 0; i < 3000; ++i) {
    std::string bad = good;
    bad[rng() % 1600] = static_cast<char>(rng());
    try {
      ParseC3d(bad, "t.c3d");
    } catch (const ParseError&) {
    }
  }
}

// testdata/c3d: the same three markers written by testdata/make_testdata.py (Python, from the
// C3D User Guide) as Intel int16 with analog data, SGI float and DEC int16 with a broken block
// count: the same points as each other and as csv/markers_gap.csv, gaps included.
TEST(C3dTest, TheThreeProcessorTypesOfTestdataGiveThePointsOfItsCsv) {
  const SampledFile csv = ReadSampled(testing::TestData("csv/markers_gap.csv"));
  for (const char* name :
       {"c3d/markers_intel_int16.c3d", "c3d/markers_sgi_float.c3d", "c3d/markers_dec_int16.c3d"}) {
    SCOPED_TRACE(name);
    const SampledFile c = ReadSampled(testing::TestData(name));
    ASSERT_EQ(c.samples.channels(), csv.samples.channels());
    for (std::size_t ch = 0; ch < csv.samples.channels(); ++ch)
      EXPECT_EQ(c.samples.infos[ch].name, csv.samples.infos[ch].name);
    ASSERT_EQ(c.samples.frames(), csv.samples.frames());
    EXPECT_EQ(c.samples.Missing(0), 50u);
    for (std::size_t i = 0; i < csv.samples.values.size(); ++i) {
      const double want = csv.samples.values[i], got = c.samples.values[i];
      ASSERT_TRUE(std::isnan(want) ? std::isnan(got) : got == want) << i << ": " << got;
    }
    for (std::size_t f = 0; f < csv.samples.frames(); ++f)
      ASSERT_NEAR(c.samples.times_s[f], csv.samples.times_s[f], 1e-12);
  }
}

// --- the real files --------------------------------------------------------------------------

TEST(C3dTest, TheSampleFilesReadFitWithinToleranceAndBakeBack) {
  KEYFIT_NEEDS_MOCAP();
  struct Known {
    const char* file;
    std::size_t points, frames;
    double rate;
    bool floats;
  };
  for (const Known& k : {Known{"other/c3dorg_eb015pi_pc_int16.c3d", 26, 450, 50, false},
                         Known{"other/c3dorg_phasespace_30hz.c3d", 40, 701, 30, true}}) {
    SCOPED_TRACE(k.file);
    const std::string path = testing::MocapDir() + "/" + k.file;
    const C3dFile c = ReadC3dFile(path);
    EXPECT_EQ(c.points(), k.points);
    EXPECT_EQ(c.frames, k.frames);
    EXPECT_EQ(c.rate_hz, k.rate);
    EXPECT_EQ(c.float_points, k.floats);
    const SampledFile s = C3dSamples(c, path);
    EXPECT_TRUE(s.samples.HasGaps());
    FitOptions o;
    o.tolerance.position = 1;
    const Clip clip = FitClip(s.samples, o);
    EXPECT_LE(testing::WorstRatio(clip, s.samples, 1, 1), 1.0);
    // Baked back to C3D at the source's frames, gaps missing again.
    std::vector<double> values(s.samples.values.size());
    for (std::size_t f = 0; f < s.samples.frames(); ++f)
      for (std::size_t ch = 0; ch < clip.size(); ++ch)
        values[f * clip.size() + ch] = clip.infos[ch].InGap(s.samples.times_s[f])
                                           ? NAN
                                           : clip.channels[ch].Evaluate(s.samples.times_s[f]);
    const C3dFile back = ParseC3d(
        FormatC3d(c.labels, "mm", c.rate_hz, c.first_frame, c.frames, values.data()), "b.c3d");
    ASSERT_EQ(back.xyz.size(), c.xyz.size());
    for (std::size_t i = 0; i < c.xyz.size(); ++i) {
      ASSERT_EQ(std::isnan(back.xyz[i]), std::isnan(c.xyz[i])) << i;
      if (!std::isnan(c.xyz[i])) {
        ASSERT_NEAR(back.xyz[i], c.xyz[i], 1 + 1e-3) << i;
      }
    }
    // The same points from the other two processor types (rewritten here, by hand).
    if (!k.floats) {
      Motion m;
      m.labels = c.labels;
      m.frames = c.frames;
      m.rate = c.rate_hz;
      m.units = c.units;
      m.first_frame = c.first_frame;
      m.xyz = c.xyz;
      for (std::size_t i = 0; i < c.xyz.size(); i += 3) m.missing.push_back(std::isnan(c.xyz[i]));
      for (const C3dProcessor p : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kSgi}) {
        Layout l;
        l.processor = p;
        l.floats = false;
        l.scale = c.scale;
        ExpectMotion(m, ParseC3d(Build(m, l), "p.c3d"));
      }
    }
  }
}

}  // namespace
}  // namespace keyfit
