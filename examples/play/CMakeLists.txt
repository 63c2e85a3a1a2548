# An engine's view of keyfit: play a keyframe file's clip with keyfit::runtime alone (the C++
# standard library; no Ceres, TBB, GLPK, fmt or JSON library from keyfit). The file is read by
# this program's own loader (nlohmann_json here, as an engine has its own).
cmake_minimum_required(VERSION 3.20)
project(keyfit_play LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(keyfit REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
add_executable(play play.cc)
target_compile_options(play PRIVATE -fno-exceptions)
target_link_libraries(play PRIVATE keyfit::runtime nlohmann_json::nlohmann_json)
