cmake_minimum_required(VERSION 3.20)
project(keyfit VERSION 0.1.0 LANGUAGES CXX)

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

if(KEYFIT_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(KEYFIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Ceres 2.1 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(FastFloat REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)

# Two libraries, one way: keyfit_fit (the model, evaluation and the fitter) knows nothing of files;
# keyfit_io (the formats) builds on it. keyfit::keyfit is both, for users. The layering check
# fails the build when a file in fit/ includes io/ or cli/, or one in io/ includes cli/.
add_custom_target(keyfit_layering
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_layering.cmake
  COMMENT "Checking that fit/ and io/ depend one way")

add_library(keyfit_fit STATIC
  fit/channel.cc
  fit/clip.cc
  fit/fitter.cc
  fit/kinematics.cc
  fit/lower_bound.cc
  fit/measure.cc
  fit/playback.cc
  fit/samples.cc
  fit/skeleton.cc
  fit/tolerance.cc
  fit/units.cc
  fit/euler_filter.cc
  fit/skeletal_fit.cc
  fit/detail/ceres_polish.cc
  fit/detail/segment.cc
  fit/detail/segment_fitter.cc
  fit/detail/sincos.cc
  fit/detail/window_solver.cc)
add_dependencies(keyfit_fit keyfit_layering)
target_include_directories(keyfit_fit PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/keyfit>)
target_compile_options(keyfit_fit PRIVATE -Wall -Wextra -Wpedantic)
find_library(KEYFIT_GLPK glpk REQUIRED)
target_link_libraries(keyfit_fit PRIVATE Ceres::ceres TBB::tbb ${KEYFIT_GLPK} PUBLIC Eigen3::Eigen)

add_library(keyfit_io STATIC
  io/asf.cc
  io/atomic_file.cc
  io/bvh.cc
  io/c3d.cc
  io/csv.cc
  io/gltf.cc
  io/keyfile.cc
  io/sampled.cc
  io/text.cc
  io/detail/gltf_document.cc)
target_compile_options(keyfit_io PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(keyfit_io
  PUBLIC keyfit_fit
  PRIVATE fmt::fmt FastFloat::fast_float nlohmann_json::nlohmann_json)

# keyfit_convert: the conversion layer between the command and fit/ + io/: what a request
# (inputs, tolerances, options) becomes, the glTF fitting policy, reports.
add_library(keyfit_convert STATIC
  convert/fit.cc
  convert/formats.cc
  convert/gltf_fit.cc
  convert/html_report.cc
  convert/report.cc
  convert/tolerances.cc
  convert/verify.cc)
target_compile_options(keyfit_convert PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(keyfit_convert
  PUBLIC keyfit_io
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json)

add_library(keyfit INTERFACE)
target_link_libraries(keyfit INTERFACE keyfit_fit keyfit_io keyfit_convert)
add_library(keyfit::keyfit ALIAS keyfit)

add_executable(keyfit_cli
  cli/main.cc cli/common.cc cli/fit_command.cc cli/bake_command.cc cli/verify_command.cc
  cli/info_command.cc)
set_target_properties(keyfit_cli PROPERTIES OUTPUT_NAME keyfit)
target_compile_options(keyfit_cli PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(keyfit_cli PRIVATE keyfit CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

if(KEYFIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KEYFIT_FUZZ)
  foreach(reader bvh csv asf amc keyfile gltf c3d)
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

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS keyfit keyfit_fit keyfit_io keyfit_convert EXPORT keyfitTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS keyfit_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY fit io convert DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/keyfit
  FILES_MATCHING PATTERN "*.h")
install(EXPORT keyfitTargets NAMESPACE keyfit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keyfit)
configure_package_config_file(cmake/keyfitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/keyfitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keyfit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/keyfitConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/keyfitConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/keyfitConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/keyfit)
