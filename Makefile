# cshell build. `make` builds the library, the tool and the tests;
# `make test`, `make demo`, `make bench`, `make test-asan`, `make fuzz` are the entry points.
CC      ?= cc
BUILD   ?= build
OPT     ?= -O2
SAN     ?=
CFLAGS  ?= $(OPT) -g
# -fPIC: the same objects make the static library (linked into the tools) and libcshell.so.
ALL_CFLAGS := -std=c17 -Wall -Wextra -Werror -D_POSIX_C_SOURCE=200809L -MMD -MP -fPIC $(CFLAGS) $(SAN)
CPPFLAGS += -Iinclude -Isrc -I/usr/include/suitesparse
# Ipopt's link line comes from pkg-config, read when linking (after scripts/deps.sh installed it).
IPOPT_LIBS = $(shell pkg-config --libs ipopt 2>/dev/null || echo -lipopt)
LDLIBS  += -lcholmod -larpack -ljansson -lcairo $(IPOPT_LIBS) -lnlopt -llapack -lblas -lm
# OpenMP for the linkage's parallel assembly (cshell/linkage.h "Parallel assembly"), on the one
# file that has its loops (libgomp, which CHOLMOD loads anyway); OMP= builds it serial.
OMP     ?= -fopenmp
LDLIBS  += $(OMP)

# MPI for `cshell kit` on several processes (cli/kit_mpi.c, docs/kit.md "Running on a cluster"):
# Open MPI from scripts/deps.sh, linked into the tool only (never the library); without ompi-c the
# tool is built for one process.
MPI_CFLAGS = $(shell pkg-config --cflags ompi-c 2>/dev/null && echo -DCS_HAVE_MPI)
MPI_LIBS   = $(shell pkg-config --libs ompi-c 2>/dev/null)

