#include "convert/batch.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "convert/html_report.h"
#include "convert/options.h"
#include "fit/tolerance.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/formats.h"
#include "io/text.h"
#include "keyfit/version.h"

namespace keyfit {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A clip found under an input root.
struct Found {
  std::string path;      // as it can be opened
  std::string root;      // the input it was found under, as given
  std::string relative;  // to OUT_DIR's mirror, '/'-separated
  std::string asf;       // an AMC's skeleton ("" none, or not found: then `asf_error`)
  std::string asf_error;
};

bool IsMotion(const fs::path& p) {
  const std::string s = p.string();
  for (const char* e : {".bvh", ".csv", ".c3d", ".amc", ".fbx", ".glb", ".gltf"})
    if (HasExtension(s, e)) return true;
  return false;
}

std::string Generic(const fs::path& p) { return p.generic_string(); }

// Every motion file under `dir`, recursively, following directory links; refuses a link back to
// a directory being walked (a loop) and a directory that cannot be read.
void Walk(const fs::path& dir, const fs::path& relative, std::vector<fs::path>* ancestors,
          std::vector<std::pair<fs::path, fs::path>>* out) {
  std::error_code ec;
  const fs::path canonical = fs::canonical(dir, ec);
  if (ec) throw UsageError(dir.string() + ": cannot read the directory: " + ec.message());
  if (std::find(ancestors->begin(), ancestors->end(), canonical) != ancestors->end())
    throw UsageError(dir.string() + ": a symbolic link loop (it leads back to " +
                     canonical.string() + ")");
  ancestors->push_back(canonical);
  fs::directory_iterator it(dir, ec);
  if (ec) throw UsageError(dir.string() + ": cannot read the directory: " + ec.message());
  std::vector<fs::directory_entry> entries;
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) throw UsageError(dir.string() + ": cannot read the directory: " + ec.message());
    entries.push_back(*it);
  }
  std::sort(entries.begin(), entries.end(),
            [](const auto& a, const auto& b) { return a.path().filename() < b.path().filename(); });
  for (const fs::directory_entry& e : entries) {
    const fs::path name = e.path().filename();
    if (e.is_directory(ec)) {
      Walk(e.path(), relative / name, ancestors, out);
    } else if (e.is_regular_file(ec) && IsMotion(e.path())) {
      out->emplace_back(e.path(), relative / name);
    }
  }
  ancestors->pop_back();
}

// The ASF of an AMC: the only one in its directory, or the one whose name is the AMC's before
// its first '_' (CMU's 01.asf for 01_01.amc).
void FindAsf(Found* f) {
  const fs::path dir = fs::path(f->path).parent_path();
  std::vector<fs::path> asfs;
  std::error_code ec;
  for (fs::directory_iterator it(dir.empty() ? fs::path(".") : dir, ec), end; !ec && it != end;
       it.increment(ec))
    if (HasExtension(it->path().string(), ".asf")) asfs.push_back(it->path());
  std::sort(asfs.begin(), asfs.end());
  if (asfs.size() == 1) {
    f->asf = asfs[0].string();
    return;
  }
  const std::string stem = fs::path(f->path).stem().string();
  const std::string subject = stem.substr(0, stem.find('_'));
  for (const fs::path& a : asfs)
    if (a.stem().string() == subject) {
      f->asf = a.string();
      return;
    }
  f->asf_error = asfs.empty()
                     ? "an AMC needs its ASF skeleton beside it, and there is none"
                     : "an AMC needs its ASF skeleton beside it: " + std::to_string(asfs.size()) +
                           " ASFs there, none named " + subject + ".asf";
}

std::string OutputName(const std::string& relative, BatchFormat format) {
  fs::path p(relative);
  std::string stem = p.stem().string();
  // A glTF's animations are refitted into glTF, never a keyframe file: with --format keys, .glb.
  if (format == BatchFormat::kKeys && IsGltfPath(relative)) format = BatchFormat::kGlb;
  const std::string ext = format == BatchFormat::kKeys  ? ".keys.json"
                          : format == BatchFormat::kGlb ? ".glb"
                                                        : ".gltf";
  return Generic(p.parent_path() / (stem + ext));
}

