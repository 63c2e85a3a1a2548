# Runs the built keyfit as a user would and checks exit codes and the exact text of the main
# messages. Invoked by ctest: cmake -DKEYFIT=... -DTESTDATA=... -DWORK=... -P cli_test.cmake
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(failures 0)

# check(NAME CONDITION...): counts a failure unless the condition holds.
macro(check name)
  if(${ARGN})
    message("ok   ${name}")
  else()
    message("FAIL ${name}")
    math(EXPR failures "${failures} + 1")
  endif()
endmacro()

# run(NAME EXIT CODE [STDOUT regex] [STDERR regex] ARGS ...): run keyfit in testdata/.
function(run name expected_code)
  cmake_parse_arguments(R "" "STDOUT;STDERR;STDERR_EXACT" "ARGS" ${ARGN})
  execute_process(COMMAND "${KEYFIT}" ${R_ARGS} WORKING_DIRECTORY "${TESTDATA}"
                  RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(ok TRUE)
  if(NOT code EQUAL expected_code)
    message("FAIL ${name}: exit ${code}, expected ${expected_code}")
    set(ok FALSE)
  endif()
  if(DEFINED R_STDOUT AND NOT out MATCHES "${R_STDOUT}")
    message("FAIL ${name}: stdout does not match '${R_STDOUT}'")
    set(ok FALSE)
  endif()
  if(DEFINED R_STDERR AND NOT err MATCHES "${R_STDERR}")
    message("FAIL ${name}: stderr does not match '${R_STDERR}'")
    set(ok FALSE)
  endif()
  if(DEFINED R_STDERR_EXACT AND NOT err STREQUAL "${R_STDERR_EXACT}\n")
    message("FAIL ${name}: stderr is not exactly '${R_STDERR_EXACT}'")
    set(ok FALSE)
  endif()
  if(NOT ok)
    message("  stdout: ${out}\n  stderr: ${err}")
    math(EXPR n "${failures} + 1")
    set(failures ${n} PARENT_SCOPE)
  else()
    message("ok   ${name}")
  endif()
endfunction()


# --- usage ------------------------------------------------------------------------------------
run(help 0 STDOUT "fit.*bake.*verify.*info" ARGS --help)
run(fit_help 0 STDOUT "--rotation-tolerance DEG:> 0=0.5.*--world-tolerance LENGTH.*--keys per-channel\\|per-joint=per-channel.*--euler-filter on\\|off=on" ARGS fit --help)
run(help_exit_codes 0 STDOUT "Exit codes: 0 done.*5 a valid input that uses something keyfit cannot carry" ARGS bake --help)
# Every subcommand takes -q.
run(bake_quiet 0 STDOUT "^$" ARGS bake walk.bvh -o ${WORK}/quiet.glb -q)
run(info_quiet 0 STDOUT "^$" ARGS info walk.bvh -q)
run(info_quiet_bad 3 STDOUT "^$" STDERR "no_such.bvh" ARGS info no_such.bvh -q)
# The last net: an exception no command caught is reported, exit 4, never an abort.
execute_process(COMMAND ${CMAKE_COMMAND} -E env KEYFIT_FAULT=throw "${KEYFIT}" info walk.bvh
                WORKING_DIRECTORY "${TESTDATA}" RESULT_VARIABLE code ERROR_VARIABLE err OUTPUT_QUIET)
check(last_net code EQUAL 4 AND err STREQUAL "keyfit: internal error: fault injected (KEYFIT_FAULT=throw)\n")
# The heap in huge pages (cli/main.cc) changes where memory is, never what is written: the same
# bytes with it turned off.
foreach(pages huge small)
  set(env "")
  if(pages STREQUAL "small")
    set(env KEYFIT_SMALL_PAGES=1)
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env ${env} "${KEYFIT}" fit walk.bvh
                  -o ${WORK}/pages_${pages}.keys.json -q --world-tolerance 1mm
                  WORKING_DIRECTORY "${TESTDATA}" RESULT_VARIABLE code)
  check(pages_${pages}_fit code EQUAL 0)
endforeach()
file(READ ${WORK}/pages_huge.keys.json huge)
file(READ ${WORK}/pages_small.keys.json small)
check(pages_same_bytes huge STREQUAL small)
run(no_subcommand 2 STDERR "A subcommand is required" ARGS)
run(fit_needs_output 2 STDERR "--output is required" ARGS fit walk.bvh)
run(bad_keys_mode 2 STDERR "--keys" ARGS fit walk.bvh -o ${WORK}/x.json --keys per-bone)
run(bad_tolerance 2 STDERR_EXACT "keyfit fit: --tolerance: expected PATTERN=VALUE, got 'Hips'"
    ARGS fit walk.bvh -o ${WORK}/x.json --tolerance Hips)
run(negative_tolerance 2 STDERR_EXACT "keyfit: --rotation-tolerance: must be greater than 0, got -1 (see --help)"
    ARGS fit walk.bvh -o ${WORK}/x.json --rotation-tolerance -1)
run(zero_tolerance 2 STDERR_EXACT "keyfit: --rotation-tolerance: must be greater than 0, got 0 (see --help)"
    ARGS fit walk.bvh -o ${WORK}/x.json --rotation-tolerance 0)
run(tolerance_not_a_number 2 STDERR_EXACT
    "keyfit fit: --position-tolerance: 'abc' is not a length: expected a number, then optionally mm, cm, m or in"
    ARGS fit walk.bvh -o ${WORK}/x.json --position-tolerance abc)
# Lengths and units (viewer-space errors): one clear line, exit 2.
run(world_zero 2 STDERR_EXACT "keyfit fit: --world-tolerance: '0': a length must be greater than 0"
    ARGS fit walk.bvh -o ${WORK}/x.json --world-tolerance 0)
