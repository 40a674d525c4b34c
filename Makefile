# The README's two commands: `make demo` and `make test`.
BUILD      ?= build
SAN_BUILD  ?= build-sanitize
FUZZ_BUILD ?= build-fuzz
# Seconds each fuzz target runs in `make fuzz`; the smoke in `make test` runs each for 4 s.
FUZZ_SECONDS ?= 180
JOBS       ?= $(shell nproc)
CMAKE_ARGS ?=

.PHONY: all deps configure build demo test test-release test-sanitize test-fuzz fuzz fuzz-build bench clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_ARGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

# The main job: the best end-to-end run the project has, on the embedded default scene.
demo: build
	@bash scripts/demo.sh $(BUILD)/bin/tofarm

test-release: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 600

test-sanitize: deps
	@# -O1 without debug info: the sanitizers see everything, and it builds about twice as fast
	@# as RelWithDebInfo on a 2-core machine. No Python module: an ASan-built extension cannot
	@# load into the uninstrumented python3.
	@cmake -S . -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG=-O1 \
	  -DTOFARM_SANITIZE=ON -DTOFARM_BUILD_BENCH=OFF -DTOFARM_BUILD_PYTHON=OFF $(CMAKE_ARGS) >/dev/null
	@cmake --build $(SAN_BUILD) -j $(JOBS)
	@cd $(SAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS) --timeout 900

# The libFuzzer targets of fuzz/ (docs/fuzzing.md), built with Debian's clang, ASan and UBSan.
fuzz-build: deps
	@cmake -S . -B $(FUZZ_BUILD) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
	  -DCMAKE_CXX_FLAGS_DEBUG=-O1 -DTOFARM_FUZZ=ON -DTOFARM_BUILD_TESTS=OFF \
	  -DTOFARM_BUILD_BENCH=OFF -DTOFARM_BUILD_PYTHON=OFF $(CMAKE_ARGS) >/dev/null
	@cmake --build $(FUZZ_BUILD) --target fuzzers -j $(JOBS)

# Each fuzz target for FUZZ_SECONDS, with its executions, coverage and any crash reported.
fuzz: fuzz-build
	@bash scripts/fuzz.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

# A few seconds of each fuzz target, so that a broken one fails the suite.
test-fuzz: fuzz-build
	@cd $(FUZZ_BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 120

# The whole suite: the normal build, AddressSanitizer + UndefinedBehaviorSanitizer, the fuzz smoke.
test: test-release test-sanitize test-fuzz

bench: build
	@bash scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(SAN_BUILD) $(FUZZ_BUILD)
