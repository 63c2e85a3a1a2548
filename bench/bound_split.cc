// What of the gap between keyfit's spans and the lower bound is the keys' sitting on samples:
// per clip, keyfit's spans (keyfit fit, the Euler filter off: the file's own channel values),
// the bound for any piecewise cubic (fit/lower_bound.h, BoundSpans::kApart, which `keyfit fit
// --bound` reports) and the bound for a continuous curve with its keys on samples
// (kSharingEnds), which keyfit's curves are between jumps.
//
// usage: keyfit_bound_split [--rot DEG] [--pos UNITS] FILE.bvh...
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fit/fitter.h"
#include "fit/lower_bound.h"
#include "fit/measure.h"
#include "io/bvh.h"

int main(int argc, char** argv) {
  using namespace keyfit;
  FitOptions options;
  options.threads = 1;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (i + 1 < argc && std::strcmp(argv[i], "--rot") == 0) {
      options.tolerance.rotation_deg = std::atof(argv[++i]);
    } else if (i + 1 < argc && std::strcmp(argv[i], "--pos") == 0) {
      options.tolerance.position = std::atof(argv[++i]);
    } else {
      files.emplace_back(argv[i]);
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: keyfit_bound_split [--rot DEG] [--pos UNITS] FILE.bvh...\n");
    return 2;
  }
  std::printf("%-40s %8s %8s %8s %7s %7s %7s\n", "clip", "spans", "apart", "on-samp", "sp/ap",
              "on/ap", "sp/on");
  std::size_t total[3] = {0, 0, 0};
  for (const std::string& path : files) {
    const SampledFile s = ReadBvh(path);
    const Clip clip = FitClip(s.samples, options);
    const FitReport report = MeasureFit(clip, s.samples, options.tolerance);
    if (!report.within()) {
      std::fprintf(stderr, "%s: the fit is not within tolerance\n", path.c_str());
      return 1;
    }
    std::size_t n[3] = {report.TotalSpans(), 0, 0};
    for (std::size_t c = 0; c < clip.size(); ++c) {
      const double tol = options.ToleranceFor(s.samples, c);
      n[1] += LowerBoundSpans(s.samples, c, tol, BoundSpans::kApart);
      n[2] += LowerBoundSpans(s.samples, c, tol, BoundSpans::kSharingEnds);
    }
    for (int k = 0; k < 3; ++k) total[k] += n[k];
    const std::string name = path.substr(path.find_last_of('/') + 1);
    std::printf("%-40.40s %8zu %8zu %8zu %7.3f %7.3f %7.3f\n", name.c_str(), n[0], n[1], n[2],
                double(n[0]) / double(n[1]), double(n[2]) / double(n[1]),
                double(n[0]) / double(n[2]));
  }
  std::printf("%-40s %8zu %8zu %8zu %7.3f %7.3f %7.3f\n", "total", total[0], total[1], total[2],
              double(total[0]) / double(total[1]), double(total[2]) / double(total[1]),
              double(total[0]) / double(total[2]));
  return 0;
}
