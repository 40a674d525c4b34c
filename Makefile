# The README's two commands: `make demo` and `make test`.
BUILD      ?= build
SAN_BUILD  ?= build-sanitize
JOBS       ?= $(shell nproc)
CMAKE_ARGS ?=

.PHONY: all deps configure build demo test test-release test-sanitize bench clean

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

# The whole suite, twice: the normal build, then AddressSanitizer + UndefinedBehaviorSanitizer.
test: test-release test-sanitize

bench: build
	@bash scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(SAN_BUILD)
