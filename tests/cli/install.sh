#!/bin/sh
# `make install` into a scratch prefix, then a program built against it through pkg-config (the
# shared library by its soname) and the installed tool run.
# Usage: sh tests/cli/install.sh MAKE BUILD [SANITIZER_FLAGS]
# (the build's sanitizer flags, so that a program linking an instrumented library loads its runtime first)
set -eu
MAKE=${1:-make}; BUILD=${2:-build}; SAN=${3:-}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/cshell_install.XXXXXX")
trap 'rm -rf "$TMP"' EXIT INT TERM
echo "cli: install"
$MAKE -s install BUILD="$BUILD" SAN="$SAN" PREFIX="$TMP/prefix" >/dev/null
cat > "$TMP/version.c" <<'C'
#include <stdio.h>
#include <cshell/cshell.h>
int main(void) { printf("%s\n", cs_version()); return 0; }
C
PKG_CONFIG_PATH="$TMP/prefix/lib/pkgconfig" cc $SAN -o "$TMP/version" "$TMP/version.c" \
    $(PKG_CONFIG_PATH="$TMP/prefix/lib/pkgconfig" pkg-config --cflags --libs cshell) -Wl,-rpath,"$TMP/prefix/lib"
want=$("$TMP/prefix/bin/cshell" --version | awk '{print $NF}')
got=$("$TMP/version")
[ "$got" = "$want" ] || { echo "  FAIL installed library version '$got', tool '$want'"; exit 1; }
objdump -p "$TMP/version" | grep -q 'NEEDED.*libcshell.so.0' || { echo "  FAIL the program does not link libcshell.so.0"; exit 1; }
echo "  ok   make install: tool, headers, libcshell.so.0 and cshell.pc (a program built with pkg-config prints $got)"
