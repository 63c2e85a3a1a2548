# keyfit: one command to set up, build and run.
#   make demo           install what is missing, build Release, fit/bake/verify the example clip
#   make test           install what is missing, build, run every test (ctest), then install the
#                       package and build examples/ against it (examples/check_install.sh)
#   make test-sanitize  the same in a clang build under AddressSanitizer and UBSan (but the
#                       comparison with the Python lower bound, a check of numbers run by make test)
#   make python         the Python package (import keyfit), installed for the user (Debian's
#                       python3 reads ~/.local); PYTHON_SITE=DIR installs it there instead
#   make test-clients   keyfit's output checked by real clients (glTF-Validator, three.js, Blender,
#                       Chromium), installed when missing
#   make test-cluster   keyfit batch as a Slurm job array on a one-node cluster (slurm-wlm, munge)
#   make test-portable  everything built by clang too (tests, and the same files as g++'s); the
#                       runtime and fitter core in plain C++17 (KEYFIT_PORTABLE) and cross-built
#                       for aarch64, their tests run under qemu-user
#   make fuzz           each reader's libFuzzer harness for FUZZ_SECONDS (clang-14, installed when missing)
#   make bench          the benchmarks (Release)
#   make format         apply .clang-format to every C++ file; make format-check only checks

BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DEBIAN_PACKAGES = cmake g++ make pkg-config libceres-dev libglpk-dev libeigen3-dev libcli11-dev libgtest-dev \
  libbenchmark-dev nlohmann-json3-dev libfmt-dev libfast-float-dev libtbb-dev libssl-dev zlib1g-dev libmeshoptimizer-dev libsimdjson-dev gltfpack python3-numpy \
  python3-scipy python3-dev pybind11-dev python3-pybind11 python3-pytest python3-matplotlib
SUDO = $(shell [ "$$(id -u)" = 0 ] || echo sudo)
DEMO = out/demo

.PHONY: deps configure build test python test-cluster test-sanitize test-clients test-install test-portable fuzz demo \
  bench format format-check clean

deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	examples/check_install.sh $(BUILD)
	@$(MAKE) --no-print-directory python PYTHON_SITE=$(CURDIR)/$(BUILD)/python-site >/dev/null
	cd / && PYTHONPATH=$(CURDIR)/$(BUILD)/python-site $(PYTHON) -c \
	  "import keyfit; print('ok   make python installs keyfit', keyfit.__version__)"

# The Python package, from the build, into the user's site-packages (or PYTHON_SITE): no pip,
# nothing downloaded. For a virtual environment made with --system-site-packages (for Debian's
# numpy), PYTHON_SITE is its site-packages.
PYTHON ?= /usr/bin/python3
python: build
	@test -f $(BUILD)/python/keyfit/__init__.py || { echo "no Python package was built (see cmake's output)"; exit 1; }
	@site="$${PYTHON_SITE:-$$($(PYTHON) -m site --user-site)}"; \
	  rm -rf "$$site/keyfit" && mkdir -p "$$site/keyfit" && \
	  cp $(BUILD)/python/keyfit/__init__.py $(BUILD)/python/keyfit/_keyfit.pyi \
	    $(BUILD)/python/keyfit/py.typed $(BUILD)/python/keyfit/_keyfit*.so "$$site/keyfit/" && \
	  echo "keyfit installed in $$site/keyfit"

# ASan and UBSan in a clang 14 build, which is also make test-portable's clang build (it reuses
# this one when it is there): CI compiles the project with clang once, and g++ once (make test).
test-sanitize: deps
	@$(MAKE) --no-print-directory deps DEBIAN_PACKAGES="clang-14 libclang-rt-14-dev"
	CC=clang-14 CXX=clang++-14 cmake -S . -B $(BUILD)-clang -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DKEYFIT_SANITIZE=ON -DKEYFIT_BUILD_BENCH=OFF -DKEYFIT_PYTHON=OFF
	cmake --build $(BUILD)-clang -j $(JOBS)
	cd $(BUILD)-clang && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -E lower_bound_equals_lower_bound_py

# The clients: Debian's Blender 3.4 (headless, -b), without its recommends.
test-clients: build
	@$(MAKE) --no-print-directory deps DEBIAN_PACKAGES="blender chromium"
	tests/clients/run.sh $(BUILD)

# A one-node Slurm cluster on this machine (Debian's slurm-wlm and munge, daemons started and
# stopped by the test) runs keyfit batch as a job array; merged, it equals a one-machine run.
test-cluster: build
	@$(MAKE) --no-print-directory deps DEBIAN_PACKAGES="slurm-wlm munge"
	tests/cluster/run.sh $(BUILD)/keyfit $(BUILD)/cluster

