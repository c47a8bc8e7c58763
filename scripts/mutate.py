#!/usr/bin/env python3
"""Mutation check of the test suite.

Applies the single plausible bugs of scripts/mutations.txt one at a time to a scratch copy of
the tree (the tracked and untracked, not ignored files, plus the build directory so that only
the mutated file is recompiled), builds, runs the unit tests (and with --cli the command-line
tests), and reports for each mutation whether the tests kill it (a failing test, a crash or a
timeout) or let it survive. The real tree is never modified. Exit status: 0 when every
mutation outside the group "stress" is killed, 1 otherwise, 2 on a setup error.

Usage: python3 scripts/mutate.py [--only TEXT]... [--cli] [--check] [--keep] [--jobs N] [--timeout S]
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def parse(path):
    """The entries of a mutation file: name, file, group, original and replacement text."""
    entries, cur, part, buf = [], None, None, []
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for num, line in enumerate(lines, 1):
        if part in ("old", "new"):
            if line == "===" and part == "old":
                cur["old"], buf, part = "\n".join(buf), [], "new"
            elif line == ">>>" and part == "new":
                cur["new"], buf, part = "\n".join(buf), [], None
                entries.append(cur)
                cur = None
            else:
                buf.append(line)
            continue
        if line.startswith("@@ "):
            if cur is not None:
                raise SystemExit("%s:%d: entry '%s' has no <<< === >>> block" % (path, num, cur["name"]))
            cur = {"name": line[3:].strip(), "file": None, "group": "core", "line": num}
        elif line.startswith("file:") and cur is not None:
            cur["file"] = line[5:].strip()
        elif line.startswith("group:") and cur is not None:
            cur["group"] = line[6:].strip()
        elif line == "<<<" and cur is not None:
            if not cur["file"]:
                raise SystemExit("%s:%d: entry '%s' names no file" % (path, num, cur["name"]))
            part, buf = "old", []
        elif line.strip() and not line.startswith("#"):
            raise SystemExit("%s:%d: unexpected line: %s" % (path, num, line))
    if cur is not None or part is not None:
        raise SystemExit("%s: the last entry is not closed with >>>" % path)
    return entries


def applies(tree, e):
    """None when the entry's original occurs exactly once in its file, else why not."""
    path = os.path.join(tree, e["file"])
    if not os.path.isfile(path):
        return "no file %s" % e["file"]
    with open(path, encoding="utf-8") as f:
        n = f.read().count(e["old"])
    return None if n == 1 else "original found %d times in %s" % (n, e["file"])


def run(cmd, cwd, timeout, env=None):
    """(status, output) of cmd in its own process group; status None after a timeout."""
    p = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
        return p.returncode, out.decode("utf-8", "replace")
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        return None, out.decode("utf-8", "replace")


def scratch_copy(root, keep_build):
    """A copy of the tree's files (and its build directory, times preserved) in a new directory."""
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=root,
                           check=True, stdout=subprocess.PIPE).stdout.decode().split("\0")
    dst = tempfile.mkdtemp(prefix="cshell-mutate.")
    for rel in files:
        src = os.path.join(root, rel)
        if not rel or not os.path.isfile(src):
            continue
        os.makedirs(os.path.dirname(os.path.join(dst, rel)), exist_ok=True)
        shutil.copy2(src, os.path.join(dst, rel))
    if keep_build and os.path.isdir(os.path.join(root, "build")):
        shutil.copytree(os.path.join(root, "build"), os.path.join(dst, "build"), symlinks=True)
    return dst


