# A tool's view of keyfit: fit a file as `keyfit fit` does, with keyfit::keyfit.
cmake_minimum_required(VERSION 3.20)
project(keyfit_fit_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(keyfit REQUIRED)
add_executable(fit_file fit_file.cc)
target_link_libraries(fit_file PRIVATE keyfit::keyfit)