run(world_negative 2 STDERR_EXACT "keyfit fit: --world-tolerance: '-1mm': a length must be greater than 0"
    ARGS fit walk.bvh -o ${WORK}/x.json --world-tolerance -1mm)
run(world_furlong 2 STDERR_EXACT
    "keyfit fit: --world-tolerance: '1 furlong' is not a length: expected a number, then optionally mm, cm, m or in"
    ARGS fit walk.bvh -o ${WORK}/x.json --world-tolerance "1 furlong")
run(world_bad_with_position_given 2 STDERR_EXACT
    "keyfit fit: --world-tolerance: 'furlong' is not a length: expected a number, then optionally mm, cm, m or in"
    ARGS fit walk.bvh -o ${WORK}/x.json --position-tolerance 1mm --world-tolerance furlong)
run(units_parsec 2 STDERR_EXACT "keyfit: --units: parsec not in {m,cm,mm,in} (see --help)"
    ARGS fit walk.bvh -o ${WORK}/x.json --units parsec)
run(world_on_csv_without_skeleton 2 STDERR_EXACT
    "keyfit fit: csv/nonuniform.csv: --world-tolerance needs a skeleton: csv/nonuniform.csv has none (give one with --skeleton FILE.bvh)"
    ARGS fit csv/nonuniform.csv -o ${WORK}/x.json --world-tolerance 1)
run(joint_on_csv_without_skeleton 2 STDERR_EXACT
    "keyfit fit: csv/nonuniform.csv: --rotation-error joint needs a skeleton: csv/nonuniform.csv has none (give one with --skeleton FILE.bvh)"
    ARGS fit csv/nonuniform.csv -o ${WORK}/x.json --rotation-error joint)
run(length_with_unit_in_unknown_units 2 STDERR_EXACT
    "keyfit fit: csv/nonuniform.csv: --position-tolerance: the file's length unit is unknown: give --units (m, cm, mm or in) to use a length in mm"
    ARGS fit csv/nonuniform.csv -o ${WORK}/x.json --position-tolerance 1mm)
run(bake_bad_extension 2 STDERR_EXACT
    "keyfit bake: -o ${WORK}/out.txt: the output must end in .bvh, .amc, .csv, .c3d, .fbx, .glb or .gltf"
    ARGS bake bad/missing_member.keys.json -o ${WORK}/out.txt)

# --- bad input: exit 3, the file and line named, nothing written ------------------------------
run(fit_bad_row 3 STDERR_EXACT "bad/row_too_short.bvh:20:1: expected 9 values, got 7"
    ARGS fit bad/row_too_short.bvh -o ${WORK}/bad.keys.json)
check(fit_bad_row_writes_nothing NOT EXISTS "${WORK}/bad.keys.json")
run(fit_missing_file 3 STDERR_EXACT "nope.bvh: cannot open: No such file or directory"
    ARGS fit nope.bvh -o ${WORK}/nope.keys.json)
run(fit_csv_needs_frame_time 3 STDERR_EXACT
    "csv/no_time.csv:1:1: no 'time' column: give the frame time (--frame-time SECONDS)"
    ARGS fit csv/no_time.csv -o ${WORK}/no_time.keys.json)
run(info_bad_json 3 STDERR "^bad/invalid_json.keys.json:4:16: invalid JSON: "
    ARGS info bad/invalid_json.keys.json)
run(info_number_overflow 3 STDERR_EXACT
    "bad/frame_time_overflow.keys.json:2:57: number overflow parsing '1e999' (beyond the range of a double)"
    ARGS info bad/frame_time_overflow.keys.json)
run(bake_number_overflow 3 STDERR_EXACT
    "bad/value_overflow.keys.json:2:14: number overflow parsing '1e400' (beyond the range of a double)"
    ARGS bake bad/value_overflow.keys.json -o ${WORK}/overflow.csv)
check(bake_number_overflow_writes_nothing NOT EXISTS "${WORK}/overflow.csv")
run(verify_future_version 3 STDERR_EXACT
    "bad/future_version.keys.json: version: version 2 is not supported (this keyfit reads 1)"
    ARGS verify csv/nonuniform.csv bad/future_version.keys.json)
run(fit_refuses_input_as_output 4 STDERR "refusing to write over the input file"
    ARGS fit gltf/step.gltf -o gltf/step.gltf)

# --- fit, verify, bake, info on the example walk ---------------------------------------------
run(fit_walk 0
    STDOUT "^walk.bvh: 48 channels, 480 frames, [0-9]+ keys \\([0-9.]+% of samples\\), worst [0-9.]+/0.[15] (deg|units) \\([A-Za-z.]+ at [0-9.]+ s\\), joint [0-9.]+ deg \\([A-Za-z]+ at [0-9.]+ s\\), world [0-9.]+ mm \\([A-Za-z/ ]+ at [0-9.]+ s\\), within tolerance, [0-9.]+ s\n  worst channels"
    ARGS fit walk.bvh -o ${WORK}/walk.keys.json --report ${WORK}/walk.report.json)
run(fit_walk_quiet 0 STDOUT "^$" ARGS fit walk.bvh -o ${WORK}/walk2.keys.json -q --threads 1)
# No progress bar when stderr is not a terminal (pipes, CI) ...
run(fit_no_progress_in_pipes 0 STDERR "^$" ARGS fit walk.bvh -o ${WORK}/walk3.keys.json)
# ... and one when it is (script(1) gives keyfit a pseudo-terminal).
# script(1) is in util-linux (essential on Debian): its absence fails the test, never skips it.
find_program(SCRIPT script)
check(script_for_the_terminal_test SCRIPT)
if(SCRIPT)
  execute_process(COMMAND "${SCRIPT}" -qec "'${KEYFIT}' fit walk.bvh -o '${WORK}/walk4.keys.json'" /dev/null
                  WORKING_DIRECTORY "${TESTDATA}" RESULT_VARIABLE code OUTPUT_VARIABLE tty)
  check(fit_progress_on_a_terminal code EQUAL 0 AND tty MATCHES "walk.bvh [[]#+ *[]] [0-9]+/48")
