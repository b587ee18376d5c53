# vdb_photon — convenience targets around CMake (the build itself lives in CMakeLists.txt).
#
#   make demo      install deps, build (Release) and render the cloud sample to out/demo.exr + .png
#   make test      what CI runs: deps, build, ctest (sanitize and fuzz are run by hand for now)
#   make ctest     deps, build and the test suite with ctest (the quick part of `make test`)
#   make sanitize  the whole test suite built with AddressSanitizer + UBSan (gcc, build-asan/)
#   make fuzz      libFuzzer targets built with clang + ASan + UBSan (build-fuzz/), each run for
#                  FUZZ_SECONDS (default 60); fails on any crash or sanitizer report
#   make build     configure (once) and build into build/
#   make deps      install missing Debian packages (fast no-op when all are present)
#   make clean     remove build/, build-asan/, build-fuzz/ and out/
# See docs/robustness.md for the sanitizer and fuzzing set-up.

BUILD_DIR    ?= build
BUILD_TYPE   ?= Release
JOBS         ?= 2
ASAN_DIR     ?= build-asan
FUZZ_DIR     ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_CXX     ?= clang++-14
FUZZ_CC      ?= clang-14

# -O1 keeps the sanitizer builds usable. UBSan findings stay recoverable at compile time so that
# suppressions work; halt_on_error makes every other finding fatal.
SANITIZE_FLAGS := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined
# Library false positives and library leaks on damaged input: tests/fuzz/{ubsan,lsan}.supp.
SANITIZE_ENV   := ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 \
                  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/fuzz/lsan.supp \
                  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$(CURDIR)/tests/fuzz/ubsan.supp

.PHONY: all deps configure build demo test ctest sanitize fuzz clean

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

# Under ASan the read sandbox execs a fresh child instead of forking (see docs/robustness.md):
# the forked child used to deadlock on ASan's allocator lock.
# sanitize and fuzz are not part of `test` yet: together they add an estimated 20-25 min on 2 cores
# (ASan build 12-15 min, ASan suite 3 min, fuzz build 4.5 min + 2 x 60 s), which would push CI past
# the 30-minute budget, and no clean-clone run of them has been timed. Run them by hand.
test: ctest

# The whole suite under ASan + UBSan. Debug (assertions on) at -O1; tools are not needed.
# Configured on every run (a no-op when nothing changed) so flag changes here take effect.
sanitize: deps
	cmake -S . -B $(ASAN_DIR) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g" \
	    -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS)" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
	    -DVDB_PHOTON_BUILD_TOOLS=OFF
	cmake --build $(ASAN_DIR) -j$(JOBS)
	$(SANITIZE_ENV) ctest --test-dir $(ASAN_DIR) --output-on-failure -j$(JOBS)

# libFuzzer targets: the core library with coverage + ASan + UBSan, then tests/fuzz/run.sh.
fuzz: deps
	CXX=$(FUZZ_CXX) CC=$(FUZZ_CC) cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=Debug \
	    -DCMAKE_CXX_FLAGS_DEBUG="-g" \
	    -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS) -fsanitize=fuzzer-no-link" \
	    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
	    -DVDB_PHOTON_BUILD_TESTS=OFF -DVDB_PHOTON_BUILD_TOOLS=OFF -DVDB_PHOTON_BUILD_FUZZERS=ON
	cmake --build $(FUZZ_DIR) -j$(JOBS) --target fuzz_scene fuzz_vdb
	$(SANITIZE_ENV) tests/fuzz/run.sh $(FUZZ_DIR) $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR) $(FUZZ_DIR) out
