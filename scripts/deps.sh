#!/bin/sh
# Make sure the Debian packages the build needs are installed.
# As root: install the missing ones with apt-get. Otherwise: print the exact
# command and fail, so the build stops with a clear message.
# `deps.sh fuzz`: the packages of `make fuzz` as well (clang and its libFuzzer runtime).
# `deps.sh studio`: those of `make test-studio` as well (chromium, driven headless by playwright-core).
set -eu
PKGS="build-essential libsuitesparse-dev libopenblas0-pthread liblapack-dev libjansson-dev libcairo2-dev libcmocka-dev python3-ezdxf python3-numpy python3-pytest coinor-libipopt-dev libnlopt-dev libarpack2-dev libmicrohttpd-dev libopenmpi-dev openmpi-bin pkg-config"
if [ "${1:-}" = fuzz ]; then PKGS="$PKGS clang libclang-rt-14-dev"; fi
if [ "${1:-}" = studio ]; then PKGS="$PKGS chromium"; fi
missing=""
for p in $PKGS; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" = 0 ]; then
    echo "deps: installing$missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends $missing
else
    echo "deps: missing Debian packages:$missing" >&2
    echo "deps: run: sudo apt-get install -y$missing" >&2
    exit 1
fi
