# Two commands for a fresh Debian 12 machine (see README):
#   make demo   installs missing Debian packages, builds Release and the studio, runs the paper's scenarios into results/
#   make test   same set-up, then the whole test suite, the studio's browser tests included
BUILD ?= build
WEB_BUILD ?= build-web
JOBS ?= 2
# Debian's emscripten finds its acorn module here when node is not Debian's own.
EMSDK_ENV = NODE_PATH=/usr/share/nodejs

.PHONY: deps build web demo test web-test sanitize-test fuzz ci bench clean

deps:
	bash tools/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

# The studio (web/): the library in WebAssembly, one page, $(WEB_BUILD)/studio/index.html.
web: deps
	$(EMSDK_ENV) emcmake cmake -S . -B $(WEB_BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	$(EMSDK_ENV) cmake --build $(WEB_BUILD) -j $(JOBS)

demo: build web
	STUDIO_PAGE=$(WEB_BUILD)/studio/index.html bash tools/run-paper.sh $(BUILD)/trackride results

test: build web
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	$(MAKE) web-test

# The studio in headless chromium against the CLI (tests/studio_test.mjs); the
# screenshot is the README's (docs/studio.png, copied by hand when the page changes).
web-test:
	bash tests/studio_test.sh $(WEB_BUILD)/studio/index.html $(BUILD)/trackride . $(WEB_BUILD)/studio/screenshot.png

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
	rm -rf $(BUILD) $(WEB_BUILD) build-asan build-fuzz results