std::vector<Found> FindClips(const BatchRequest& r) {
  if (r.inputs.empty()) throw UsageError("no inputs: give files or directories");
  std::vector<Found> found;
  const bool several = r.inputs.size() > 1;
  for (const std::string& in : r.inputs) {
    std::error_code ec;
    const fs::file_status st = fs::status(in, ec);
    if (ec || !fs::exists(st)) throw UsageError(in + ": no such file or directory");
    std::vector<std::pair<fs::path, fs::path>> files;
    if (fs::is_directory(st)) {
      std::vector<fs::path> ancestors;
      fs::path base = several ? fs::path(in).lexically_normal().filename() : fs::path();
      if (several && (base.empty() || base == "." || base == ".."))
        base = fs::absolute(in).lexically_normal().filename();
      Walk(in, base, &ancestors, &files);
    } else {
      files.emplace_back(in, fs::path(in).filename());
    }
    for (const auto& [path, relative] : files) {
      Found f;
      f.path = path.string();
      f.root = in;
      f.relative = Generic(relative);
      bool keep = r.include.empty();
      for (const std::string& g : r.include) keep = keep || GlobMatch(g, f.relative);
      for (const std::string& g : r.exclude) keep = keep && !GlobMatch(g, f.relative);
      if (!keep) continue;
      if (HasExtension(f.path, ".amc")) FindAsf(&f);
      found.push_back(std::move(f));
    }
  }
  std::map<std::string, std::string> outputs;
  for (const Found& f : found) {
    const std::string out = OutputName(f.relative, r.format);
    const auto [it, fresh] = outputs.emplace(out, f.path);
    if (!fresh)
      throw UsageError(f.path + " and " + it->second + " would both be written to " + out +
                       " (exclude one, or give their directories apart)");
  }
  if (found.empty()) throw UsageError("no motion files (BVH, CSV, C3D, AMC, glTF) in the inputs");
  return found;
}

// The bytes of a file ("" and false when it cannot be read).
bool Slurp(const std::string& path, std::string* bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  *bytes = s.str();
  return true;
}

// What identifies an input: its bytes and those it depends on (an AMC's ASF, a .gltf's
// external buffers).
std::string InputBytes(const Found& f, std::uint64_t* size) {
  std::string all, bytes;
  if (Slurp(f.path, &bytes)) all += bytes;
  *size = bytes.size();
  if (!f.asf.empty() && Slurp(f.asf, &bytes)) all += bytes;
  if (HasExtension(f.path, ".gltf")) {
    const json doc = json::parse(all, nullptr, false);
    if (doc.is_object() && doc.contains("buffers") && doc["buffers"].is_array())
      for (const json& b : doc["buffers"])
        if (b.is_object() && b.contains("uri") && b["uri"].is_string()) {
          const std::string uri = b["uri"].get<std::string>();
          if (uri.rfind("data:", 0) != 0 &&
              Slurp((fs::path(f.path).parent_path() / uri).string(), &bytes))
            all += bytes;
        }
  }
  return all;
}

std::string OutputBytes(const std::string& path, std::uint64_t* size) {
  std::string all;
  if (!Slurp(path, &all)) return "";
  *size = all.size();
  if (HasExtension(path, ".gltf")) {
    std::string bin;
    const std::string b =
        (fs::path(path).parent_path() / (fs::path(path).stem().string() + ".bin")).string();
    if (Slurp(b, &bin)) {
      all += bin;
      *size += bin.size();
    }
  }
  return all;
}

json ToJson(const ClipRecord& c) {
  json j = {{"input", c.input},   {"root", c.root},         {"size", c.size},
            {"sha256", c.sha256}, {"settings", c.settings}, {"version", c.version},
            {"status", c.status}};
  if (!c.message.empty()) j["message"] = c.message;
  if (!c.output.empty()) {
    j["output"] = c.output;
    j["output_sha256"] = c.output_sha256;
  }
  j["bytes_in"] = c.bytes_in;
  j["bytes_out"] = c.bytes_out;
  j["frames"] = c.frames;
  j["channels"] = c.channels;
  j["keys"] = c.keys;
  if (!c.worst_channel.empty()) {
    j["worst_channel"] = c.worst_channel;
    j["worst_ratio"] = c.worst_ratio;
  }
  if (c.max_joint_angle_deg >= 0) {
    j["max_joint_angle_deg"] = c.max_joint_angle_deg;
    if (c.joint_angle_bound_deg > 0) j["joint_angle_bound_deg"] = c.joint_angle_bound_deg;
  }
  if (c.max_world_distance >= 0) {
    j["max_world_distance"] = c.max_world_distance;
    if (c.world_bound > 0) j["world_bound"] = c.world_bound;
    if (c.max_world_distance_mm >= 0) j["max_world_distance_mm"] = c.max_world_distance_mm;
  }
  j["seconds"] = c.seconds;
  return j;
}

