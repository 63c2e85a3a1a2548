find_package(benchmark REQUIRED)
add_executable(keyfit_bench
  channel_bench.cc
  fit_bench.cc
  io_bench.cc
  kinematics_bench.cc)
find_package(TBB REQUIRED)
target_link_libraries(keyfit_bench PRIVATE keyfit benchmark::benchmark benchmark::benchmark_main
  TBB::tbb)
target_compile_definitions(keyfit_bench PRIVATE
  KEYFIT_MOCAP="${PROJECT_SOURCE_DIR}/../shared/mocap"
  KEYFIT_TESTDATA="${PROJECT_SOURCE_DIR}/testdata")

# Lab tool (not a benchmark): keyfit's spans against both lower bounds (docs/performance.md).
add_executable(keyfit_bound_split bound_split.cc)
target_link_libraries(keyfit_bound_split PRIVATE keyfit)
