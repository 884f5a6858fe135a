# Two commands for a fresh Debian 12 machine (see README):
#   make demo   installs missing Debian packages, builds Release, runs the paper's scenarios into results/
#   make test   same set-up, then the whole test suite
BUILD ?= build
JOBS ?= 2

.PHONY: deps build demo test bench clean

deps:
	bash tools/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	bash tools/run-paper.sh $(BUILD)/trackride results

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	$(BUILD)/trackride_bench

clean:
	rm -rf $(BUILD) results
