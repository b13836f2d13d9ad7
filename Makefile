# omnimerge: two commands for a newcomer.
#   make run    installs missing Debian packages, builds, runs the main job
#   make test   installs missing Debian packages, builds, runs every test
# Options: SAN=1 (AddressSanitizer + UBSan build in build-san/), JOBS=N,
#          BUILD_TYPE=Release|RelWithDebInfo|Debug.

SAN ?= 0
JOBS ?= $(shell nproc)
BUILD_TYPE ?= Release

ifeq ($(SAN),1)
# Sanitizer build: only the unit tests labelled "san" (robot, config, nav, hw).
BUILD_DIR := build-san
CMAKE_FLAGS := -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOMNIMERGE_SANITIZE=ON
BUILD_TARGET := --target san_tests
CTEST_FLAGS := -L san
else
BUILD_DIR := build
CMAKE_FLAGS := -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)
BUILD_TARGET :=
CTEST_FLAGS :=
endif

OMNIMERGE := $(BUILD_DIR)/bin/omnimerge

# ccache (when installed) shares objects between clones of the tree.
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1

.PHONY: all deps configure build test run bench clean

all: build

deps:
	@scripts/install-deps

$(BUILD_DIR)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS)

configure: deps $(BUILD_DIR)/CMakeCache.txt

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS) $(BUILD_TARGET)

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS) --timeout 900 --no-tests=error $(CTEST_FLAGS)

run: build
	$(OMNIMERGE) run scenarios/seed000-exp3.yaml --out out/seed000-exp3

bench: build
	$(OMNIMERGE) --help >/dev/null
	@for b in $(BUILD_DIR)/bench/*_bench; do [ -x "$$b" ] && "$$b" || true; done

clean:
	rm -rf build build-san out

# libFuzzer over the SCIP and P2OS parsers (hw/fuzz/), in build-fuzz/ with clang.
# FUZZ_SECONDS per target (default 120). Seeds: hw/fuzz/corpus/; new inputs go to
# build-fuzz/corpus/; crashes are written to build-fuzz/ and fail the target.
FUZZ_SECONDS ?= 120
.PHONY: fuzz
fuzz:
	@command -v clang++ >/dev/null || { echo "clang++ missing: installing clang"; sudo apt-get install -y clang libclang-rt-14-dev || apt-get install -y clang libclang-rt-14-dev; }
	@test -f build-fuzz/CMakeCache.txt || CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DOMNIMERGE_FUZZ=ON "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
	cmake --build build-fuzz -j $(JOBS) --target hw_fuzz_scip hw_fuzz_p2os
	@for t in scip p2os; do mkdir -p build-fuzz/corpus/$$t; \
	  (cd build-fuzz && ./hw/hw_fuzz_$$t corpus/$$t ../hw/fuzz/corpus/$$t -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1) || exit 1; done