endif()
file(READ "${WORK}/walk.keys.json" a)
file(READ "${WORK}/walk2.keys.json" b)
check(fit_same_output_any_threads a STREQUAL b)
file(READ "${WORK}/walk.report.json" report)
string(JSON within GET "${report}" within)
string(JSON nchan LENGTH "${report}" files 0 channels)
check(report_json within AND nchan EQUAL 48)
run(verify_walk 0 STDOUT "within tolerance" ARGS verify walk.bvh ${WORK}/walk.keys.json)
run(verify_walk_tighter 1 STDERR "OUTSIDE tolerance"
    ARGS verify walk.bvh ${WORK}/walk.keys.json --rotation-tolerance 0.05)
run(bake_walk 0 STDOUT "walk.baked.bvh: 480 frames x 48 channels at 120[0-9.]* fps"
    ARGS bake ${WORK}/walk.keys.json -o ${WORK}/walk.baked.bvh)
run(verify_baked_against_keys 0 STDOUT "within tolerance"
    ARGS verify ${WORK}/walk.baked.bvh ${WORK}/walk.keys.json --rotation-tolerance 1e-5
    --position-tolerance 1e-5)
run(info_baked 0 STDOUT "joints: 15 \\(1 root, 5 end sites\\)\nrotation orders: ZXY \\(15 joints\\)\nrest extent: 154 units\nlength unit: cm \\(inferred: 15 joints, 154 units tall at rest: a human 1.54 m tall only if the unit is cm\\)\nchannels: 48 \\(45 rotation, 3 other\\)\nframes: 480\n"
    ARGS info ${WORK}/walk.baked.bvh)
run(bake_csv_resampled 0 STDOUT "walk.csv: 121 frames x 48 channels at 30 fps"
    ARGS bake ${WORK}/walk.keys.json -o ${WORK}/walk.csv --fps 30 --start 0 --end 4)
run(info_keys 0 STDOUT "source: walk.bvh \\(BVH\\), 480 frames.*channels: 48, keys: [0-9]+"
    ARGS info ${WORK}/walk.keys.json)
run(fit_per_joint 0 STDOUT "within tolerance"
    ARGS fit walk.bvh -o ${WORK}/walk.joint.keys.json --keys per-joint --tangents smooth)

# The baked BVH is within the fit's tolerance of the source too (room was left for its rounding).
run(verify_baked_against_source 0 STDOUT "within tolerance"
    ARGS verify walk.bvh ${WORK}/walk.baked.bvh)

# --- errors as a viewer sees them ---------------------------------------------------------------
run(fit_world 0 STDOUT "world [0-9.]+ mm of 5 mm \\([^)]*\\), within tolerance"
    ARGS fit walk.bvh -o ${WORK}/walk.world.keys.json --world-tolerance 5mm --report ${WORK}/world.json)
file(READ "${WORK}/world.json" world_report)
string(JSON world_max GET "${world_report}" files 0 totals max_world_distance_mm)
string(JSON world_unit GET "${world_report}" files 0 units length_unit)
string(JSON world_joints LENGTH "${world_report}" files 0 joints)
check(world_report_json world_max LESS_EQUAL 5 AND world_unit STREQUAL "cm" AND world_joints EQUAL 20)
run(verify_world 0 STDOUT "world [0-9.]+ mm of 5 mm"
    ARGS verify walk.bvh ${WORK}/walk.world.keys.json --world-tolerance 0.5cm)
run(verify_world_tighter 1 STDERR "joints OUTSIDE tolerance"
    ARGS verify walk.bvh ${WORK}/walk.world.keys.json --world-tolerance 0.5mm)
run(fit_joint_angles 0 STDOUT "joint 0.[0-9]+/0.5 deg"
    ARGS fit walk.bvh -o ${WORK}/walk.joint.keys.json --rotation-error joint)
# A CSV of the walk's channels drives the walk's skeleton with --skeleton.
run(bake_walk_csv 0 STDOUT "480 frames" ARGS bake ${WORK}/walk.keys.json -o ${WORK}/walk_frames.csv)
run(fit_csv_with_skeleton 0 STDOUT "world [0-9.]+ mm of 5 mm"
    ARGS fit ${WORK}/walk_frames.csv --skeleton walk.bvh -o ${WORK}/walk_csv.keys.json --world-tolerance 5mm)
run(verify_csv_with_its_skeleton 0 STDOUT "world [0-9.]+ mm of 5 mm"
    ARGS verify ${WORK}/walk_frames.csv ${WORK}/walk_csv.keys.json --world-tolerance 5mm)

# --- ASF/AMC -------------------------------------------------------------------------------------
run(fit_asf_amc 0 STDOUT "tiny.amc: 12 channels, 240 frames.*within tolerance.*note: the AMC stores no frame rate: 120 fps assumed"
    ARGS fit asf/tiny.asf asf/tiny.amc -o ${WORK}/tiny.keys.json)
run(verify_amc 0 STDOUT "within tolerance"
    ARGS verify asf/tiny.amc ${WORK}/tiny.keys.json --skeleton asf/tiny.asf)
