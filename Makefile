# geomesh: the two commands of the README, and a few developer targets.
#   make demo   installs what is missing, builds, runs the pipeline on bundled data
#   make test   installs what is missing, builds, runs every test
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release -DGEOMESH_WERROR=ON

.PHONY: all bootstrap build test demo asan fuzz lint format clean bench

all: build

bootstrap:
	@bash scripts/bootstrap.sh

build: bootstrap
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j$(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

demo: build
	@bash scripts/demo.sh $(BUILD)

asan: bootstrap
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGEOMESH_SANITIZE="address;undefined"
	cmake --build build-asan -j$(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1 ctest --output-on-failure -j$(JOBS)

# Every reader fuzzed with libFuzzer + ASan/UBSan (clang), FUZZ_SECONDS each (default 600);
# failing inputs are kept in tests/fuzz/<target>/ and replayed by `make test`.
fuzz: build
	@bash scripts/fuzz.sh

lint:
	@files=$$(git ls-files '*.cpp' '*.h'); clang-format --dry-run -Werror $$files && echo "clang-format: clean"

format:
	@git ls-files '*.cpp' '*.h' | xargs clang-format -i

bench: build
	@bash bench/run.sh $(BUILD)

clean:
	rm -rf $(BUILD) build-asan build-fuzz