LIB_SRC   := $(sort $(wildcard src/*/*.c))
CLI_SRC   := $(sort $(wildcard cli/*.c))
# The studio's server (HTTP, session), linked into the tool only: the library knows no HTTP.
STUDIO_SRC := $(sort $(wildcard studio/*.c))
TEST_SRC  := $(sort $(wildcard tests/*.c))
BENCH_SRC := $(sort $(wildcard bench/*.c))
# Linked into every program (not the library): LeakSanitizer settings.
PROG_SRC  := tools/lsan_suppress.c
# One fuzz harness per reader (fuzz/fuzz_<reader>.c), linked into the tests (which replay
# fuzz/regressions/) and, with fuzz/entry.c and libFuzzer, into one fuzzer per reader.
FUZZ_READERS := scenario linkage design obj section_json mesh2d trimesh_obj trimesh_ply drawing_dxf drawing_svg surface loads kit
FUZZ_SRC  := fuzz/fuzz_common.c $(sort $(patsubst fuzz/fuzz_drawing_%.c,fuzz/fuzz_drawing.c,$(FUZZ_READERS:%=fuzz/fuzz_%.c)))

LIB_OBJ   := $(LIB_SRC:%.c=$(BUILD)/%.o)
CLI_OBJ   := $(CLI_SRC:%.c=$(BUILD)/%.o) $(STUDIO_SRC:%.c=$(BUILD)/%.o)
TEST_OBJ  := $(TEST_SRC:%.c=$(BUILD)/%.o)
BENCH_OBJ := $(BENCH_SRC:%.c=$(BUILD)/%.o)
PROG_OBJ  := $(PROG_SRC:%.c=$(BUILD)/%.o)
FUZZ_OBJ  := $(FUZZ_SRC:%.c=$(BUILD)/%.o)
FUZZERS   := $(FUZZ_READERS:%=$(BUILD)/fuzz_%)

LIB   := $(BUILD)/libcshell.a
# The shared library: soname libcshell.so.$(ABI); the version is cs_version()'s.
VERSION := 0.1.0
ABI     := 0
SHLIB   := $(BUILD)/libcshell.so.$(VERSION)
PREFIX  ?= /usr/local
DESTDIR ?=
TOOL  := $(BUILD)/cshell
TESTS := $(BUILD)/cshell_tests
BENCH := $(BUILD)/cshell_bench
DEPS_OK := $(BUILD)/.deps-ok

.PHONY: studio test-studio bench-studio all deps test test-unit test-cli test-python demo bench test-asan fuzz fuzzers mutate clean install shared
all: $(TOOL) $(TESTS) $(BENCH) shared

$(DEPS_OK): scripts/deps.sh
	@mkdir -p $(BUILD)
	@sh scripts/deps.sh
	@touch $@
deps: $(DEPS_OK)

# Objects are rebuilt when the compile line changes (a stamp holding it).
FLAGS_STAMP := $(BUILD)/.cflags
$(FLAGS_STAMP): FORCE
	@mkdir -p $(BUILD)
	@echo '$(CC) $(CPPFLAGS) $(ALL_CFLAGS)' | cmp -s - $@ || echo '$(CC) $(CPPFLAGS) $(ALL_CFLAGS)' > $@
FORCE:

$(BUILD)/%.o: %.c $(FLAGS_STAMP) | $(DEPS_OK)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(ALL_CFLAGS) $(FILE_CFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(SHLIB): $(LIB_OBJ)
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -shared -Wl,-soname,libcshell.so.$(ABI) -o $@ $^ $(LDLIBS)
	ln -sf libcshell.so.$(VERSION) $(BUILD)/libcshell.so.$(ABI)
	ln -sf libcshell.so.$(ABI) $(BUILD)/libcshell.so
shared: $(SHLIB)

# make install [PREFIX=/usr/local] [DESTDIR=]: the tool, both libraries, the headers and cshell.pc.
install: $(TOOL) $(LIB) $(SHLIB)
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/include/cshell
	install -m 755 $(TOOL) $(DESTDIR)$(PREFIX)/bin/cshell
	install -m 644 $(LIB) $(DESTDIR)$(PREFIX)/lib/libcshell.a
	install -m 755 $(SHLIB) $(DESTDIR)$(PREFIX)/lib/libcshell.so.$(VERSION)
	ln -sf libcshell.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/libcshell.so.$(ABI)
	ln -sf libcshell.so.$(ABI) $(DESTDIR)$(PREFIX)/lib/libcshell.so
	install -m 644 include/cshell/*.h $(DESTDIR)$(PREFIX)/include/cshell/
	sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(VERSION)|g' -e 's|@LIBS@|$(LDLIBS)|g' scripts/cshell.pc.in \
	  > $(DESTDIR)$(PREFIX)/lib/pkgconfig/cshell.pc

$(BUILD)/cli/kit_mpi.o: CPPFLAGS += $(MPI_CFLAGS)
# (a variable of its own: the flags stamp, a prerequisite, would inherit one added to ALL_CFLAGS)
$(BUILD)/src/linkage/linkage_model.o: FILE_CFLAGS = $(OMP)

$(TOOL): $(CLI_OBJ) $(PROG_OBJ) $(LIB)
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $(CLI_OBJ) $(PROG_OBJ) $(LIB) $(LDLIBS) $(MPI_LIBS) -lmicrohttpd -lpthread

$(TESTS): $(TEST_OBJ) $(FUZZ_OBJ) $(PROG_OBJ) $(LIB)
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $(TEST_OBJ) $(FUZZ_OBJ) $(PROG_OBJ) $(LIB) $(LDLIBS) -lcmocka

$(BENCH): $(BENCH_OBJ) $(PROG_OBJ) $(LIB)
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $(BENCH_OBJ) $(PROG_OBJ) $(LIB) $(LDLIBS)

# Unit and validation tests (cmocka), the command-line tests on shipped examples, then the
# Python package (python/).
test: test-unit test-cli test-python
test-unit: $(TESTS)
	$(TESTS)
test-cli: $(TOOL) $(SHLIB)
	sh tests/cli/run.sh $(TOOL)
	sh tests/cli/kit_mpi.sh $(TOOL)
	sh tests/cli/install.sh "$(MAKE)" $(BUILD) "$(SAN)"
	sh tests/cli/deploy_real.sh $(TOOL)
	sh tests/cli/deploy_examples.sh $(TOOL)
	sh tests/cli/deploy_branch.sh $(TOOL)
	sh tests/cli/deploy_cables.sh $(TOOL)
	sh tests/cli/states.sh $(TOOL)
	sh tests/cli/deploy_interrupt.sh $(TOOL)
	sh tests/studio/api.sh $(TOOL)

# The Python package over this build's libcshell.so, with Debian's interpreter (python3-numpy and
# python3-pytest from scripts/deps.sh; a python3 earlier on PATH may lack them). Under the
# sanitizers the library needs their runtime loaded first (LD_PRELOAD), and the interpreter's own
# allocations are not leak-checked.
PYTHON ?= /usr/bin/python3
PY_SAN_ENV = $(if $(SAN),LD_PRELOAD="$$($(CC) -print-file-name=libasan.so)" ASAN_OPTIONS=detect_leaks=0)
test-python: $(TOOL) $(SHLIB)
	$(PY_SAN_ENV) CSHELL_LIBRARY=$(abspath $(BUILD))/libcshell.so.$(ABI) CSHELL_TOOL=$(abspath $(TOOL)) \
	  PYTHONPATH=python PYTHONDONTWRITEBYTECODE=1 $(PYTHON) -m pytest -q -p no:cacheprovider python/tests

# The studio's page (web/: three.js, lil-gui, uPlot from npm, bundled by esbuild) into
# $(BUILD)/studio-web/, which `cshell studio` serves. Needs the npm registry once (npm ci into
# web/node_modules); the built page works offline.
STUDIO_WEB := $(BUILD)/studio-web
studio: $(TOOL)
	cd web && { [ -d node_modules ] && npm ls --depth=0 >/dev/null 2>&1 || npm ci --no-audit --no-fund; }
	cd web && node build.mjs $(abspath $(STUDIO_WEB))

# The studio end to end (its API is tested in test-cli): the page in headless Debian
# chromium driven by playwright-core (skipped with a message when chromium cannot start).
test-studio: studio
	@sh scripts/deps.sh studio
	sh tests/studio/page.sh $(TOOL) $(STUDIO_WEB)

# Build everything and run the main job on the bundled example.
demo: $(TOOL)
	sh scripts/demo.sh $(TOOL)

bench: $(BENCH) $(TOOL)
	OPENBLAS_NUM_THREADS=1 $(BENCH)
	sh bench/inverse.sh $(TOOL)

# The studio's interactive loop: an edit of a 144-joint design to its new deployed state through
# the HTTP API, warm-started (bench/studio_bench.py; median of 15).
bench-studio: $(TOOL)
	OPENBLAS_NUM_THREADS=1 python3 bench/studio_bench.py $(TOOL) 15

# Mutation check of the tests (not part of `make test`): each plausible bug of
# scripts/mutations.txt in turn, in a scratch copy of the tree, must make the unit tests fail.
# MUTATE_FLAGS: e.g. --cli (command-line tests too), --only TEXT, --check.
mutate: $(TESTS)
	python3 scripts/mutate.py $(MUTATE_FLAGS)

# The whole test suite once more under AddressSanitizer + UndefinedBehaviorSanitizer.
test-asan:
	$(MAKE) BUILD=build-asan CFLAGS="-O1 -g" \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all" test

# Coverage-guided fuzzing (libFuzzer, clang, ASan + UBSan, in build-fuzz/): every reader's
# fuzzer for its share of FUZZ_SECONDS (default 72 s in all), seeded from examples/ and
# tests/data/ and from fuzz/regressions/ (scripts/fuzz.sh). A finding stops it with the input
# to keep in fuzz/regressions/<reader>/.
FUZZ_SECONDS ?= 72
# (no comparison tracing: it triples the time of the numerical code that every reader runs;
# clang, unlike gcc, warns on partly designated initializers, which the house style uses)
FUZZ_SAN := -fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-sanitize-coverage=trace-cmp \
  -fno-omit-frame-pointer -fno-sanitize-recover=all
fuzz:
	@sh scripts/deps.sh fuzz
	$(MAKE) BUILD=build-fuzz CC=clang OMP= CFLAGS="-O1 -g -Wno-missing-field-initializers" SAN="$(FUZZ_SAN)" fuzzers
	sh scripts/fuzz.sh build-fuzz $(FUZZ_SECONDS) $(FUZZ_READERS)
fuzzers: $(FUZZERS)
.SECONDARY: $(FUZZ_READERS:%=$(BUILD)/fuzz/entry_%.o)
$(BUILD)/fuzz/entry_%.o: fuzz/entry.c fuzz/fuzz.h $(FLAGS_STAMP) | $(DEPS_OK)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(ALL_CFLAGS) -DCS_FUZZ_MAIN=$* -c $< -o $@
$(BUILD)/fuzz_%: $(BUILD)/fuzz/entry_%.o $(FUZZ_OBJ) $(PROG_OBJ) $(LIB)
	$(CC) $(ALL_CFLAGS) -fsanitize=fuzzer $(LDFLAGS) -o $@ $< $(FUZZ_OBJ) $(PROG_OBJ) $(LIB) $(LDLIBS)

clean:
	rm -rf build build-asan build-fuzz

-include $(LIB_OBJ:.o=.d) $(CLI_OBJ:.o=.d) $(TEST_OBJ:.o=.d) $(BENCH_OBJ:.o=.d) $(PROG_OBJ:.o=.d) $(FUZZ_OBJ:.o=.d)
