# cshell build. `make` builds the library, the tool and the tests;
# `make test`, `make demo`, `make bench`, `make test-asan` are the entry points.
CC      ?= cc
BUILD   ?= build
OPT     ?= -O2
SAN     ?=
CFLAGS  ?= $(OPT) -g
ALL_CFLAGS := -std=c17 -Wall -Wextra -Werror -D_POSIX_C_SOURCE=200809L -MMD -MP $(CFLAGS) $(SAN)
CPPFLAGS += -Iinclude -Isrc -I/usr/include/suitesparse
LDLIBS  += -lcholmod -ljansson -lcairo -llapack -lblas -lm

LIB_SRC   := $(sort $(wildcard src/*/*.c))
CLI_SRC   := $(sort $(wildcard cli/*.c))
TEST_SRC  := $(sort $(wildcard tests/*.c))
BENCH_SRC := $(sort $(wildcard bench/*.c))
# Linked into every program (not the library): LeakSanitizer settings.
PROG_SRC  := tools/lsan_suppress.c

LIB_OBJ   := $(LIB_SRC:%.c=$(BUILD)/%.o)
CLI_OBJ   := $(CLI_SRC:%.c=$(BUILD)/%.o)
TEST_OBJ  := $(TEST_SRC:%.c=$(BUILD)/%.o)
BENCH_OBJ := $(BENCH_SRC:%.c=$(BUILD)/%.o)
PROG_OBJ  := $(PROG_SRC:%.c=$(BUILD)/%.o)

LIB   := $(BUILD)/libcshell.a
TOOL  := $(BUILD)/cshell
TESTS := $(BUILD)/cshell_tests
BENCH := $(BUILD)/cshell_bench
DEPS_OK := $(BUILD)/.deps-ok

.PHONY: all deps test test-unit test-cli demo bench test-asan clean
all: $(TOOL) $(TESTS) $(BENCH)

$(DEPS_OK): scripts/deps.sh
	@mkdir -p $(BUILD)
	@sh scripts/deps.sh
	@touch $@
deps: $(DEPS_OK)

$(BUILD)/%.o: %.c | $(DEPS_OK)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(ALL_CFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(TOOL): $(CLI_OBJ) $(PROG_OBJ) $(LIB)
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $(CLI_OBJ) $(PROG_OBJ) $(LIB) $(LDLIBS)

$(TESTS): $(TEST_OBJ) $(PROG_OBJ) $(LIB)
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $(TEST_OBJ) $(PROG_OBJ) $(LIB) $(LDLIBS) -lcmocka

$(BENCH): $(BENCH_OBJ) $(PROG_OBJ) $(LIB)
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $(BENCH_OBJ) $(PROG_OBJ) $(LIB) $(LDLIBS)

# Unit and validation tests (cmocka), then the command-line tests on shipped examples.
test: test-unit test-cli
test-unit: $(TESTS)
	$(TESTS)
test-cli: $(TOOL)
	sh tests/cli/run.sh $(TOOL)
	sh tests/cli/deploy_real.sh $(TOOL)
	sh tests/cli/deploy_examples.sh $(TOOL)

# Build everything and run the main job on the bundled example.
demo: $(TOOL)
	sh scripts/demo.sh $(TOOL)

bench: $(BENCH)
	OPENBLAS_NUM_THREADS=1 $(BENCH)

# The whole test suite once more under AddressSanitizer + UndefinedBehaviorSanitizer.
test-asan:
	$(MAKE) BUILD=build-asan CFLAGS="-O1 -g" \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all" test

clean:
	rm -rf build build-asan

-include $(LIB_OBJ:.o=.d) $(CLI_OBJ:.o=.d) $(TEST_OBJ:.o=.d) $(BENCH_OBJ:.o=.d) $(PROG_OBJ:.o=.d)