ClipRecord FromJson(const json& j) {
  ClipRecord c;
  c.input = j.at("input").get<std::string>();
  c.root = j.value("root", "");
  c.size = j.value("size", std::uint64_t{0});
  c.sha256 = j.value("sha256", "");
  c.settings = j.value("settings", "");
  c.version = j.value("version", "");
  c.status = j.at("status").get<std::string>();
  c.message = j.value("message", "");
  c.output = j.value("output", "");
  c.output_sha256 = j.value("output_sha256", "");
  c.bytes_in = j.value("bytes_in", std::uint64_t{0});
  c.bytes_out = j.value("bytes_out", std::uint64_t{0});
  c.frames = j.value("frames", std::size_t{0});
  c.channels = j.value("channels", std::size_t{0});
  c.keys = j.value("keys", std::size_t{0});
  c.worst_channel = j.value("worst_channel", "");
  c.worst_ratio = j.value("worst_ratio", 0.0);
  c.max_joint_angle_deg = j.value("max_joint_angle_deg", -1.0);
  c.joint_angle_bound_deg = j.value("joint_angle_bound_deg", 0.0);
  c.max_world_distance = j.value("max_world_distance", -1.0);
  c.world_bound = j.value("world_bound", 0.0);
  c.max_world_distance_mm = j.value("max_world_distance_mm", -1.0);
  c.seconds = j.value("seconds", 0.0);
  return c;
}

// The figures of a fit's reports (a glTF refit has one per animation: summed, worst of).
void Describe(const FitOutcome& o, ClipRecord* c) {
  for (const FileReport& f : o.files) {
    const FitReport& r = f.report;
    c->frames = std::max(c->frames, r.frames);
    c->channels += r.channels.size();
    c->keys += r.TotalKeys();
    for (const std::size_t w : r.WorstFirst()) {
      const ChannelReport& ch = r.channels[w];
      const double ratio = ch.tolerance > 0 ? ch.max_error / ch.tolerance : 0;
      if (std::isfinite(ratio) && ratio >= c->worst_ratio) {
        c->worst_ratio = ratio;
        c->worst_channel = ch.name;
      }
      break;
    }
    if (const std::size_t j = r.WorstAngleJoint(); j < r.joints.size()) {
      c->max_joint_angle_deg = std::max(c->max_joint_angle_deg, r.joints[j].max_angle_deg);
      c->joint_angle_bound_deg = f.joint_angle_bound_deg;
    }
    if (const std::size_t j = r.WorstDistanceJoint(); j < r.joints.size()) {
      c->max_world_distance = std::max(c->max_world_distance, r.joints[j].max_distance);
      c->world_bound = f.world_bound;
      if (f.mm_per_unit > 0)
        c->max_world_distance_mm =
            std::max(c->max_world_distance_mm, r.joints[j].max_distance * f.mm_per_unit);
    }
  }
}

// Appends whole lines to a manifest, each flushed and synced before the next clip is counted.
class Appender {
 public:
  explicit Appender(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0666);
    if (fd_ < 0) throw IoError(path + ": cannot open the manifest: " + std::strerror(errno));
  }
  ~Appender() {
    if (fd_ >= 0) ::close(fd_);
  }
  Appender(const Appender&) = delete;
  Appender& operator=(const Appender&) = delete;
  void Append(const ClipRecord& c) {
    const std::string line = ToJson(c).dump() + "\n";
    std::lock_guard<std::mutex> lock(mutex_);
    // One write of the whole line (O_APPEND): a kill leaves it whole or cut short, never mixed.
    if (::write(fd_, line.data(), line.size()) != static_cast<ssize_t>(line.size()) ||
        ::fsync(fd_) != 0)
      throw IoError(path_ + ": cannot append to the manifest: " + std::strerror(errno));
  }

 private:
  std::string path_;
  int fd_ = -1;
  std::mutex mutex_;
};

std::string ManifestName(const BatchRequest& r) {
  return r.shards > 1 ? fmt::format("manifest.{}.jsonl", r.shard) : "manifest.jsonl";
}

// The request's settings for one clip, as text: every fit option, the format, the per-path
// options that apply. Its SHA-256 is the settings hash.
std::string Settings(const BatchRequest& r, const FitRequest& fit) {
  json j = json::parse(DescribeFitOptions(fit));
  j["format"] = r.format == BatchFormat::kKeys  ? "keys"
                : r.format == BatchFormat::kGlb ? "glb"
                                                : "gltf";
  j["html"] = r.html;
  return j.dump();
}

