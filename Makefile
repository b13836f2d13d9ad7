# omnimerge: two commands for a newcomer.
#   make run    installs missing Debian packages, builds, runs the main job
#   make test   installs missing Debian packages, builds, runs every test
# Options: SAN=1 (AddressSanitizer + UBSan build in build-san/), JOBS=N,
#          BUILD_TYPE=Release|RelWithDebInfo|Debug.

SAN ?= 0
JOBS ?= $(shell nproc)
BUILD_TYPE ?= Release

ifeq ($(SAN),1)
BUILD_DIR := build-san
CMAKE_FLAGS := -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOMNIMERGE_SANITIZE=ON
else
BUILD_DIR := build
CMAKE_FLAGS := -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)
endif

OMNIMERGE := $(BUILD_DIR)/bin/omnimerge

.PHONY: all deps configure build test run bench clean

all: build

deps:
	@scripts/install-deps

$(BUILD_DIR)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS)

configure: deps $(BUILD_DIR)/CMakeCache.txt

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS) --timeout 900

run: build
	$(OMNIMERGE) demo --out out/demo

bench: build
	$(OMNIMERGE) --help >/dev/null
	@for b in $(BUILD_DIR)/bench/*_bench; do [ -x "$$b" ] && "$$b" || true; done

clean:
	rm -rf build build-san out