# The fit written as FBX and baked to BVH verify against the AMC: their joints hold the ASF's axis
# frames folded in (a neck of two DOFs and an arm of one, each with an axis), re-expressed in the
# ASF's own, and their channels are matched by joint and DOF ("root.Xposition" is "root.tx").
run(fit_amc_to_fbx 0 STDOUT "within tolerance"
    ARGS fit asf/tiny.asf asf/tiny.amc -o ${WORK}/tiny.fbx)
run(verify_amc_fbx 0 STDOUT "tiny.fbx: 12 channels, 240 frames.*within tolerance"
    ARGS verify asf/tiny.amc ${WORK}/tiny.fbx --skeleton asf/tiny.asf)
# verify counts an FBX's keys as its curves hold them (not one a frame as it reads it): the fit's.
execute_process(COMMAND "${KEYFIT}" fit walk.bvh -o ${WORK}/walk_keys.fbx --units cm
                WORKING_DIRECTORY "${TESTDATA}" OUTPUT_VARIABLE fit_out ERROR_QUIET)
execute_process(COMMAND "${KEYFIT}" verify walk.bvh ${WORK}/walk_keys.fbx --units cm
                WORKING_DIRECTORY "${TESTDATA}" OUTPUT_VARIABLE verify_out ERROR_QUIET)
string(REGEX MATCH "[0-9]+ keys \\([0-9.]+% of samples\\)" fit_keys "${fit_out}")
string(REGEX MATCH "[0-9]+ keys \\([0-9.]+% of samples\\)" verify_keys "${verify_out}")
check(verify_counts_an_fbx_s_keys fit_keys MATCHES "^[0-9]+ keys" AND fit_keys STREQUAL verify_keys
      AND NOT fit_keys MATCHES "100.0%")
run(bake_amc_fit 0 ARGS bake ${WORK}/tiny.keys.json -o ${WORK}/tiny.bvh -q)
run(verify_amc_bake 0 STDOUT "tiny.bvh: 12 channels, 240 frames.*within tolerance"
    ARGS verify asf/tiny.amc ${WORK}/tiny.bvh --skeleton asf/tiny.asf)
run(fit_amc_without_asf 2 STDERR_EXACT
    "keyfit fit: asf/tiny.amc: an AMC needs its ASF: give it before the AMC (keyfit fit subject.asf trial.amc) or with --skeleton subject.asf"
    ARGS fit asf/tiny.amc -o ${WORK}/x.json)
run(fit_amc_unknown_bone 3 STDERR_EXACT "bad/unknown_bone.amc:8:1: bone 'leg' is not in the ASF (asf/tiny.asf)"
    ARGS fit asf/tiny.asf bad/unknown_bone.amc -o ${WORK}/x.json)
run(bake_amc_to_csv 0 STDOUT "240 frames x 12 channels at 120 fps"
    ARGS bake ${WORK}/tiny.keys.json -o ${WORK}/tiny.csv)
run(bake_amc_to_bvh 0 STDOUT "tiny.bvh: 240 frames x 15 channels at 120 fps\n  note: the source's axis frames"
    ARGS bake ${WORK}/tiny.keys.json -o ${WORK}/tiny.bvh)
run(bake_amc 0 STDOUT "tiny_back.amc: 240 frames x 12 channels, skeleton in .*tiny_back.asf"
    ARGS bake ${WORK}/tiny.keys.json -o ${WORK}/tiny_back.amc)
run(verify_baked_amc 0 STDOUT "within tolerance"
    ARGS verify ${WORK}/tiny_back.amc ${WORK}/tiny.keys.json --skeleton ${WORK}/tiny_back.asf
    --rotation-tolerance 1e-5 --position-tolerance 1e-5)
run(bake_bvh_fit_to_amc_refused 2 STDERR "only a fit of an ASF/AMC bakes to .amc"
    ARGS bake ${WORK}/walk.keys.json -o ${WORK}/walk.amc)
run(info_baked_amc 0 STDOUT "joints: 4 \\(1 root, 2 end sites\\)\nrotation orders: ZXY \\(4 joints\\)"
    ARGS info ${WORK}/tiny.bvh)

# --- several inputs into a directory, CSV with and without time ------------------------------
run(fit_many 0 STDOUT "csv/quoted_crlf.csv: 3 channels.*csv/nonuniform.csv: 2 channels"
    ARGS fit csv/quoted_crlf.csv csv/nonuniform.csv -o ${WORK}/many)
check(fit_many_outputs EXISTS "${WORK}/many/quoted_crlf.keys.json" AND
      EXISTS "${WORK}/many/nonuniform.keys.json")
run(fit_many_same_name 2 STDERR "would both be written to walk.keys.json"
    ARGS fit walk.bvh ./walk.bvh -o ${WORK}/dup)
run(fit_csv_frame_time 0 STDOUT "within tolerance"
    ARGS fit csv/no_time.csv --frame-time 0.5 -o ${WORK}/no_time.keys.json)
run(bake_nonuniform_csv 0 STDOUT "5 frames x 2 channels"
    ARGS bake ${WORK}/many/nonuniform.keys.json -o ${WORK}/nonuniform.csv)
# (A ';' would split a CMake argument: '.' stands for it in these two.)
run(bake_nonuniform_needs_rate_for_bvh 2 STDERR
    "^keyfit bake: ${WORK}/many/nonuniform.keys.json: the source's sample times are not uniform. give --frame-time or --fps for BVH\n$"
    ARGS bake ${WORK}/many/nonuniform.keys.json -o ${WORK}/nonuniform.bvh)
run(bake_csv_source_has_no_skeleton 2 STDERR
    "^keyfit bake: ${WORK}/many/quoted_crlf.keys.json: no skeleton in the keyframe file \\(its source was not a BVH\\). bake to .csv\n$"
    ARGS bake ${WORK}/many/quoted_crlf.keys.json -o ${WORK}/quoted.bvh)
