find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable, of what KEYFIT_COMPONENTS builds: the runtime's tests; with the fitter
# (core), fit/'s; with everything, io/'s and convert/'s. Under a cross build
# (CMAKE_CROSSCOMPILING_EMULATOR, make test-portable) ctest runs it in qemu.
set(runtime_tests
  runtime/channel_test.cc
  runtime/clip_test.cc
  runtime/playback_test.cc
  runtime/doc_example_test.cc)
set(core_tests
  fit/euler_filter_test.cc
  fit/between_frames_test.cc
  fit/fitter_test.cc
  fit/kinematics_test.cc
  fit/least_squares_oracle.cc
  fit/lower_bound_test.cc
  fit/measure_test.cc
  fit/sincos_test.cc
  fit/skeletal_fit_test.cc
  fit/tolerance_test.cc
  fit/units_test.cc
  fit/window_solver_test.cc
  test_kinematics.cc
  test_util.cc)
set(all_tests
  convert/batch_test.cc
  convert/float32_test.cc
  convert/between_frames_test.cc
  convert/gltf_refit_test.cc
  convert/library_cli_test.cc
  convert/readme_example_test.cc
  convert/tolerances_test.cc
  io/asf_test.cc
  io/bvh_test.cc
  io/c3d_test.cc
  io/csv_test.cc
  io/fbx_test.cc
  io/gltf_test.cc
  io/keyfile_test.cc
  io/mocap_test.cc
  test_gltf.cc)
if(KEYFIT_COMPONENTS STREQUAL "runtime")
  add_executable(keyfit_tests ${runtime_tests})
  target_link_libraries(keyfit_tests PRIVATE keyfit_runtime)
elseif(KEYFIT_COMPONENTS STREQUAL "core")
  add_executable(keyfit_tests ${runtime_tests} ${core_tests})
  target_link_libraries(keyfit_tests PRIVATE keyfit_fit)
else()
  add_executable(keyfit_tests ${runtime_tests} ${core_tests} ${all_tests})
  target_link_libraries(keyfit_tests PRIVATE keyfit nlohmann_json::nlohmann_json ZLIB::ZLIB
                                             meshoptimizer::meshoptimizer)
  # The command, for the tests that compare it with the library.
  add_dependencies(keyfit_tests keyfit_cli)
  target_compile_definitions(keyfit_tests PRIVATE KEYFIT_CLI="$<TARGET_FILE:keyfit_cli>")
endif()
target_link_libraries(keyfit_tests PRIVATE GTest::gtest GTest::gtest_main)
target_include_directories(keyfit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(keyfit_tests PRIVATE -Wall -Wextra)
target_compile_definitions(keyfit_tests PRIVATE
  KEYFIT_TESTDATA="${PROJECT_SOURCE_DIR}/testdata"
  KEYFIT_MOCAP="${PROJECT_SOURCE_DIR}/../shared/mocap")
gtest_discover_tests(keyfit_tests DISCOVERY_TIMEOUT 120)
if(NOT KEYFIT_COMPONENTS STREQUAL "all")
  return()
endif()

# The command, run as users run it: exit codes and the exact text of the main messages.
add_test(NAME cli COMMAND ${CMAKE_COMMAND}
  -DKEYFIT=$<TARGET_FILE:keyfit_cli>
  -DTESTDATA=${PROJECT_SOURCE_DIR}/testdata
  -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_work
  -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.cmake)

# The lower bound (fit --bound) against ../shared/tools/lower_bound.py, channel by channel.
add_test(NAME lower_bound_equals_lower_bound_py
  COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/lower_bound_check.sh $<TARGET_FILE:keyfit_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/lower_bound_work)
set_tests_properties(lower_bound_equals_lower_bound_py PROPERTIES SKIP_RETURN_CODE 77)

# keyfit batch end to end: resumed after SIGKILL, sharded and merged, bad input.
add_test(NAME batch
  COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/batch_test.sh $<TARGET_FILE:keyfit_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/batch_work)

# verify X X on every mocap file, and against the bake of an unfiltered fit.
add_test(NAME verify_every_mocap_file_against_itself
  COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/verify_self.sh $<TARGET_FILE:keyfit_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/verify_self_work)
set_tests_properties(verify_every_mocap_file_against_itself PROPERTIES SKIP_RETURN_CODE 77)

# The layering check itself: a tree whose fit/ includes io/ must fail it.
set(layering_tree ${CMAKE_CURRENT_BINARY_DIR}/layering_tree)
file(MAKE_DIRECTORY ${layering_tree}/fit ${layering_tree}/io)
file(WRITE ${layering_tree}/fit/bad.h "#include \"io/bvh.h\"\n")
file(WRITE ${layering_tree}/io/good.h "#include \"runtime/clip.h\"\n")
add_test(NAME layering_check_fails_on_fit_including_io COMMAND ${CMAKE_COMMAND}
  -DROOT=${layering_tree} -P ${PROJECT_SOURCE_DIR}/cmake/check_layering.cmake)
set_tests_properties(layering_check_fails_on_fit_including_io PROPERTIES
  WILL_FAIL TRUE)
add_test(NAME layering_check_passes_on_the_project COMMAND ${CMAKE_COMMAND}
  -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layering.cmake)

# Every fuzzing input kept (the test files as seeds, tests/fuzz/corpus, every crash once found in
# tests/fuzz/regressions) replayed through each reader's harness: under the sanitizers in
# make test-sanitize.
add_executable(keyfit_fuzz_replay fuzz/fuzz_targets.cc fuzz/replay.cc)
target_link_libraries(keyfit_fuzz_replay PRIVATE keyfit)
foreach(reader bvh csv asf amc keyfile gltf c3d fbx)
  add_test(NAME fuzz_replay_${reader} COMMAND keyfit_fuzz_replay ${reader}
    ${PROJECT_SOURCE_DIR}/testdata ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${reader}
    ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${reader})
endforeach()

# The Python package (python/): pytest from Debian, against the command built beside it.
if(TARGET _keyfit)
  add_test(NAME python COMMAND ${KEYFIT_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
           ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python PROPERTIES ENVIRONMENT
    "PYTHONPATH=${KEYFIT_PYTHON_DIR};KEYFIT_CLI=$<TARGET_FILE:keyfit_cli>;PYTHONDONTWRITEBYTECODE=1")
endif()

# The longest tests first (ctest starts higher costs first), so that none of them is the last
# to start; without this, a fresh build's first ctest runs them in the order they were added.
foreach(long cli batch verify_every_mocap_file_against_itself lower_bound_equals_lower_bound_py python)
  if(TEST ${long})
    set_tests_properties(${long} PROPERTIES COST 1000)
  endif()
endforeach()
