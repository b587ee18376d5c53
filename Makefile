# vdb_photon — convenience targets around CMake (the build itself lives in CMakeLists.txt).
#
#   make demo      install deps, build (Release) and render the cloud sample to out/demo.exr + .png
#   make test      what CI runs: ctest, deb-test, slurm-test, then sanitize, then fuzz
#   make ctest     deps, build and the test suite with ctest (the quick part of `make test`)
#   make deb-test  cpack -G DEB into build/package/ and check the package (tests/install/deb_test.sh)
#   make slurm-test  a one-node Slurm on localhost (installs slurm-wlm and munge when missing) and a
#                  4-frame job through pipeline/vdbp-farm (pipeline/ci/slurm_test.sh; docs/farm-slurm.md)
#   make sanitize  the whole test suite built by clang with AddressSanitizer + UBSan (build-san/)
#   make fuzz      the libFuzzer targets of the same build, each run for FUZZ_SECONDS
#                  (default 30); fails on any crash or sanitizer report
#   make build     configure (once) and build into build/
#   make deps      install missing Debian packages (fast no-op when all are present)
#   make clean     remove build/, build-san/ and out/
# See docs/robustness.md for the sanitizer and fuzzing set-up.

BUILD_DIR    ?= build
BUILD_TYPE   ?= Release
JOBS         ?= 2
SAN_DIR      ?= build-san
FUZZ_SECONDS ?= 30
SAN_CXX      ?= clang++-14
SAN_CC       ?= clang-14

# -O1 keeps the sanitizer builds usable. UBSan findings stay recoverable at compile time so that
# suppressions work; halt_on_error makes every other finding fatal. (-gline-tables-only instead
# of -g compiled only a few % faster, src/compare/grid_diff.cpp 32.2 → 31.0 s, and the ASan
# suite ran 392 s instead of 223 s, PhaseHG's chi-square 11.5–13.8 s instead of 6.7 s; so -g.)
SANITIZE_FLAGS := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined
# Library false positives and library leaks on damaged input: tests/fuzz/{ubsan,lsan}.supp.
SANITIZE_ENV   := ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 \
                  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/fuzz/lsan.supp \
                  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$(CURDIR)/tests/fuzz/ubsan.supp

.PHONY: all deps configure build demo test ctest deb-test slurm-test sanitize-build sanitize fuzz clean

all: build

deps:
	./scripts/install-deps.sh

# Configure only when there is no cache yet; cmake re-runs itself when CMakeLists change.
configure: deps
	@test -f $(BUILD_DIR)/CMakeCache.txt || \
	  cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)

build: configure
	cmake --build $(BUILD_DIR) -j$(JOBS)

demo: build
	mkdir -p out
	$(BUILD_DIR)/vdb_photon render vdb_samples/cloud.json -o out/demo.exr --preview out/demo.png

ctest: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

# One sanitizer build serves both the suite and the fuzzers: clang-14 with ASan + UBSan, the code
# also instrumented for libFuzzer's coverage (fuzzer-no-link; the test binary links ASan's
# default coverage hooks). Debug (assertions on) at -O1; the tools are not needed.
test: ctest deb-test slurm-test sanitize fuzz

# The Debian package: built, its Depends listed by dpkg-deb -I and checked, its binary run.
deb-test: build
	tests/install/deb_test.sh $(BUILD_DIR) .

# Slurm end to end: daemons on localhost under a temporary folder, always stopped; hard timeout.
slurm-test: build
	pipeline/ci/slurm_test.sh $(BUILD_DIR)

# Configured on every run (a no-op when nothing changed) so flag changes here take effect.
sanitize-build: deps
	CXX=$(SAN_CXX) CC=$(SAN_CC) cmake -S . -B $(SAN_DIR) -DCMAKE_BUILD_TYPE=Debug \
	    -DCMAKE_CXX_FLAGS_DEBUG="-g" -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS) -fsanitize=fuzzer-no-link" \
	    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
	    -DVDB_PHOTON_BUILD_TOOLS=OFF -DVDB_PHOTON_BUILD_FUZZERS=ON
	cmake --build $(SAN_DIR) -j$(JOBS)

# The whole suite under ASan + UBSan.
sanitize: sanitize-build
	$(SANITIZE_ENV) ctest --test-dir $(SAN_DIR) --output-on-failure -j$(JOBS)

# libFuzzer targets, each for FUZZ_SECONDS (tests/fuzz/run.sh).
fuzz: sanitize-build
	$(SANITIZE_ENV) tests/fuzz/run.sh $(SAN_DIR) $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD_DIR) $(SAN_DIR) out
