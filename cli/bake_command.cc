// keyfit bake: the options parsed into a BakeRequest (convert/bake.h), the outcome printed.
#include <ostream>

#include "cli/commands.h"
#include "convert/bake.h"

namespace keyfit::cli {

CLI::App* RegisterBake(CLI::App& app, BakeArgs* args) {
  CLI::App* cmd = app.add_subcommand(
      "bake",
      "Evaluate a keyframe file into samples: BVH (with the source's skeleton), CSV or C3D");
  cmd->add_option("KEYS", args->request.input,
                  "The keyframe file (.json), or a glTF (.glb, .gltf); or a BVH, to write it as a "
                  "dense glTF")
      ->required();
  cmd->add_option("-o,--output", args->request.output,
                  "OUT.bvh, OUT.csv, OUT.amc, OUT.c3d (points LABEL.x/.y/.z, float), or OUT.fbx, "
                  "OUT.glb / OUT.gltf (a linear key on every frame)")
      ->required();
  auto* ft = cmd->add_option("--frame-time", args->request.frame_time_s,
                             "Seconds between frames (default: the source's)")
                 ->check(kGreaterThanZero);
  cmd->add_option("--fps", args->request.fps, "Frames per second (default: the source's)")
      ->check(kGreaterThanZero)
      ->excludes(ft);
  cmd->add_option("--start", args->request.start_s,
                  "Time of the first frame, s (default: the source's)");
  cmd->add_option("--end", args->request.end_s,
                  "Time of the last frame, s (default: the source's last sample)");
  cmd->add_option("--animation", args->request.animation,
                  "A glTF input: the animation to bake (default: the first)")
      ->type_name("NAME");
  cmd->add_option("--units", args->request.units,
                  "glTF output: the source's length unit (m, cm, mm, in), where it is not known")
      ->check(CLI::IsMember({"m", "cm", "mm", "in"}).description(""))
      ->type_name("m|cm|mm|in");
  cmd->add_option("--scale", args->request.scale,
                  "glTF output: metres per source unit (instead of --units)")
      ->check(kGreaterThanZero)
      ->type_name("M");
  AddQuietFlag(cmd, &args->quiet);
  return cmd;
}

int RunBake(const BakeArgs& args, std::ostream& out, std::ostream& err) {
  const BakeOutcome o = Bake(args.request);
  if (!args.quiet) out << o.text;
  if (!o.message.empty()) err << o.message << "\n";
  return static_cast<int>(o.status);
}

}  // namespace keyfit::cli