// The fit request of one clip: the batch's, then the per-path options whose glob matches.
FitRequest ClipRequest(const BatchRequest& r, const Found& f) {
  FitRequest fit = r.fit;
  for (const auto& [glob, option] : r.per_path) {
    if (!GlobMatch(glob, f.relative)) continue;
    const std::size_t eq = option.find('=');
    SetFitOption(&fit, option.substr(0, eq), eq == std::string::npos ? "" : option.substr(eq + 1));
  }
  return fit;
}

// Removes what a killed run may have left of an output: the temporaries of its atomic writes.
void RemoveTemporaries(const std::string& output) {
  const fs::path dir = fs::path(output).parent_path();
  const std::string stem = fs::path(output).filename().string();
  std::vector<std::string> prefixes{stem + ".tmp."};
  if (HasExtension(output, ".gltf"))
    prefixes.push_back(fs::path(output).stem().string() + ".bin.tmp.");
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    for (const std::string& p : prefixes)
      if (name.rfind(p, 0) == 0) fs::remove(it->path(), ec);
  }
}

ClipRecord RunClip(const BatchRequest& r, const Found& f, const std::string& settings,
                   std::size_t fit_threads) {
  const auto start = std::chrono::steady_clock::now();
  ClipRecord c;
  c.input = f.relative;
  c.root = f.root;
  c.settings = settings;
  c.version = KEYFIT_VERSION;
  c.sha256 = Sha256Hex(InputBytes(f, &c.size));
  c.bytes_in = c.size;
  const std::string out_rel = OutputName(f.relative, r.format);
  const fs::path out = fs::path(r.output) / out_rel;
  auto finish = [&](const std::string& status, const std::string& message) {
    c.status = status;
    c.message = message;
    c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return c;
  };
  if (!f.asf_error.empty()) return finish("failed", f.path + ": " + f.asf_error);
  try {
    FitRequest fit = ClipRequest(r, f);
    fit.inputs =
        f.asf.empty() ? std::vector<std::string>{f.path} : std::vector<std::string>{f.asf, f.path};
    fit.output = out.string();
    fit.every_take = false;  // one output a clip: an FBX of several takes gives its active one
    // --take picks the take of each FBX clip; a clip of any other format has none to pick.
    if (FormatOf(f.path) != FileFormat::kFbx) fit.tolerance.take.clear();
    fit.threads = static_cast<int>(fit_threads);
    fit.progress = nullptr;
    fit.html.clear();
    if (r.html && HasExtension(out_rel, ".keys.json"))
      fit.html =
          (fs::path(r.output) / "reports" / (out_rel.substr(0, out_rel.size() - 10) + ".html"))
              .string();
    std::error_code ec;
    fs::create_directories(out.parent_path(), ec);
    if (!fit.html.empty()) fs::create_directories(fs::path(fit.html).parent_path(), ec);
    RemoveTemporaries(out.string());
    CheckFitRequest(fit);
    const FitOutcome o = Fit(fit, 0);
    Describe(o, &c);
    if (o.status == Status::kOk) {
      c.output = out_rel;
      c.output_sha256 = Sha256Hex(OutputBytes(out.string(), &c.bytes_out));
      return finish("ok", "");
    }
    if (o.status == Status::kOutsideTolerance) return finish("outside", o.message);
    return finish("failed", o.message);
  } catch (const UsageError& e) {
    return finish("failed", f.path + ": " + e.what());
  } catch (const std::exception& e) {  // never stop the batch for one clip
    return finish("failed", f.path + ": internal error: " + e.what());
  }
}

// Whether `done` (from an earlier run) stands for the clip now: same input, settings and
// version, and its output still the one it wrote.
bool StillDone(const BatchRequest& r, const ClipRecord& done, const std::string& sha,
               const std::string& settings) {
  if (done.sha256 != sha || done.settings != settings || done.version != KEYFIT_VERSION)
    return false;
  if (done.status == "outside") return true;
  if (done.status != "ok") return false;
  std::uint64_t size = 0;
  return !done.output.empty() && Sha256Hex(OutputBytes((fs::path(r.output) / done.output).string(),
                                                       &size)) == done.output_sha256;
}

void WriteSummaries(const std::string& dir, const std::string& suffix,
                    const std::vector<ClipRecord>& records, const std::set<std::string>& skipped);

}  // namespace

std::size_t ShardOf(const std::string& relative, std::size_t shards) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : relative) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return static_cast<std::size_t>(h % std::max<std::size_t>(shards, 1));
}