# clang 14, the aarch64 cross compiler, qemu-user and the arm64 libraries the fitter core needs
# (multiarch; Ceres cannot be installed for two architectures at once, so the cross build has no
# step 5: KEYFIT_WITH_CERES=OFF).
PORTABLE_PACKAGES = clang-14 g++-aarch64-linux-gnu qemu-user libtbb-dev:arm64 libglpk-dev:arm64 \
  libgtest-dev:arm64
test-portable: build
	@dpkg --print-foreign-architectures | grep -qx arm64 || \
	  { $(SUDO) dpkg --add-architecture arm64 && $(SUDO) apt-get update -qq; }
	@$(MAKE) --no-print-directory deps DEBIAN_PACKAGES="$(PORTABLE_PACKAGES)"
	@test -f $(BUILD)-clang/CMakeCache.txt || { CC=clang-14 CXX=clang++-14 cmake -S . -B $(BUILD)-clang \
	  -DCMAKE_BUILD_TYPE=Release -DKEYFIT_BUILD_BENCH=OFF -DKEYFIT_PYTHON=OFF; }
	cmake --build $(BUILD)-clang -j $(JOBS)
	@if grep -qx 'KEYFIT_SANITIZE:BOOL=ON' $(BUILD)-clang/CMakeCache.txt; then \
	  echo "the clang build is make test-sanitize's: its tests run there, under ASan and UBSan"; \
	else cd $(BUILD)-clang && ctest --output-on-failure -j $(JOBS) -E lower_bound_equals_lower_bound_py; fi
	tests/portable/same_output.sh $(BUILD) $(BUILD)-clang
	cmake -S . -B $(BUILD)-plain -DCMAKE_BUILD_TYPE=Release -DKEYFIT_COMPONENTS=core \
	  -DKEYFIT_PORTABLE=ON
	cmake --build $(BUILD)-plain -j $(JOBS)
	cd $(BUILD)-plain && ctest --output-on-failure -j $(JOBS)
	cmake -S . -B $(BUILD)-aarch64 -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake -DKEYFIT_COMPONENTS=core \
	  -DKEYFIT_WITH_CERES=OFF
	cmake --build $(BUILD)-aarch64 -j $(JOBS)
	cd $(BUILD)-aarch64 && ctest --output-on-failure -j $(JOBS)

FUZZ_SECONDS ?= 60
fuzz: deps
	@$(MAKE) --no-print-directory deps DEBIAN_PACKAGES="clang-14 libclang-rt-14-dev"
	CC=clang-14 CXX=clang++-14 cmake -S . -B $(BUILD)-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DKEYFIT_FUZZ=ON -DKEYFIT_BUILD_TESTS=OFF -DKEYFIT_BUILD_BENCH=OFF -DKEYFIT_PYTHON=OFF
	cmake --build $(BUILD)-fuzz -j $(JOBS) --target keyfit_fuzz_bvh keyfit_fuzz_csv \
	  keyfit_fuzz_asf keyfit_fuzz_amc keyfit_fuzz_keyfile keyfit_fuzz_gltf keyfit_fuzz_c3d keyfit_fuzz_fbx
	tests/fuzz/run.sh $(BUILD)-fuzz $(FUZZ_SECONDS)

demo: build
	@mkdir -p $(DEMO)
	$(BUILD)/keyfit info testdata/walk.bvh
	$(BUILD)/keyfit fit testdata/walk.bvh -o $(DEMO)/walk.keys.json --report $(DEMO)/walk.report.json
	$(BUILD)/keyfit bake $(DEMO)/walk.keys.json -o $(DEMO)/walk.baked.bvh
	$(BUILD)/keyfit verify testdata/walk.bvh $(DEMO)/walk.keys.json
	$(BUILD)/keyfit verify $(DEMO)/walk.baked.bvh $(DEMO)/walk.keys.json \
	  --rotation-tolerance 1e-5 --position-tolerance 1e-5
	$(BUILD)/keyfit fit testdata/walk.bvh -o $(DEMO)/walk.glb --world-tolerance 1mm
	$(BUILD)/keyfit verify testdata/walk.bvh $(DEMO)/walk.glb --world-tolerance 1mm
	@echo "demo: keyframes in $(DEMO)/walk.keys.json, baked BVH in $(DEMO)/walk.baked.bvh, glTF in $(DEMO)/walk.glb"

bench: build
	$(BUILD)/bench/keyfit_bench

format:
	@command -v clang-format >/dev/null || $(MAKE) deps DEBIAN_PACKAGES=clang-format
	git ls-files '*.cc' '*.h' | xargs clang-format -i

format-check:
	@command -v clang-format >/dev/null || $(MAKE) deps DEBIAN_PACKAGES=clang-format
	git ls-files '*.cc' '*.h' | xargs clang-format --dry-run -Werror

clean:
	rm -rf $(BUILD) $(BUILD)-fuzz $(BUILD)-clang $(BUILD)-plain $(BUILD)-aarch64 out
