cmake_minimum_required(VERSION 3.20)
project(keyfit VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(KEYFIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(KEYFIT_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(KEYFIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KEYFIT_FUZZ "Build the libFuzzer harnesses (clang), with ASan and UBSan" OFF)
set(KEYFIT_COMPONENTS all CACHE STRING
    "What to build: all; core (keyfit::runtime and keyfit_fit, the fitter, and their tests: for a cross build); runtime (keyfit::runtime alone: the C++ standard library only)")
set_property(CACHE KEYFIT_COMPONENTS PROPERTY STRINGS all core runtime)
option(KEYFIT_WITH_CERES "The fitter's step 5, the joint least-squares polish, with Ceres" ON)
option(KEYFIT_PORTABLE "Plain C++17 only: no CPU clones, vector extensions or builtins" OFF)
option(KEYFIT_PYTHON "The Python package (python/: pybind11 and numpy, when found)" ON)
if(KEYFIT_PYTHON AND KEYFIT_COMPONENTS STREQUAL "all")
  # The static libraries go into the Python extension module too.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

if(KEYFIT_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(KEYFIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The version, generated once from project(): keyfit/version.h.
configure_file(cmake/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/keyfit/version.h @ONLY)

# The layering check fails the build when a file includes a folder against the direction:
# runtime/ <- fit/ <- io/ <- convert/ <- cli/ (cmake/check_layering.cmake).
add_custom_target(keyfit_layering
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_layering.cmake
  COMMENT "Checking that runtime/, fit/, io/, convert/ and cli/ depend one way")

# keyfit::runtime: what an engine embeds to play keys (channels, clips, sampling, playback,
# poses). The C++ standard library only; no exception thrown (built with -fno-exceptions: errors
# are values); no process-wide state. -ffp-contract=off (PUBLIC: also for its headers' inline code
# in the user's build) keeps the results promised bit for bit (ClipSampler against
# Channel::Evaluate) the same under every compiler: GCC's GNU modes and Clang fuse a * b + c into
# an FMA where the CPU has one.
add_library(keyfit_runtime STATIC
  runtime/channel.cc
  runtime/clip.cc
  runtime/playback.cc)
add_dependencies(keyfit_runtime keyfit_layering)
target_include_directories(keyfit_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:include>
  $<INSTALL_INTERFACE:include/keyfit>)
target_compile_options(keyfit_runtime PRIVATE -Wall -Wextra -Wpedantic -fno-exceptions
                       PUBLIC -ffp-contract=off)
if(KEYFIT_PORTABLE)
  target_compile_definitions(keyfit_runtime PUBLIC KEYFIT_PORTABLE)
endif()
set_target_properties(keyfit_runtime PROPERTIES EXPORT_NAME runtime)
add_library(keyfit::runtime ALIAS keyfit_runtime)

if(NOT KEYFIT_COMPONENTS STREQUAL "runtime")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(GLPK REQUIRED)
if(KEYFIT_WITH_CERES)
  find_package(Ceres 2.1 REQUIRED)
endif()

# keyfit_fit (the model beyond the runtime, kinematics and the fitter) knows nothing of files;
# keyfit_io (the formats) builds on it; keyfit_convert (requests and reports) on both.
# keyfit::keyfit is all of them, for users.
set(keyfit_fit_sources
  fit/fitter.cc
  fit/kinematics.cc
  fit/lower_bound.cc
  fit/measure.cc
  fit/samples.cc
  fit/skeleton.cc
  fit/tolerance.cc
  fit/units.cc
  fit/euler_filter.cc
  fit/between_frames.cc
  fit/skeletal_fit.cc
  fit/detail/segment.cc
  fit/detail/segment_fitter.cc
  fit/detail/sincos.cc
  fit/detail/window_solver.cc)
if(KEYFIT_WITH_CERES)
  list(APPEND keyfit_fit_sources fit/detail/ceres_polish.cc)
endif()
add_library(keyfit_fit STATIC ${keyfit_fit_sources})
# std::sqrt without errno (results unchanged: it is correctly rounded either way), so that
# the window solver's four square roots of four rows are one vector instruction.
set_source_files_properties(fit/detail/window_solver.cc PROPERTIES COMPILE_OPTIONS -fno-math-errno)
target_compile_options(keyfit_fit PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(keyfit_fit PUBLIC KEYFIT_HAVE_CERES=$<BOOL:${KEYFIT_WITH_CERES}>)
target_link_libraries(keyfit_fit PRIVATE TBB::tbb GLPK::GLPK PUBLIC keyfit_runtime Eigen3::Eigen)
if(KEYFIT_WITH_CERES)
  target_link_libraries(keyfit_fit PRIVATE Ceres::ceres)
endif()

if(KEYFIT_COMPONENTS STREQUAL "all")

find_package(fmt REQUIRED)
find_package(FastFloat REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of a batch's inputs and outputs
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)  # FBX's compressed arrays
find_package(meshoptimizer REQUIRED)  # glTF's EXT_meshopt_compression
find_package(simdjson REQUIRED)  # reading keyframe files

add_library(keyfit_io STATIC
  io/asf.cc
  io/atomic_file.cc
  io/bvh.cc
  io/c3d.cc
  io/csv.cc
  io/fbx.cc
  io/fbx_write.cc
  io/formats.cc
  io/gltf.cc
  io/keyfile.cc
  io/sampled.cc
  io/text.cc
  io/detail/fbx_document.cc
  io/detail/gltf_document.cc
  io/detail/meshopt.cc)
target_compile_options(keyfit_io PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(keyfit_io
  PUBLIC keyfit_fit
  PRIVATE fmt::fmt FastFloat::fast_float nlohmann_json::nlohmann_json ZLIB::ZLIB
          meshoptimizer::meshoptimizer simdjson::simdjson)

# The HTML report's page, script and curve evaluator, each a file of its own (convert/), embedded
# at build time as string constants.
set(keyfit_html_assets
  ${CMAKE_CURRENT_SOURCE_DIR}/convert/html_report.html
  ${CMAKE_CURRENT_SOURCE_DIR}/convert/html_evaluate.js
  ${CMAKE_CURRENT_SOURCE_DIR}/convert/html_report.js)
set(keyfit_html_header ${CMAKE_CURRENT_BINARY_DIR}/include/keyfit/detail/html_report_assets.h)
add_custom_command(OUTPUT ${keyfit_html_header}
  COMMAND ${CMAKE_COMMAND} -DOUT=${keyfit_html_header}
          "-DINPUTS=kHtmlReportPage=${CMAKE_CURRENT_SOURCE_DIR}/convert/html_report.html|kHtmlReportEvaluate=${CMAKE_CURRENT_SOURCE_DIR}/convert/html_evaluate.js|kHtmlReportScript=${CMAKE_CURRENT_SOURCE_DIR}/convert/html_report.js"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  DEPENDS ${keyfit_html_assets} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  COMMENT "Embedding the HTML report's page and scripts"
  VERBATIM)

# keyfit_convert: the conversion layer between the command and fit/ + io/: what a request
# (inputs, tolerances, options) becomes, the glTF fitting policy, reports.
add_library(keyfit_convert STATIC
  convert/bake.cc
  convert/batch.cc
  convert/fit.cc
  convert/fitted.cc
  convert/options.cc
  convert/formats.cc
  convert/gltf_fit.cc
  convert/html_report.cc
  convert/info.cc
  convert/report.cc
  convert/tolerances.cc
  convert/verify.cc
  ${keyfit_html_header})
target_compile_options(keyfit_convert PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(keyfit_convert
  PUBLIC keyfit_io
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json OpenSSL::Crypto)

add_library(keyfit INTERFACE)
target_link_libraries(keyfit INTERFACE keyfit_runtime keyfit_fit keyfit_io keyfit_convert)
add_library(keyfit::keyfit ALIAS keyfit)

add_executable(keyfit_cli
  cli/main.cc cli/common.cc cli/fit_command.cc cli/bake_command.cc cli/verify_command.cc
  cli/info_command.cc cli/batch_command.cc)
set_target_properties(keyfit_cli PROPERTIES OUTPUT_NAME keyfit)
target_compile_options(keyfit_cli PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(keyfit_cli PRIVATE keyfit CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

if(KEYFIT_FUZZ)
  foreach(reader bvh csv asf amc keyfile gltf c3d fbx)
    string(TOUPPER ${reader} upper)
    add_executable(keyfit_fuzz_${reader} tests/fuzz/fuzz_targets.cc)
    target_compile_definitions(keyfit_fuzz_${reader} PRIVATE KEYFIT_FUZZ_${upper})
    target_link_libraries(keyfit_fuzz_${reader} PRIVATE keyfit)
    target_link_options(keyfit_fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
if(KEYFIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(KEYFIT_PYTHON)
  add_subdirectory(python)
endif()

endif()  # all
endif()  # not runtime alone

if(KEYFIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installed: headers under include/keyfit/ (#include <keyfit/runtime/playback.h>; detail/ headers
# are not installed), the version header, the libraries and, for find_package(keyfit), the
# config that finds their dependencies.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(keyfit_installed keyfit_runtime)
set(keyfit_header_dirs runtime)
if(NOT KEYFIT_COMPONENTS STREQUAL "runtime")
  list(APPEND keyfit_installed keyfit_fit)
  list(APPEND keyfit_header_dirs fit)
  install(FILES cmake/FindGLPK.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keyfit)
endif()
if(KEYFIT_COMPONENTS STREQUAL "all")
  list(APPEND keyfit_installed keyfit keyfit_io keyfit_convert)
  list(APPEND keyfit_header_dirs io convert)
  install(TARGETS keyfit_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS ${keyfit_installed} EXPORT keyfitTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${keyfit_header_dirs} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/keyfit
  FILES_MATCHING PATTERN "*.h" PATTERN "detail" EXCLUDE)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/keyfit/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/keyfit)
install(EXPORT keyfitTargets NAMESPACE keyfit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keyfit)
configure_package_config_file(cmake/keyfitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/keyfitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keyfit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/keyfitConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/keyfitConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/keyfitConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keyfit)