run(verify_csv 0 STDOUT "within tolerance" ARGS verify csv/nonuniform.csv ${WORK}/many/nonuniform.keys.json)

# An existing output is replaced only by a complete new one: a failed fit leaves it alone.
file(WRITE "${WORK}/keep.keys.json" "previous")
run(fit_failure_keeps_output 3 STDERR "bad/ragged.csv:3:1"
    ARGS fit bad/ragged.csv -o ${WORK}/keep.keys.json)
file(READ "${WORK}/keep.keys.json" kept)
check(fit_failure_keeps_output_content kept STREQUAL "previous")

# --- glTF ---------------------------------------------------------------------------------------
run(fit_glb 0 STDOUT "within tolerance.*glTF: 16 tracks \\([0-9]+ CUBICSPLINE.*animation [0-9]+ bytes against 122880 dense"
    ARGS fit walk.bvh -o ${WORK}/walk.glb --report ${WORK}/walk.glb.report.json)
check(fit_glb_written EXISTS "${WORK}/walk.glb")
file(READ "${WORK}/walk.glb.report.json" glb_report)
check(fit_glb_report_bytes glb_report MATCHES "\"animation_bytes\": [0-9]+")
# --quantize says how many tracks are int16 and int8: int8 under a world bound, none without.
run(fit_glb_int8 0 STDOUT "glTF: 16 tracks \\([0-9A-Z, ]+; [0-9]+ int16, [1-9][0-9]* int8\\)"
    ARGS fit walk.bvh -o ${WORK}/walk.q8.glb --world-tolerance 5mm --quantize)
run(fit_glb_int16 0 STDOUT "glTF: 16 tracks \\([0-9A-Z, ]+; [1-9][0-9]* int16, 0 int8\\)"
    ARGS fit walk.bvh -o ${WORK}/walk.q16.glb --rotation-error joint --rotation-tolerance 5 --quantize)
run(fit_gltf_bin 0 STDOUT "glTF: 16 tracks \\([0-9]+ LINEAR\\)"
    ARGS fit walk.bvh -o ${WORK}/walk.gltf --interpolation linear --world-tolerance 2mm)
check(fit_gltf_bin_written EXISTS "${WORK}/walk.bin")
run(fit_gltf_embedded 0 STDOUT "within tolerance" ARGS fit walk.bvh -o ${WORK}/embedded.gltf --embed)
check(fit_gltf_embedded_no_bin NOT EXISTS "${WORK}/embedded.bin")
file(READ "${WORK}/embedded.gltf" embedded)
check(fit_gltf_embedded_data_uri embedded MATCHES "data:application/octet-stream.base64,")
run(verify_glb 0 STDOUT "walk.glb: 63 channels, 480 frames.*within tolerance" ARGS verify walk.bvh ${WORK}/walk.glb)
run(verify_gltf_world 0 STDOUT "world [0-9.]+ mm of 2 mm.*within tolerance"
    ARGS verify walk.bvh ${WORK}/walk.gltf --world-tolerance 2mm)
run(verify_gltf_tighter 1 STDERR "OUTSIDE tolerance" ARGS verify walk.bvh ${WORK}/walk.gltf --world-tolerance 0.2mm)
run(info_glb 0 STDOUT "format: glTF 2.0\nnodes: 20 \\(1 root, 5 end sites, 0 with a mesh, 0 with morph targets, 0 scaled\\)\nlength unit: m \\(glTF's\\)\nanimations: 1\n  \\[0\\] 'walk': 16 tracks.*source: walk.bvh, 480 frames"
    ARGS info ${WORK}/walk.glb)
run(bake_glb_to_bvh 0 STDOUT "480 frames x 48 channels at 120 fps" ARGS bake ${WORK}/walk.glb -o ${WORK}/walk_glb.bvh)
run(verify_baked_glb 0 STDOUT "within tolerance" ARGS verify walk.bvh ${WORK}/walk_glb.bvh --rotation-error joint)
run(bake_glb_to_csv 0 STDOUT "480 frames x 48 channels" ARGS bake ${WORK}/walk.glb -o ${WORK}/walk_glb.csv)
run(bake_bvh_to_dense_glb 0 STDOUT "480 frames, 16 tracks \\(LINEAR, a key on every frame\\), animation 122880 bytes"
    ARGS bake walk.bvh -o ${WORK}/dense.glb)
run(verify_dense_glb 0 STDOUT "within tolerance" ARGS verify walk.bvh ${WORK}/dense.glb --world-tolerance 0.01mm)
run(fit_glb_csv_without_skeleton 2 STDERR_EXACT
    "keyfit fit: csv/nonuniform.csv: glTF output needs a skeleton: give one with --skeleton FILE.bvh"
    ARGS fit csv/nonuniform.csv -o ${WORK}/csv.glb)
run(fit_glb_overrides 2 STDERR "--tolerance PATTERN=VALUE names Euler channels"
    ARGS fit walk.bvh -o ${WORK}/o.glb --tolerance "Hips.*=1")
check(fit_glb_overrides_nothing_written NOT EXISTS "${WORK}/o.glb")
run(fit_glb_up_z 0 STDOUT "within tolerance" ARGS fit walk.bvh -o ${WORK}/z.glb --up z)
run(info_glb_up_z 0 STDOUT "nodes: 20 \\(1 root, 5 end sites," ARGS info ${WORK}/z.glb)
run(verify_glb_up_z 0 STDOUT "within tolerance" ARGS verify walk.bvh ${WORK}/z.glb)
run(fit_bad_up 2 STDERR "--up" ARGS fit walk.bvh -o ${WORK}/x.glb --up x)
# The HTML report and the lower bound.
run(fit_html_bound 0 STDOUT "optimality: [0-9]+ spans against a lower bound of [0-9]+"
    ARGS fit walk.bvh -o ${WORK}/h.keys.json --html ${WORK}/h.html --bound)
