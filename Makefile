# The two commands of the README:
#   make run   installs missing packages, builds, runs the default suite: the
#              shipped PreWorld-small behind the safety gate, printed beside
#              the expert's reference run (make run PLANNER=idm+gate: a planner
#              instead; MODEL=preworld:CKPT: another model)
#   make test  installs missing packages, builds, runs the test suite (ctest)
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
PLANNER ?=
MODEL ?= preworld:models/preworld-small/preworld-small.ckpt
SUITE ?= scenarios/suites/default.yaml
OUT ?= runs/default
export SUMO_HOME ?= /usr/share/sumo

.PHONY: deps configure build run test bench fuzz test-sanitize test-tsan clean

deps:
	@scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

ifneq ($(PLANNER),)
run: build
	$(BUILD_DIR)/apps/occloop run $(SUITE) --planner $(PLANNER) -j $(JOBS) --out $(OUT)
else
run: build
	$(BUILD_DIR)/apps/occloop run $(SUITE) --planner expert -j $(JOBS) --out $(OUT)-expert >/dev/null
	$(BUILD_DIR)/apps/occloop run $(SUITE) --model $(MODEL) -j $(JOBS) --out $(OUT) --reference $(OUT)-expert/summary.json
endif

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

bench: build
	scripts/bench.sh $(BUILD_DIR)

# libFuzzer over the parsers, FUZZ_SECONDS (600) per target (tests/fuzz/README.md).
fuzz: deps
	scripts/fuzz.sh

# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (build-asan/), and the threaded tests under ThreadSanitizer (build-tsan/).
test-sanitize: deps
	scripts/sanitize.sh address

test-tsan: deps
	scripts/sanitize.sh thread

clean:
	rm -rf $(BUILD_DIR)