void ParseShard(const std::string& text, std::size_t* shard, std::size_t* shards) {
  const std::size_t slash = text.find('/');
  auto whole = [&](const std::string& s, std::size_t* v) {
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 9)
      return false;
    *v = std::stoul(s);
    return true;
  };
  std::size_t i = 0, n = 0;
  if (slash == std::string::npos || !whole(text.substr(0, slash), &i) ||
      !whole(text.substr(slash + 1), &n))
    throw UsageError("--shard " + text + ": give I/N, the part I of N (0 <= I < N)");
  if (n == 0) throw UsageError("--shard " + text + ": N, the number of parts, must be at least 1");
  if (i >= n)
    throw UsageError("--shard " + text + ": part " + std::to_string(i) + " of " +
                     std::to_string(n) + " does not exist (parts are 0 to " +
                     std::to_string(n - 1) + ")");
  *shard = i;
  *shards = n;
}

std::string Sha256Hex(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < length; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

std::vector<ClipRecord> ReadManifest(const std::string& path, std::string* note) {
  std::string text;
  if (!Slurp(path, &text)) return {};
  std::vector<ClipRecord> out;
  std::size_t line = 0;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = text.find('\n', at);
    ++line;
    if (end == std::string::npos) {  // a last line cut short: a run killed while writing it
      if (note)
        *note = fmt::format("{}: line {} was cut short (a run stopped while writing it): left out",
                            path, line);
      break;
    }
    const std::string_view l(text.data() + at, end - at);
    at = end + 1;
    if (l.empty()) continue;
    const json j = json::parse(l, nullptr, false);
    try {
      if (j.is_discarded()) throw std::runtime_error("not JSON");
      out.push_back(FromJson(j));
    } catch (const std::exception& e) {
      throw ParseError(fmt::format("{}:{}", path, line), 0, 0,
                       fmt::format("not a manifest record ({}): remove the line, or --refresh "
                                   "to start again",
                                   e.what()));
    }
  }
  return out;
}

