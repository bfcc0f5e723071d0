# The two commands of the README:
#   make run   installs missing packages, builds, runs the default suite
#   make test  installs missing packages, builds, runs the test suite (ctest)
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
PLANNER ?= expert
SUITE ?= scenarios/suites/default.yaml
OUT ?= runs/default
export SUMO_HOME ?= /usr/share/sumo

.PHONY: deps configure build run test bench clean

deps:
	@scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

run: build
	$(BUILD_DIR)/apps/occloop run $(SUITE) --planner $(PLANNER) -j $(JOBS) --out $(OUT)

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

bench: build
	scripts/bench.sh $(BUILD_DIR)

clean:
	rm -rf $(BUILD_DIR)