file(READ "${WORK}/h.html" html)
check(fit_html_written html MATCHES "<!DOCTYPE html>.*keyfit report: walk.bvh.*\"channels\":")
run(report_html 0 ARGS report ${WORK}/h.keys.json walk.bvh -o ${WORK}/r.html)
check(report_html_written EXISTS "${WORK}/r.html")
run(fit_html_glb 2 STDERR "--html is for keyframe-file fits" ARGS fit walk.bvh -o ${WORK}/h.glb --html ${WORK}/x.html)
check(fit_html_glb_nothing NOT EXISTS "${WORK}/x.html")
# glTF as users have it (testdata/gltf, made by make_gltf.py): lengths are metres, never guessed.
run(refit_world_in_metres 0 STDOUT "\\[Walk\\]: .*world [0-9.]+ mm of 1 mm.*within tolerance"
    ARGS fit gltf/soldier_mixamo.gltf -o ${WORK}/soldier.glb --world-tolerance 1mm)
run(refit_units_refused 2 STDERR_EXACT
    "keyfit fit: gltf/soldier_mixamo.gltf: --units cm: a glTF's lengths are metres (the specification's unit), and lengths given with a unit (1mm, 0.5cm) are converted"
    ARGS fit gltf/soldier_mixamo.gltf -o ${WORK}/u.glb --units cm)
run(refit_every_animation 0 STDOUT "\\[Wave\\]: .*\\[Nod\\]: .*\\[Grow\\]: "
    ARGS fit gltf/two_animations.gltf -o ${WORK}/two.glb)
# --take picks an FBX's take: of any other file it is a usage error, not an option left unread.
run(fit_take_of_a_bvh 2 STDERR "--take Run picks an FBX input's take: walk.bvh has none"
    ARGS fit walk.bvh -o ${WORK}/take.keys.json --take Run)
run(verify_take_of_no_fbx 2 STDERR "--take Run picks an FBX's take: neither file is an FBX"
    ARGS verify walk.bvh walk.bvh --take Run)
run(info_take_of_a_bvh 2 STDERR "walk.bvh: --take Run picks an FBX's take: this is not an FBX"
    ARGS info walk.bvh --take Run)
check(fit_take_of_a_bvh_writes_nothing NOT EXISTS "${WORK}/take.keys.json")
# A BVH of no frames is valid, a skeleton and no motion: unsupported, for fit and verify, and
# described by info; nothing is written.
run(fit_no_frames 5 STDERR_EXACT
    "bvh/no_frames.bvh: unsupported: no frames: nothing to fit"
    ARGS fit bvh/no_frames.bvh -o ${WORK}/no_frames.keys.json)
check(fit_no_frames_writes_nothing NOT EXISTS "${WORK}/no_frames.keys.json")
run(verify_no_frames 5 STDERR "bvh/no_frames.bvh: unsupported: no frames: nothing to verify against"
    ARGS verify bvh/no_frames.bvh bvh/one_joint.bvh)
run(info_no_frames 0 STDOUT "frames: 0" ARGS info bvh/no_frames.bvh)
# A file in the wrong place is named for what it is, exit 2: keys given as samples (fit's input,
# verify's source first, as in a swapped verify), samples given as the keys to bake.
run(keys_for_samples_fit 0 ARGS fit walk.bvh -o ${WORK}/wrong_place.keys.json -q)
# (CMake reads a ";" as a list's separator: "." stands for it below.)
run(fit_of_keys 2 STDERR "^keyfit fit: [^\n]*wrong_place.keys.json: a keyfit keyframe file, not samples \\(to compare it with its source: keyfit verify SOURCE [^\n]*wrong_place.keys.json. to evaluate it into samples: keyfit bake [^\n]*wrong_place.keys.json -o OUT\\)\n$"
    ARGS fit ${WORK}/wrong_place.keys.json -o ${WORK}/wrong_place.glb)
check(fit_of_keys_writes_nothing NOT EXISTS "${WORK}/wrong_place.glb")
run(verify_swapped 2 STDERR "^keyfit verify: .*wrong_place.keys.json: a keyfit keyframe file, not samples \\(to compare it with its source: keyfit verify SOURCE "
    ARGS verify ${WORK}/wrong_place.keys.json walk.bvh)
run(report_swapped 2 STDERR "^keyfit report: [^\n]*wrong_place.keys.json: a keyfit keyframe file, not samples"
    ARGS report walk.bvh ${WORK}/wrong_place.keys.json -o ${WORK}/wrong_place.html)
check(report_swapped_writes_nothing NOT EXISTS "${WORK}/wrong_place.html")
run(bake_of_samples 2 STDERR "^keyfit bake: walk.bvh: a BVH holds samples, not keys: bake evaluates a keyframe file \\(.json\\) or a glTF \\(fit it first: keyfit fit walk.bvh -o KEYS.json\\). a BVH bakes to .glb or .gltf as its dense glTF\n$"
    ARGS bake walk.bvh -o ${WORK}/wrong_place.bvh)
run(bake_of_a_skeleton 2 STDERR "keyfit bake: asf/tiny.asf: an ASF holds a skeleton, not keys: .*keyfit fit SKELETON.asf MOTION.amc"
    ARGS bake asf/tiny.asf -o ${WORK}/wrong_place.csv)
