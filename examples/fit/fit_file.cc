// fit_file IN OUT [WORLD]: fits IN (BVH, CSV, ASF/AMC, C3D, glTF) to OUT (a keyframe file or a
// glTF) as `keyfit fit IN -o OUT --world-tolerance WORLD` does, through the library's conversion
// layer, and prints what the file as written measures.
#include <keyfit/convert/fit.h>

#include <iostream>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: fit_file IN OUT [WORLD_TOLERANCE]\n";
    return 2;
  }
  keyfit::FitRequest request;
  request.inputs = {argv[1]};
  request.output = argv[2];
  if (argc > 3) request.tolerance.world = argv[3];
  try {
    keyfit::CheckFitRequest(request);
  } catch (const keyfit::UsageError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  const keyfit::FitOutcome outcome = keyfit::Fit(request, 0);
  if (outcome.status != keyfit::Status::kOk) {
    std::cerr << outcome.message << "\n";
    return static_cast<int>(outcome.status);
  }
  for (const keyfit::FileReport& f : outcome.files)
    std::cout << keyfit::ReportName(f) << ": " << f.report.TotalKeys() << " keys, "
              << (f.report.within() ? "within tolerance" : "OUTSIDE") << "\n";
  return 0;
}
