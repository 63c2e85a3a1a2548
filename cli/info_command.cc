// keyfit info: the options parsed into an InfoRequest (convert/info.h), the text printed.
#include <ostream>

#include "cli/commands.h"
#include "convert/info.h"

namespace keyfit::cli {

CLI::App* RegisterInfo(CLI::App& app, InfoArgs* args) {
  CLI::App* cmd = app.add_subcommand("info",
                                     "Describe a BVH, CSV, C3D, ASF/AMC, FBX, keyframe or glTF "
                                     "file: joints, channels, frames, rates, takes, keys");
  cmd->add_option("FILE", args->request.input,
                  "A .bvh, .csv, .c3d, .asf, .amc, .fbx, .json (keyframe), .glb or .gltf file")
      ->required();
  AddFrameTimeOption(cmd, &args->request.frame_time_s);
  cmd->add_option("--skeleton", args->request.skeleton, "The ASF of an AMC")->type_name("FILE.asf");
  cmd->add_option("--take", args->request.take,
                  "An FBX's take to describe (default: its only or active one)")
      ->type_name("NAME");
  AddQuietFlag(cmd, &args->quiet);
  return cmd;
}

int RunInfo(const InfoArgs& args, std::ostream& out, std::ostream& err) {
  const InfoOutcome o = Info(args.request);
  if (!args.quiet) out << o.text;
  if (o.status == Status::kUsage)
    err << "keyfit info: " << o.message << "\n";
  else if (o.status != Status::kOk)
    err << o.message << "\n";
  return static_cast<int>(o.status);
}

}  // namespace keyfit::cli