check(bake_of_samples_writes_nothing NOT EXISTS "${WORK}/wrong_place.bvh")
run(refit_no_such_animation 2 STDERR "--animation Run: gltf/two_animations.gltf has no animation of that name \\(its animations: 'Wave', 'Nod', 'Grow'\\)"
    ARGS fit gltf/two_animations.gltf -o ${WORK}/run.glb --animation Run)
check(refit_no_such_animation_nothing NOT EXISTS "${WORK}/run.glb")
run(info_every_animation 0 STDOUT "animations: 3\n  \\[0\\] 'Wave': 1 tracks \\(1 rotation LINEAR\\).*\\[2\\] 'Grow': 1 tracks \\(1 scale LINEAR\\)"
    ARGS info gltf/two_animations.gltf)
run(refit_unsupported 5 STDERR_EXACT
    "gltf/unknown_required.gltf: extensionsRequired: unsupported: the extension EXT_keyfit_test_unknown (keyfit cannot tell what it changes)"
    ARGS fit gltf/unknown_required.gltf -o ${WORK}/unknown.glb)
check(refit_unsupported_nothing NOT EXISTS "${WORK}/unknown.glb")
run(info_unsupported 5 STDERR "unsupported: the extension EXT_keyfit_test_unknown" ARGS info gltf/unknown_required.gltf)
# Keys spanning 1e6 s: more times than keyfit measures (it once ran out of memory): unsupported,
# the file and animation named, nothing written; info still describes the file.
set(long_span "gltf/long_span.gltf: animation 'Long': unsupported: its keys span 1e\\+06 s \\(0 to 1e\\+06 s\\).*more than 4194304 times")
run(refit_long_span 5 STDERR "${long_span}" ARGS fit gltf/long_span.gltf -o ${WORK}/long.glb)
check(refit_long_span_nothing NOT EXISTS "${WORK}/long.glb")
run(verify_long_span 5 STDERR "${long_span}" ARGS verify gltf/long_span.gltf gltf/long_span.gltf)
run(fbx_long_span 5 STDERR "gltf/long_span.gltf: animation 'Long': unsupported: 1e\\+06 s .*more than the 4194304 frames keyfit samples \\(a longer frame time, --fps, takes fewer\\)"
    ARGS fit gltf/long_span.gltf -o ${WORK}/long.fbx)
check(fbx_long_span_nothing NOT EXISTS "${WORK}/long.fbx")
run(info_long_span 0 STDOUT "'Long': 1 tracks \\(1 rotation LINEAR\\), 3 keys, 0 to 1e\\+06 s" ARGS info gltf/long_span.gltf)
run(verify_gltf_itself 0 STDOUT "within tolerance" ARGS verify gltf/scales.gltf gltf/scales.gltf)
run(verify_refit 0 STDOUT "within tolerance" ARGS verify gltf/soldier_mixamo.gltf ${WORK}/soldier.glb --world-tolerance 1mm)
run(verify_wrong_unit 1 STDERR "soldier_cm_wrong_unit.gltf \\[Walk\\]: .*OUTSIDE tolerance"
    ARGS verify gltf/soldier_cm.gltf gltf/soldier_cm_wrong_unit.gltf)
run(bake_scaled_gltf 5 STDERR "node 'Big': unsupported: a scale \\(BVH and keyfit's CSV hold none\\)"
    ARGS bake gltf/scales.gltf -o ${WORK}/scales.bvh --fps 30)
# A BVH of unknown unit is not written as glTF at a guessed scale.
run(fit_unknown_unit_glb 2 STDERR "the length unit is unknown: .*glTF's unit is the metre, so give the file's unit \\(--units m\\|cm\\|mm\\|in\\) or the metres per unit \\(--scale M\\)"
    ARGS fit bvh/multiroot_orders.bvh -o ${WORK}/unknown_unit.glb)
check(fit_unknown_unit_glb_nothing NOT EXISTS "${WORK}/unknown_unit.glb")
run(fit_unknown_unit_scale 0 STDOUT "within tolerance" ARGS fit bvh/multiroot_orders.bvh -o ${WORK}/scaled.glb --scale 0.01)
run(bake_unknown_unit_glb 2 STDERR "give the file's unit" ARGS bake bvh/multiroot_orders.bvh -o ${WORK}/dense_unknown.glb)
# The world bound governs: no joint angle bound unless --rotation-tolerance is given.
run(fit_world_binds 0 STDOUT "within tolerance" ARGS fit walk.bvh -o ${WORK}/w16.glb --world-tolerance 16mm --report ${WORK}/w16.json)
file(READ "${WORK}/w16.json" w16)
check(fit_world_binds_no_angle NOT w16 MATCHES "\"joint_angle_deg\"")
check(fit_world_binds_leaf_angle w16 MATCHES "\"leaf_angle_deg\": 0.5")
check(fit_world_binds_bound_by w16 MATCHES "\"bound_by\": \"world\"")
run(fit_world_and_angle 0 STDOUT "joint [0-9.]+/30 deg" ARGS fit walk.bvh -o ${WORK}/w30.glb --world-tolerance 16mm --rotation-tolerance 30)
# Options that do not apply are refused, not ignored.
run(fit_quantize_keys 2 STDERR "--quantize is for glTF output" ARGS fit walk.bvh -o ${WORK}/q.keys.json --quantize)
run(fit_embed_glb 2 STDERR_EXACT "keyfit fit: --embed is for a .gltf output (a .glb holds its buffer already)"
    ARGS fit walk.bvh -o ${WORK}/e.glb --embed)