def failed_tests(output):
    """Names of the failed unit tests (cmocka) or command-line checks in a test run's output."""
    names = re.findall(r"^\[  FAILED  \] (\S+)$", output, re.M)
    names += [m.strip() for m in re.findall(r"^  FAIL (.*)$", output, re.M)]
    return sorted(set(n for n in names if not n.endswith("test(s),")))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mutations", default=os.path.join(HERE, "mutations.txt"))
    ap.add_argument("--only", action="append", metavar="TEXT",
                    help="only the mutations whose name contains TEXT (repeatable)")
    ap.add_argument("--cli", action="store_true", help="also run the command-line tests on survivors")
    ap.add_argument("--check", action="store_true", help="only check that every entry applies")
    ap.add_argument("--keep", action="store_true", help="keep the scratch tree")
    ap.add_argument("--jobs", type=int, default=2, help="make -j (default 2)")
    ap.add_argument("--timeout", type=float, default=0, help="seconds per test run (default 10x the baseline + 60)")
    a = ap.parse_args()
    root = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=HERE, check=True,
                          stdout=subprocess.PIPE).stdout.decode().strip()
    entries = parse(a.mutations)
    if a.only:
        entries = [e for e in entries if any(t in e["name"] for t in a.only)]
    stale = [(e, applies(root, e)) for e in entries]
    stale = [(e, why) for e, why in stale if why]
    for e, why in stale:
        print("STALE     %s (%s)" % (e["name"], why))
    if a.check:
        print("%d entries, %d stale" % (len(entries), len(stale)))
        return 1 if stale else 0
    entries = [e for e in entries if e not in [s for s, _ in stale]]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    tree = scratch_copy(root, True)
    results = []
    try:
        print("mutate: scratch tree %s" % tree, flush=True)
        targets = ["build/cshell_tests"] + (["build/cshell"] if a.cli else [])
        st, out = run(["make", "-j%d" % a.jobs] + targets, tree, 3600, env)
        if st != 0:
            print(out[-3000:])
            print("mutate: the unmutated tree does not build")
            return 2
        t0 = time.time()
        st, out = run(["build/cshell_tests"], tree, 3600, env)
        base = time.time() - t0
        if st != 0:
            print("\n".join(out.splitlines()[-30:]))
            print("mutate: the unit tests fail without any mutation")
            return 2
        timeout = a.timeout or 10 * base + 60
        print("mutate: baseline unit tests pass in %.1f s; %d mutations (test timeout %.0f s)" %
              (base, len(entries), timeout), flush=True)
        cli = [["sh", "tests/cli/run.sh", "build/cshell"], ["sh", "tests/cli/deploy_real.sh", "build/cshell"],
               ["sh", "tests/cli/deploy_examples.sh", "build/cshell"]]
        for e in entries:
            path = os.path.join(tree, e["file"])
            with open(path, encoding="utf-8") as f:
                original = f.read()
            with open(path, "w", encoding="utf-8") as f:
                f.write(original.replace(e["old"], e["new"], 1))
            t0 = time.time()
            try:
                st, out = run(["make", "-j%d" % a.jobs] + targets, tree, 3600, env)
                if st != 0:
                    verdict, by = "BUILDFAIL", [l for l in out.splitlines() if "error:" in l][:1]
                else:
                    st, out = run(["build/cshell_tests"], tree, timeout, env)
                    verdict = "SURVIVED" if st == 0 else "KILLED"
                    by = failed_tests(out) if st else []
                    if st is None:
                        by = ["timeout"]
                    elif st < 0:
                        by.append("signal %d" % -st)
                    for cmd in cli if a.cli and st == 0 else []:
                        cst, cout = run(cmd, tree, 3600, env)
                        if cst != 0:
                            verdict, by = "KILLED", ["cli: " + n for n in failed_tests(cout)] or ["cli: " + cmd[1]]
                            break
            finally:
                with open(path, "w", encoding="utf-8") as f:
                    f.write(original)
            results.append((e, verdict, by))
            shown = ", ".join(by[:4]) + (" and %d more" % (len(by) - 4) if len(by) > 4 else "")
            print("%-9s %s [%s]%s (%.0f s)" % (verdict, e["name"], e["group"], " by " + shown if shown else "",
                                             time.time() - t0), flush=True)
    finally:
        if a.keep:
            print("mutate: kept %s" % tree)
        else:
            shutil.rmtree(tree, ignore_errors=True)
    counted = [r for r in results if r[1] in ("KILLED", "SURVIVED")]
    for label, rs in (("all", counted), ("outside group stress", [r for r in counted if r[0]["group"] != "stress"])):
        k = sum(1 for r in rs if r[1] == "KILLED")
        print("mutate: %s: %d of %d killed (%.0f%%)" % (label, k, len(rs), 100.0 * k / len(rs) if rs else 0.0))
    survivors = [r[0]["name"] for r in counted if r[1] == "SURVIVED"]
    if survivors:
        print("mutate: survivors: " + "; ".join(survivors))
    if stale or any(r[1] == "BUILDFAIL" for r in results):
        print("mutate: %d stale entries, %d that do not build: adapt them to the code" %
              (len(stale), sum(1 for r in results if r[1] == "BUILDFAIL")))
    return 1 if any(r[1] == "SURVIVED" and r[0]["group"] != "stress" for r in counted) else 0


if __name__ == "__main__":
    sys.exit(main())
