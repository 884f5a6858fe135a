# Two commands for a fresh Debian 12 machine (see README):
#   make demo   installs missing Debian packages, builds Release, runs the paper's scenarios into results/
#   make test   same set-up, then the whole test suite
BUILD ?= build
JOBS ?= 2

.PHONY: deps build demo test sanitize-test fuzz ci bench clean

deps:
	bash tools/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	bash tools/run-paper.sh $(BUILD)/trackride results

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The whole suite again under AddressSanitizer + UBSan (gcc), in build-asan.
sanitize-test: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRACKRIDE_SANITIZE=ON
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j $(JOBS)

# libFuzzer targets (clang), FUZZ_SECONDS each (tools/fuzz.sh).
FUZZ_SECONDS ?= 60
fuzz: deps
	bash tools/fuzz.sh $(FUZZ_SECONDS)

# What CI runs: the tests, the sanitizer build, and a bounded fuzzing run.
ci: test sanitize-test fuzz

bench: build
	$(BUILD)/trackride_bench

clean:
	rm -rf $(BUILD) build-asan build-fuzz results