run(fit_up_keys 2 STDERR "--up is for glTF output" ARGS fit walk.bvh -o ${WORK}/up.keys.json --up z)
# A fit writes keys, not keys under a sample format's name (they were once JSON in OUT.bvh).
file(WRITE "${WORK}/kept.bvh" "kept")
run(fit_to_bvh 2 STDERR "-o .*kept.bvh: fit writes keys .*keyfit bake OUT.keys.json -o .*kept.bvh"
    ARGS fit walk.bvh -o ${WORK}/kept.bvh)
file(READ "${WORK}/kept.bvh" kept)
check(fit_to_bvh_left_alone kept STREQUAL "kept")
run(fit_to_csv 2 STDERR "fit writes keys" ARGS fit walk.bvh -o ${WORK}/k.csv)
# glTF into FBX: an unknown --animation is a usage error (it once left as exit 3), nothing written.
run(fit_gltf_fbx_no_such_animation 2 STDERR "--animation Nope: .*has no animation of that name"
    ARGS fit gltf/soldier_mixamo.gltf -o ${WORK}/nope.fbx --animation Nope)
check(fit_gltf_fbx_no_such_animation_nothing NOT EXISTS "${WORK}/nope.fbx")
run(refit_up 2 STDERR "--up is for a skeleton written new" ARGS fit gltf/step.gltf -o ${WORK}/up.glb --up z)
file(WRITE "${WORK}/truncated.glb" "glTF")
run(info_truncated_glb 3 STDERR "truncated.glb: glb: " ARGS info ${WORK}/truncated.glb)
run(verify_truncated_glb 3 STDERR "truncated.glb: glb: " ARGS verify walk.bvh ${WORK}/truncated.glb)
run(bake_truncated_glb 3 STDERR "truncated.glb: glb: " ARGS bake ${WORK}/truncated.glb -o ${WORK}/t.bvh)
check(bake_truncated_glb_nothing_written NOT EXISTS "${WORK}/t.bvh")

# C3D and gaps: LHEE is out of sight for 50 frames (c3d/ and csv/markers_gap.csv hold the same).
run(fit_c3d 0 STDOUT "markers_intel_int16.c3d: 9 channels, 300 frames.*within tolerance.*note: analog data \\(4 samples per frame, 200 Hz\\) skipped\n  gaps: 150 samples missing in 3 channels, never measured \\(keys bridge them\\); missing per marker: LHEE 50\n"
    ARGS fit c3d/markers_intel_int16.c3d -o ${WORK}/m.keys.json --position-tolerance 0.5mm --report ${WORK}/m.report.json)
file(READ "${WORK}/m.report.json" report)
check(fit_c3d_report_counts_missing report MATCHES "\"missing\": 50,.*\"name\": \"LHEE.x\".*\"missing_samples\": 150")
check(fit_c3d_unit_from_the_file report MATCHES "\"length_unit\": \"mm\"")
file(READ "${WORK}/m.keys.json" keys)
check(fit_c3d_keys_hold_the_gap keys MATCHES "\"gaps\":\\[\\[1.0,1.49\\]\\]")
run(bake_c3d 0 STDOUT "m.c3d: 300 frames x 9 channels at 100 fps\n  note: 150 samples in the source's gaps written as missing"
    ARGS bake ${WORK}/m.keys.json -o ${WORK}/m.c3d)
run(info_baked_c3d 0 STDOUT "format: C3D.*length unit: mm.*missing samples: 150 in 3 channels" ARGS info ${WORK}/m.c3d)
run(verify_baked_c3d 0 STDOUT "within tolerance" ARGS verify c3d/markers_sgi_float.c3d ${WORK}/m.c3d --position-tolerance 0.5mm)
run(bake_c3d_to_csv 0 ARGS bake ${WORK}/m.keys.json -o ${WORK}/m.csv)
file(READ "${WORK}/m.csv" baked)
check(bake_csv_gaps_are_empty_cells baked MATCHES "\n1,,,,[-0-9.]+,.*\n1.49,,,,[-0-9.]+,.*\n1.5,[-0-9.]+,")
run(verify_csv_with_gaps 0 STDOUT "within tolerance.*missing per marker: LHEE 50" ARGS verify csv/markers_gap.csv ${WORK}/m.keys.json --position-tolerance 0.5)
run(fit_c3d_bound 0 STDOUT "optimality:" ARGS fit c3d/markers_dec_int16.c3d -o ${WORK}/md.keys.json --bound)
run(bake_bvh_fit_to_c3d 2 STDERR_EXACT "keyfit bake: ${WORK}/walk.keys.json: channel 'Hips.Xposition': C3D holds points, channels LABEL.x, LABEL.y, LABEL.z in that order"
    ARGS bake ${WORK}/walk.keys.json -o ${WORK}/walk.c3d)
check(bake_bvh_fit_to_c3d_nothing_written NOT EXISTS "${WORK}/walk.c3d")
run(c3d_truncated_header 3 STDERR_EXACT "bad/truncated_header.c3d: byte 300: the header needs 512 bytes, the file has 300"
    ARGS fit bad/truncated_header.c3d -o ${WORK}/x.keys.json)
run(c3d_params_past_end 3 STDERR_EXACT "bad/params_past_end.c3d: byte 19968: the parameter section (block 40) (4 bytes) runs past the end of the file (15872 bytes)"
    ARGS info bad/params_past_end.c3d)
run(c3d_lying_frames 3 STDERR_EXACT "bad/lying_frames.c3d: byte 1024: 60000 frames of 48 bytes need 2880000 bytes from here, the file has 14848"
    ARGS verify bad/lying_frames.c3d ${WORK}/m.keys.json)
check(c3d_errors_nothing_written NOT EXISTS "${WORK}/x.keys.json")

if(failures GREATER 0)
  message(FATAL_ERROR "${failures} CLI checks failed")
endif()