BatchOutcome RunBatch(const BatchRequest& r) {
  BatchOutcome outcome;
  if (r.shards == 0 || r.shard >= r.shards) throw UsageError("the shard is out of range");
  if (r.output.empty()) throw UsageError("give the output directory (-o OUT_DIR)");
  std::error_code ec;
  if (fs::exists(r.output, ec) && !fs::is_directory(r.output, ec))
    throw UsageError("-o " + r.output + ": not a directory");
  std::vector<Found> all = FindClips(r);
  CheckToleranceArgs(r.fit.tolerance);
  for (const auto& [glob, option] : r.per_path) {  // every per-path option must be one
    FitRequest probe = r.fit;
    const std::size_t eq = option.find('=');
    if (eq == std::string::npos)
      throw UsageError("--set " + glob + ":" + option + ": give GLOB:OPTION=VALUE");
    SetFitOption(&probe, option.substr(0, eq), option.substr(eq + 1));
  }
  fs::create_directories(r.output, ec);
  if (ec) throw UsageError("-o " + r.output + ": cannot create the directory: " + ec.message());

  // The shard's clips, and the list of every clip (for Merge to say which no shard did).
  std::vector<Found> mine;
  json list = json::array();
  for (const Found& f : all) {
    list.push_back(f.relative);
    if (ShardOf(f.relative, r.shards) == r.shard) mine.push_back(f);
  }
  if (r.shards > 1)
    WriteFileAtomically(
        (fs::path(r.output) / fmt::format("shard.{}.json", r.shard)).string(),
        json{
            {"shard", r.shard}, {"shards", r.shards}, {"version", KEYFIT_VERSION}, {"inputs", list}}
            .dump(1));

  // What was done before: the last record of each clip, the manifest rewritten whole when a line
  // was cut short or a clip has several.
  const std::string manifest = (fs::path(r.output) / ManifestName(r)).string();
  std::string cut;
  std::vector<ClipRecord> before = ReadManifest(manifest, &cut);
  std::map<std::string, ClipRecord> last;
  for (const ClipRecord& c : before) last[c.input] = c;
  if (!cut.empty()) outcome.notes.push_back(cut);
  if (r.redo == BatchRedo::kRefresh) last.clear();
  if (!cut.empty() || last.size() != before.size() || r.redo == BatchRedo::kRefresh) {
    std::string text;  // (re)written: the records kept, one a clip, in their first order
    if (r.redo != BatchRedo::kRefresh) {
      std::set<std::string> written;
      for (const ClipRecord& c : before)
        if (written.insert(c.input).second) text += ToJson(last.at(c.input)).dump() + "\n";
    }
    WriteFileAtomically(manifest, text);
  }

  // The clips to fit now.
  std::vector<std::size_t> todo;
  std::vector<std::string> settings(mine.size()), shas(mine.size());
  std::set<std::string> skipped;
  std::size_t other_settings = 0;
  for (std::size_t i = 0; i < mine.size(); ++i) {
    settings[i] = Sha256Hex(Settings(r, ClipRequest(r, mine[i]))).substr(0, 16);
    const auto it = last.find(mine[i].relative);
    if (it == last.end()) {
      if (r.redo != BatchRedo::kRetryFailed) todo.push_back(i);
      continue;
    }
    const ClipRecord& done = it->second;
    if (r.redo == BatchRedo::kRetryFailed) {
      if (done.status == "failed")
        todo.push_back(i);
      else
        skipped.insert(done.input);
      continue;
    }
    std::uint64_t size = 0;
    shas[i] = Sha256Hex(InputBytes(mine[i], &size));
    if (StillDone(r, done, shas[i], settings[i])) {
      skipped.insert(done.input);
      continue;
    }
    if (done.settings != settings[i] || done.version != KEYFIT_VERSION) ++other_settings;
    todo.push_back(i);
  }
  if (other_settings > 0)
    outcome.notes.push_back(fmt::format(
        "{} clips were done before with other settings or another keyfit version: fitted again",
        other_settings));
  outcome.skipped = skipped.size();

  // Fit them, `jobs` at once; each record appended as its clip ends.
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t jobs = std::min(std::max<std::size_t>(todo.size(), 1), r.jobs ? r.jobs : cores);
  const std::size_t fit_threads = jobs > 1 ? 1 : 0;
  Appender append(manifest);
  std::vector<ClipRecord> records(todo.size());
  std::atomic<std::size_t> next{0}, done{0}, failed{0};
  std::mutex progress_mutex;
  const auto start = std::chrono::steady_clock::now();
  std::exception_ptr stop;
  auto work = [&] {
    for (std::size_t k = next++; k < todo.size(); k = next++) {
      records[k] = RunClip(r, mine[todo[k]], settings[todo[k]], fit_threads);
      try {
        append.Append(records[k]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        if (!stop) stop = std::current_exception();
        next = todo.size();
        return;
      }
      const std::size_t d = ++done;
      if (records[k].status == "failed") ++failed;
      if (r.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        r.progress(
            d, failed, todo.size(),
            d > 0 ? elapsed / static_cast<double>(d) * static_cast<double>(todo.size() - d) : -1);
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t j = 1; j < jobs; ++j) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (stop) std::rethrow_exception(stop);

  for (const ClipRecord& c : records) {
    (c.status == "ok" ? outcome.ok : c.status == "outside" ? outcome.outside : outcome.failed) += 1;
    outcome.clips.push_back(c);
  }
  // The manifest as it now stands, one line a clip (a clip fitted again has its new line only),
  // and its summaries.
  std::string ignored;
  const std::vector<ClipRecord> now = ReadManifest(manifest, &ignored);
  std::map<std::string, ClipRecord> latest;
  std::vector<std::string> order;
  for (const ClipRecord& c : now) {
    if (!latest.count(c.input)) order.push_back(c.input);
    latest[c.input] = c;
  }
  std::vector<ClipRecord> current;
  for (const std::string& k : order) current.push_back(latest[k]);
  if (current.size() != now.size()) {
    std::string text;
    for (const ClipRecord& c : current) text += ToJson(c).dump() + "\n";
    WriteFileAtomically(manifest, text);
  }
  WriteSummaries(r.output, r.shards > 1 ? fmt::format(".{}", r.shard) : "", current, skipped);
  outcome.status = outcome.failed > 0    ? Status::kBadInput
                   : outcome.outside > 0 ? Status::kOutsideTolerance
                                         : Status::kOk;
  outcome.message =
      fmt::format("{} fitted, {} outside tolerance, {} failed, {} skipped (done before)",
                  outcome.ok, outcome.outside, outcome.failed, outcome.skipped);
  return outcome;
}

BatchOutcome MergeBatch(const std::string& dir) {
  BatchOutcome outcome;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw UsageError(dir + ": not a directory");
  std::vector<fs::path> manifests, shard_files;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("manifest.", 0) == 0 && name != "manifest.jsonl" && HasExtension(name, ".jsonl"))
      manifests.push_back(it->path());
    if (name.rfind("shard.", 0) == 0 && HasExtension(name, ".json"))
      shard_files.push_back(it->path());
  }
  std::sort(manifests.begin(), manifests.end());
  if (manifests.empty()) throw UsageError(dir + ": no shard manifests (manifest.I.jsonl) to merge");
  std::set<std::string> inputs;
  std::size_t shards = 0;
  for (const fs::path& p : shard_files) {
    std::string text;
    Slurp(p.string(), &text);
    const json j = json::parse(text, nullptr, false);
    if (!j.is_object() || !j.contains("inputs") || !j["inputs"].is_array())
      throw ParseError(p.string(), 0, 0, "not a shard's list of inputs");
    shards = std::max<std::size_t>(shards, j.value("shards", std::size_t{0}));
    for (const json& in : j["inputs"]) inputs.insert(in.get<std::string>());
  }
  std::map<std::string, ClipRecord> latest;
  for (const fs::path& m : manifests) {
    std::string cut;
    for (const ClipRecord& c : ReadManifest(m.string(), &cut)) latest[c.input] = c;
    if (!cut.empty()) outcome.notes.push_back(cut);
  }
  std::string text;
  std::vector<ClipRecord> merged;
  for (const auto& [input, c] : latest) {
    text += ToJson(c).dump() + "\n";
    merged.push_back(c);
    (c.status == "ok" ? outcome.ok : c.status == "outside" ? outcome.outside : outcome.failed) += 1;
  }
  WriteFileAtomically((fs::path(dir) / "manifest.jsonl").string(), text);
  WriteSummaries(dir, "", merged, {});
  std::vector<std::string> missing;
  for (const std::string& in : inputs)
    if (!latest.count(in)) missing.push_back(in);
  if (shard_files.size() < shards)
    outcome.notes.push_back(
        fmt::format("{} of {} shards wrote their list of inputs: the inputs of "
                    "the others may be missing below too",
                    shard_files.size(), shards));
  for (const std::string& in : missing) outcome.notes.push_back("not done by any shard: " + in);
  outcome.clips = merged;
  outcome.status = !missing.empty() || outcome.failed > 0 ? Status::kBadInput
                   : outcome.outside > 0                  ? Status::kOutsideTolerance
                                                          : Status::kOk;
  outcome.message = fmt::format(
      "{} manifests merged: {} clips ({} ok, {} outside tolerance, {} "
      "failed), {} not done by any shard",
      manifests.size(), merged.size(), outcome.ok, outcome.outside, outcome.failed, missing.size());
  return outcome;
}

namespace {

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// An SVG histogram of `values` in `bins` bins from 0 to `top`, those above in the last.
std::string Histogram(const std::vector<double>& values, double top, const std::string& label) {
  constexpr int kBins = 20, kWidth = 400, kHeight = 120;
  std::vector<std::size_t> count(kBins, 0);
  for (double v : values)
    ++count[static_cast<std::size_t>(std::clamp(static_cast<int>(v / top * kBins), 0, kBins - 1))];
  const std::size_t most = std::max<std::size_t>(1, *std::max_element(count.begin(), count.end()));
  std::string svg = fmt::format("<svg width=\"{}\" height=\"{}\" role=\"img\" aria-label=\"{}\">",
                                kWidth, kHeight + 20, HtmlEscape(label));
  for (int b = 0; b < kBins; ++b) {
    const double h = static_cast<double>(count[static_cast<std::size_t>(b)]) /
                     static_cast<double>(most) * kHeight;
    svg += fmt::format(
        "<rect x=\"{}\" y=\"{:.1f}\" width=\"{}\" height=\"{:.1f}\" fill=\"#4a7\"><title>{:.3g} to "
        "{:.3g}: {}</title></rect>",
        b * kWidth / kBins + 1, kHeight - h, kWidth / kBins - 2, h, top * b / kBins,
        top * (b + 1) / kBins, count[static_cast<std::size_t>(b)]);
  }
  svg += fmt::format("<text x=\"0\" y=\"{}\" font-size=\"11\">0</text>", kHeight + 14);
  svg += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"end\">{:.3g}</text>",
                     kWidth, kHeight + 14, top);
  return svg + "</svg>";
}

void WriteSummaries(const std::string& dir, const std::string& suffix,
                    const std::vector<ClipRecord>& records, const std::set<std::string>& skipped) {
  std::string csv =
      "input,status,this_run,frames,channels,keys,bytes_in,bytes_out,worst_channel,worst_ratio,"
      "max_joint_angle_deg,max_world_distance,max_world_distance_mm,seconds,output,message\n";
  std::uint64_t in = 0, out = 0;
  std::size_t keys = 0, samples = 0, ok = 0, outside = 0, failed = 0;
  std::vector<double> ratios, world;
  for (const ClipRecord& c : records) {
    csv +=
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", CsvField(c.input),
                    c.status, skipped.count(c.input) ? "skipped" : "fitted", c.frames, c.channels,
                    c.keys, c.bytes_in, c.bytes_out, CsvField(c.worst_channel), c.worst_ratio,
                    c.max_joint_angle_deg >= 0 ? fmt::format("{}", c.max_joint_angle_deg) : "",
                    c.max_world_distance >= 0 ? fmt::format("{}", c.max_world_distance) : "",
                    c.max_world_distance_mm >= 0 ? fmt::format("{}", c.max_world_distance_mm) : "",
                    c.seconds, CsvField(c.output), CsvField(c.message));
    (c.status == "ok" ? ok : c.status == "outside" ? outside : failed) += 1;
    if (c.status != "ok") continue;
    in += c.bytes_in;
    out += c.bytes_out;
    keys += c.keys;
    samples += c.frames * c.channels;
    ratios.push_back(c.worst_ratio);
    if (c.world_bound > 0) world.push_back(c.max_world_distance / c.world_bound);
  }
  WriteFileAtomically((fs::path(dir) / ("summary" + suffix + ".csv")).string(), csv);

  std::vector<const ClipRecord*> worst;
  for (const ClipRecord& c : records) worst.push_back(&c);
  std::sort(worst.begin(), worst.end(), [](const ClipRecord* a, const ClipRecord* b) {
    const bool fa = a->status != "ok", fb = b->status != "ok";
    if (fa != fb) return fa;
    return a->worst_ratio > b->worst_ratio;
  });
  if (worst.size() > 20) worst.resize(20);
  std::string html = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>keyfit batch: "
      "{}</title>\n<style>body{{font:13px system-ui,sans-serif;margin:16px}} td,th{{padding:1px "
      "8px;text-align:left}} .bad{{color:#b00}}</style>\n</head>\n<body>\n<h1>keyfit batch: "
      "{}</h1>\n",
      HtmlEscape(dir), HtmlEscape(dir));
  html += fmt::format(
      "<table>\n<tr><td>clips</td><td>{} ({} ok, {} outside tolerance, {} failed)</td></tr>\n"
      "<tr><td>bytes</td><td>{} in, {} out: {:.1f}:1</td></tr>\n<tr><td>keys</td><td>{} for {} "
      "samples ({:.2f}%)</td></tr>\n</table>\n",
      records.size(), ok, outside, failed, in, out,
      out > 0 ? static_cast<double>(in) / static_cast<double>(out) : 0.0, keys, samples,
      samples > 0 ? 100.0 * static_cast<double>(keys) / static_cast<double>(samples) : 0.0);
  html += "<h2>Worst channel error against its tolerance, per clip</h2>\n" +
          Histogram(ratios, 1.0, "worst channel error over tolerance") + "\n";
  if (!world.empty())
    html += "<h2>Worst world distance against the bound, per clip</h2>\n" +
            Histogram(world, 1.0, "worst world distance over bound") + "\n";
  html +=
      "<h2>The 20 worst clips</h2>\n<table>\n<tr><th>clip</th><th>status</th><th>worst "
      "channel</th><th>error / tolerance</th><th>keys</th></tr>\n";
  for (const ClipRecord* c : worst) {
    std::string name = HtmlEscape(c->input);
    if (!c->output.empty() && HasExtension(c->output, ".keys.json")) {
      const std::string page = "reports/" + c->output.substr(0, c->output.size() - 10) + ".html";
      std::error_code ec;
      if (fs::exists(fs::path(dir) / page, ec))
        name = "<a href=\"" + HtmlEscape(page) + "\">" + name + "</a>";
    }
    html += fmt::format("<tr><td>{}</td><td{}>{}</td><td>{}</td><td>{:.3f}</td><td>{}</td></tr>\n",
                        name, c->status == "ok" ? "" : " class=\"bad\"", HtmlEscape(c->status),
                        HtmlEscape(c->status == "ok" ? c->worst_channel : c->message),
                        c->worst_ratio, c->keys);
  }
  html += "</table>\n</body>\n</html>\n";
  WriteFileAtomically((fs::path(dir) / ("summary" + suffix + ".html")).string(), html);
}

}  // namespace

}  // namespace keyfit
