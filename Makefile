# vdb_photon — convenience targets around CMake (the build itself lives in CMakeLists.txt).
#
#   make demo   install deps, build (Release) and render the cloud sample to out/demo.exr + .png
#   make test   install deps, build and run the test suite with ctest
#   make build  configure (once) and build into build/
#   make deps   install missing Debian packages (fast no-op when all are present)
#   make clean  remove build/ and out/

BUILD_DIR  ?= build
BUILD_TYPE ?= Release
JOBS       ?= 2

.PHONY: all deps configure build demo test clean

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

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

clean:
	rm -rf $(BUILD_DIR) out
