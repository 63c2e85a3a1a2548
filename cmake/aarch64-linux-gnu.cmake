# Cross-compiling for 64-bit ARM with Debian's cross compiler (g++-aarch64-linux-gnu), the arm64
# libraries installed beside the host's by multiarch (libtbb-dev:arm64, libglpk-dev:arm64,
# libgtest-dev:arm64), header-only Eigen from the host; tests run under qemu-user
# (qemu-aarch64, which finds the arm64 loader and libraries where multiarch put them).
#   cmake -S . -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake \
#     -DKEYFIT_COMPONENTS=core -DKEYFIT_WITH_CERES=OFF
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64)
