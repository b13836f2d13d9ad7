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

# libFuzzer over every <layer>/fuzz/<name>_fuzz.cc (the SCIP and P2OS parsers, the run
# log and CARMEN readers, the trajectory readers, scan preparation and PSM, the EKF SLAM
# and pose graph, saved maps, world, scenario and hardware files; docs/architecture.md), in build-fuzz/
# with clang. FUZZ_SECONDS per target (default 120); FUZZ=name runs one.
# Seeds: <layer>/fuzz/corpus/<name>/; new inputs go to build-fuzz/corpus/<name>/;
# crashes are written to build-fuzz/ and fail the target. MERGE=1 then merges the
# inputs that reach new coverage into <layer>/fuzz/corpus/<name>/ (make test replays it).
FUZZ_SECONDS ?= 120
# Inputs up to 4 KiB from the start (a SLAM stream needs hundreds of bytes to reach its
# matches); no input may ask for more than 256 MB at once (a count a file cannot hold).
FUZZ_FLAGS ?= -max_len=4096 -len_control=0 -malloc_limit_mb=256
FUZZERS := $(if $(FUZZ),$(wildcard */fuzz/$(FUZZ)_fuzz.cc),$(wildcard */fuzz/*_fuzz.cc))
.PHONY: fuzz
fuzz:
	@command -v clang++ >/dev/null || { echo "clang++ missing: installing clang"; sudo apt-get install -y clang libclang-rt-14-dev || apt-get install -y clang libclang-rt-14-dev; }
	@test -n "$(FUZZERS)" || { echo "no fuzz target named '$(FUZZ)' (*/fuzz/$(FUZZ)_fuzz.cc)"; exit 1; }
	CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DOMNIMERGE_FUZZ=ON "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
	cmake --build build-fuzz -j $(JOBS) --target $(foreach f,$(FUZZERS),$(firstword $(subst /, ,$(f)))_fuzz_$(notdir $(f:_fuzz.cc=)))
	@for f in $(FUZZERS); do layer=$${f%%/*}; name=$$(basename $$f _fuzz.cc); \
	  mkdir -p build-fuzz/corpus/$$name; seeds=$$layer/fuzz/corpus/$$name; test -d $$seeds || seeds=; \
	  echo "== $${layer}_fuzz_$$name, $(FUZZ_SECONDS) s"; \
	  (cd build-fuzz && ./$$layer/$${layer}_fuzz_$$name corpus/$$name $${seeds:+../$$seeds} -max_total_time=$(FUZZ_SECONDS) $(FUZZ_FLAGS) -print_final_stats=1) || exit 1; \
	  if [ "$(MERGE)" = 1 ]; then mkdir -p $$layer/fuzz/corpus/$$name; \
	    (cd build-fuzz && ./$$layer/$${layer}_fuzz_$$name -merge=1 $(FUZZ_FLAGS) ../$$layer/fuzz/corpus/$$name corpus/$$name) || exit 1; fi; done
