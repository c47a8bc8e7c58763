"""Benchmark of the studio (make bench-studio): an edit of a 144-joint design (12 x 12 lattice under a
Möbius transform) to its new deployed state through the HTTP API, warm-started from the previous
design's deployed state: POST /api/edit with the next tilt, then POST /api/deploy at the same angle.
Prints the median and the range of the round trips (goal: median below 0.5 s) and the studio's CPU
time per round trip (user + system, from /proc: less dependent on the machine's load than the wall
time, which on a shared machine is mostly waiting for a core).
Usage: python3 bench/studio_bench.py build/cshell [REPEATS]"""
import http.client
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

tool = sys.argv[1]
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 15
work = tempfile.mkdtemp()
os.makedirs(os.path.join(work, "web"))
open(os.path.join(work, "web", "index.html"), "w").write("<html></html>")
proc = subprocess.Popen([tool, "studio", "--port", "0", "--web", os.path.join(work, "web")], stdout=subprocess.PIPE,
                        stderr=subprocess.DEVNULL, text=True)
url = proc.stdout.readline().split()[-1]
host, port = url.split("//")[1].rstrip("/").split(":")


def post(path, body):
    c = http.client.HTTPConnection(host, int(port), timeout=600)
    c.request("POST", path, json.dumps(body))
    r = c.getresponse()
    data = json.loads(r.read())
    c.close()
    if r.status != 200:
        raise SystemExit("studio bench: %s: %s" % (path, data))
    return data


def mobius(rx):
    return {"edits": ["mobius:height=0.15,rx=%g,ry=10" % rx]}


try:
    s = post("/api/generate", {"family": "lattice", "options": {"nx": 12, "ny": 12, "dx": 0.05, "dy": 0.05},
                               "design": {"deploy_angle": 70, "deploy_steps": 40}, "edits": []})
    post("/api/edit", mobius(20))
    first = post("/api/deploy", {"angle": 70})
    print("studio bench: %d joints, %d segments; first deployment 90 -> 70 deg: %d steps, %.3f s" %
          (s["joints"], s["segments"], first["steps"], first["seconds"]))
    def cpu_seconds():
        fields = open("/proc/%d/stat" % proc.pid).read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    cpu0 = cpu_seconds()
    times, solves = [], []
    for i in range(repeats):
        t0 = time.perf_counter()
        post("/api/edit", mobius(20 + 0.5 * (i + 1)))
        d = post("/api/deploy", {"angle": 70})
        times.append(time.perf_counter() - t0)
        solves.append(d["seconds"])
        assert d["steps"] == 0 and d["iterations"] > 0 and abs(d["from_deg"] - 70) < 1e-9, d["from_deg"]
    cpu = (cpu_seconds() - cpu0) / repeats
    print("studio bench: edit + warm deployment round trip over %d edits: median %.3f s (min %.3f, max %.3f); "
          "of which the solve %.3f s (median); studio CPU %.3f s per round trip" %
          (repeats, statistics.median(times), min(times), max(times), statistics.median(solves), cpu))
finally:
    proc.terminate()
    proc.wait()
