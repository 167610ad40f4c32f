# slfkit: the two set-up commands (README) and friends. Each target installs the Debian packages
# it needs first (scripts/install-deps.sh is idempotent).
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
QUALITY ?= default
CTEST_FLAGS ?=
# make test SANITIZE=1: the whole suite built with ASan + UBSan at -O1 in build-asan/ (README,
# "Hardening"), without the mpi label. Address errors and undefined behaviour abort; leak checking
# is off: Mesa's llvmpipe leaves allocations at exit that LeakSanitizer cannot attribute (its JIT
# frames carry no unwind information, so the stacks end at calloc and no suppression can match
# them), and every GL test and every `slf render` subprocess would fail on them. The mpi label
# (mpirun of several ranks) is left out for CI's time (it takes longer than the rest of the
# sanitized suite on 2 cores); the normal stage runs it.
SANITIZE ?=
ifeq ($(SANITIZE),1)
BUILD := build-asan
CMAKE_FLAGS += -DSLF_SANITIZE=ON -DSLF_BUILD_BENCH=OFF
CTEST_FLAGS += -LE mpi --timeout 900
export ASAN_OPTIONS ?= detect_leaks=0:abort_on_error=1:detect_stack_use_after_return=0
export UBSAN_OPTIONS ?= print_stacktrace=1:halt_on_error=1
endif
# make fuzz FUZZ_SECONDS=N: the libFuzzer targets (fuzz/) built with clang in build-fuzz/, each
# run N seconds (FUZZ_JOBS at a time) after replaying tests/data/fuzz/.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_JOBS ?= 1

.PHONY: deps configure build test demo bench clean fuzz fuzz-build

deps:
	bash scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) $(CTEST_FLAGS)

fuzz-build: deps
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DSLF_FUZZ=ON \
	  -DSLF_BUILD_TESTS=OFF -DSLF_BUILD_BENCH=OFF
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target slf_fuzzers

# The seed corpus needs an `slf` (the normal build's).
fuzz: build fuzz-build
	FUZZ_JOBS=$(FUZZ_JOBS) bash fuzz/run.sh $(BUILD)/bin/slf $(FUZZ_BUILD) $(FUZZ_SECONDS)

demo: build
	bash scripts/demo.sh $(BUILD)/bin/slf out/demo $(QUALITY)

bench: build
	bash scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(FUZZ_BUILD) build-asan out
