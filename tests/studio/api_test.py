"""The studio's JSON API over HTTP (docs/studio.md), against a running `cshell studio`.

Usage: python3 api_test.py URL TOOL WORKDIR. Refused requests (bad JSON, oversize bodies, unknown
routes, paths out of the web folder by dots, encoded dots and symbolic links) get JSON errors and
leave the server serving; a deployment's energy equals `cshell deploy` of the exported design at the
same angle, from the flat state and warm-started from another solved angle; a newer deployment
stops a running one. Long jobs: an analysis equals `cshell analyze` of the same deployed state
(self-weight: energy, largest displacement, mode frequencies); an optimization reports its
iterations, lowers its objective and becomes the design; a job stops when cancelled; bad job
requests are 400 and other calls wait as 409 while a job runs."""
import csv
import http.client
import json
import os
import subprocess
import sys
import threading
import time
import urllib.parse

URL, TOOL, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
HOST = urllib.parse.urlparse(URL)
failures = []


def request(method, path, body=None, raw=False):
    c = http.client.HTTPConnection(HOST.hostname, HOST.port, timeout=300)
    data = body if isinstance(body, (bytes, type(None))) else json.dumps(body).encode()
    c.putrequest(method, path, skip_accept_encoding=True)
    if data is not None:
        c.putheader("Content-Length", str(len(data)))
    c.endheaders()
    if data is not None:
        try:
            c.send(data)
        except (BrokenPipeError, ConnectionResetError):
            pass
    r = c.getresponse()
    text = r.read()
    c.close()
    if raw:
        return r.status, text
    try:
        return r.status, json.loads(text)
    except ValueError:
        return r.status, text


def check(name, cond, detail=""):
    print("api: %s: %s%s" % ("ok" if cond else "FAIL", name, (" (%r)" % (detail,)) if detail and not cond else ""))
    if not cond:
        failures.append(name)


def cli_energy(design_text, angle, tag):
    path = os.path.join(WORK, tag + ".json")
    with open(path, "w") as f:
        f.write(design_text)
    out = os.path.join(WORK, tag)
    subprocess.run([TOOL, "deploy", path, "--angle", repr(angle), "-o", out], check=False,
                   stderr=subprocess.DEVNULL)
    rows = list(csv.DictReader(open(os.path.join(out, "deployment.csv"))))
    return float(rows[-1]["energy"])


# --- refused requests
st, body = request("POST", "/api/deploy", b"{not json")
check("bad JSON is 400 with a parse error", st == 400 and body.get("status") == "parse", (st, body))
st, body = request("POST", "/api/deploy", b"[1, 2]")
check("a body that is not an object is 400", st == 400 and body.get("status") == "invalid", (st, body))
st, body = request("POST", "/api/deploy", {"angle": 200, "id": 7})
check("an angle outside (0, 180) is 400 with its id", st == 400 and body.get("id") == 7, (st, body))
st, body = request("POST", "/api/design", b"x" * (2 << 20))
check("a body over --max-body is 413", st == 413 and "error" in body, (st, body))
st, body = request("GET", "/api/nope")
check("an unknown API route is 404", st == 404 and "error" in body, (st, body))
st, body = request("DELETE", "/api/design")
check("an unknown method is 404", st == 404 and "error" in body, (st, body))
st, body = request("POST", "/index.html", b"{}")
check("POST to a static file is 405", st == 405, (st, body))
st, body = request("GET", "/api/export/secret.txt")
check("an unknown export is 404", st == 404, (st, body))
st, body = request("GET", "/", raw=True)
check("the index is served", st == 200 and b"studio-test" in body, (st, body[:80]))
for path in ["/../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E%2Fsecret.txt", "/..%2fsecret.txt",
             "/./%2e%2e/web/../secret.txt", "/link_out.txt", "/dir_out/secret.txt"]:
    st, body = request("GET", path, raw=True)
    check("path %s is refused" % path, st in (403, 404) and b"do not serve" not in body, (st, body[:80]))
st, body = request("GET", "/link_in.txt", raw=True)
check("a link inside the web folder is served", st == 200 and b"inside" in body, (st, body[:80]))
st, body = request("POST", "/api/generate", {"family": "hexagon", "id": 1})
check("an unknown family is 400", st == 400 and "hexagon" in body.get("error", ""), (st, body))
st, body = request("POST", "/api/generate", {"family": "lattice", "options": {"nx": 1}})
check("a bad family option is 400", st == 400 and "nx" in body.get("error", ""), (st, body))
st, body = request("POST", "/api/edit", {"edits": ["mobius:height=abc"]})
check("a bad edit is 400 naming it", st == 400 and "edits[0]" in body.get("error", ""), (st, body))
st, body = request("POST", "/api/design", b'{"format": "cshell.design/1", "nodes": 3}')
check("an invalid uploaded design is 400", st == 400 and "error" in body, (st, body))
st, body = request("GET", "/api/session")
check("the server still serves its design", st == 200 and body.get("joints", 0) > 0, (st, body))

# --- generate, edit, deploy against the tool
st, body = request("POST", "/api/generate", {"family": "rhombic", "options": {"nx": 7, "ny": 7, "dx": 0.07, "dy": 0.07,
                   "control-points": 2}, "design": {"deploy_angle": 60, "deploy_steps": 10}, "id": 11})
check("generate answers with its id", st == 200 and body.get("id") == 11, (st, body))
st, body = request("POST", "/api/edit", {"edits": ["mobius:height=0.1,rx=30,ry=15"], "id": 12})
check("a Möbius edit keeps the joints", st == 200 and body.get("edits") == ["mobius:height=0.1,rx=30,ry=15"], (st, body))
st, design = request("GET", "/api/export/design.json", raw=True)
design = design.decode()
st, d60 = request("POST", "/api/deploy", {"angle": 60, "id": 13})
check("deploy to 60 deg", st == 200 and d60.get("id") == 13 and d60.get("steps", 0) > 0, (st, str(d60)[:200]))
e60 = cli_energy(design, 60, "d60")
rel = abs(d60["energy"] - e60) / abs(e60)
print("api: deploy 60 deg: studio %.15g J, cshell deploy %.15g J, relative %.2e" % (d60["energy"], e60, rel))
check("the energy at 60 deg equals cshell deploy's", rel < 1e-10, rel)  # deployment.csv has 12 digits
nv = sum(len(r["points"]) // 3 for r in d60["rods"])
t = d60.get("terms") or {}
check("the energy terms add up to the energy", all(isinstance(t.get(k), float) for k in ("stretch", "bend", "twist"))
      and abs(t["stretch"] + t["bend"] + t["twist"] - d60["energy"]) <= 1e-12 * d60["energy"], t)
check("one stress per rod vertex", all(len(r["stress"]) * 3 == len(r["points"]) for r in d60["rods"]) and nv > 0)
# the geometry's 9 significant digits against the 17 of the scalars and of the deployed OBJ's vertices
smax = max(max(r["stress"]) for r in d60["rods"])
print("api: largest vertex stress (9 digits) vs max_von_mises: relative %.2e" % (abs(smax - d60["max_von_mises"]) / d60["max_von_mises"]))
check("the geometry's numbers keep 9 significant digits", abs(smax - d60["max_von_mises"]) <= 5e-9 * d60["max_von_mises"] and
      all(isinstance(x, (int, float)) for r in d60["rods"] for x in r["points"] + r["d1"] + r["d2"]), (smax, d60["max_von_mises"]))
check("joints and histogram", len(d60["joints"]) == 3 * body["joints"] and sum(d60["opening_angles"]["counts"]) == body["joints"])
st, d50 = request("POST", "/api/deploy", {"angle": 50, "id": 14})
check("deploy to 50 deg warm-starts from 60", st == 200 and abs(d50["from_deg"] - 60) < 1e-9, (st, str(d50)[:200]))
e50 = cli_energy(design, 50, "d50")
rel = abs(d50["energy"] - e50) / abs(e50)
print("api: deploy 50 deg from 60: studio %.15g J, cshell deploy %.15g J, relative %.2e" % (d50["energy"], e50, rel))
check("the warm-started energy at 50 deg equals cshell deploy's", rel < 1e-10, rel)  # deployment.csv has 12 digits
hist = d50["history"]
check("the history holds the solved angles in order", [round(h[0]) for h in hist] == sorted(round(h[0]) for h in hist)
      and len(hist) >= 3, hist)
st, body = request("POST", "/api/edit", {"edits": ["mobius:height=0.1,rx=35,ry=15"], "id": 19})
st, design2 = request("GET", "/api/export/design.json", raw=True)
st, w50 = request("POST", "/api/deploy", {"angle": 50, "id": 20})
check("after a planar edit the deployment starts from the previous design's state",
      st == 200 and abs(w50["from_deg"] - 50) < 1e-9 and w50["steps"] == 0 and w50["iterations"] > 0, (st, str(w50)[:200]))
e = cli_energy(design2.decode(), 50, "w50")
rel = abs(w50["energy"] - e) / abs(e)
print("api: deploy 50 deg after an edit: studio %.15g J, cshell deploy %.15g J, relative %.2e" % (w50["energy"], e, rel))
check("the energy after the edit equals cshell deploy's", rel < 1e-10 and abs(w50["energy"] - d50["energy"]) > 1e-6 * e, rel)
st, obj = request("GET", "/api/export/deployed.obj", raw=True)
check("deployed.obj", st == 200 and obj.count(b"\nv ") > 100 and b"\nf " in obj, (st, obj[:80]))
st, svg = request("GET", "/api/export/cut.svg", raw=True)
check("cut.svg", st == 200 and b"<svg" in svg[:400], (st, svg[:80]))
st, flat = request("GET", "/api/flat")
# flat: the rods lie on the joint plane, stacked by half the thickness (1.5 mm)
check("flat layout", st == 200 and len(flat["rods"]) == len(d60["rods"]) and
      max(abs(z) for r in flat["rods"] for z in r["points"][2::3]) <= 0.75e-3 + 1e-12, st)
st, body = request("POST", "/api/edit", {"edits": ["mobius:height=0.1,rx=30,ry=15", "drop-long:length=0.13"], "id": 15})
check("a prune edit changes the topology", st == 200 and 0 < body.get("segments", 0) < len(d60["rods"]), (st, body))

# --- a newer deployment stops the running one
# small continuation steps (0.1 deg: 300 over 30 deg) make the first deployment take seconds
request("POST", "/api/generate", {"family": "rhombic", "options": {"nx": 9, "ny": 9}, "design": {"deploy_angle": 60,
        "deploy_steps": 300}, "id": 16})
first = {}


def slow():
    first["st"], first["body"] = request("POST", "/api/deploy", {"angle": 20, "id": 17})


t = threading.Thread(target=slow)
t.start()
time.sleep(0.3)
st, body = request("POST", "/api/deploy", {"angle": 85, "id": 18})
t0 = time.time()
t.join()
print("api: the stale deployment answered %.2f s after the newer one" % (time.time() - t0))
check("the stale deployment was stopped (409)", first.get("st") == 409 and first["body"].get("id") == 17,
      (first.get("st"), str(first.get("body"))[:200]))
check("the newer deployment answers", st == 200 and body.get("id") == 18, (st, str(body)[:200]))

# --- long jobs (POST /api/job, GET /api/job, DELETE /api/job, GET /api/job/result)
def wait_job(limit=240):
    seen, t0 = [], time.time()
    while time.time() - t0 < limit:
        st, b = request("GET", "/api/job")
        if st != 200:
            return st, b, seen
        if b.get("progress"):
            seen.append(b["progress"])
        if b["state"] not in ("running", "cancelling"):
            return st, b, seen
        time.sleep(0.1)
    return 0, {}, seen


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


st, body = request("POST", "/api/generate", {"family": "lattice", "options": {"nx": 5, "ny": 5, "dx": 0.08, "dy": 0.08},
                                             "edits": ["mobius:height=0.1,rx=20,ry=10"],
                                             "design": {"deploy_angle": 60, "deploy_steps": 10}, "id": 20})
check("a small design for the jobs", st == 200, (st, body))
st, body = request("POST", "/api/job", {"kind": "analyze", "id": 21})
check("an analysis before any deployment is 400", st == 400 and "deploy" in body.get("error", ""), (st, body))
st, dep = request("POST", "/api/deploy", {"angle": 60, "id": 22})
check("the jobs' design deploys", st == 200, (st, str(dep)[:200]))
for bad, what in [({"kind": "sculpt"}, "kind"), ({"kind": "analyze", "modes": 99}, "modes"),
                  ({"kind": "analyze", "loads": {"format": "cshell.loads/1", "joint_loads": [{"joint": 999,
                                                 "force": [0, 0, -1]}]}}, "joint"),
                  ({"kind": "optimize"}, "target"), ({"kind": "optimize", "target": {"obj": "v 0 0 0\nf 1 2 9\n"}}, "obj"),
                  ({"kind": "optimize", "target": {"obj": "v 0 0 0"}, "max_iterations": 0}, "max_iterations")]:
    st, body = request("POST", "/api/job", bad)
    check("a bad job request (%s) is 400 naming it" % what, st == 400 and what in body.get("error", ""), (st, body))
st, body = request("GET", "/api/job")
check("no job yet: GET /api/job is 404", st == 404, (st, body))

# analysis: self-weight and 2 modes, against `cshell analyze` of the design deployed by `cshell deploy`
st, design_text = request("GET", "/api/export/design.json", raw=True)
jpath = os.path.join(WORK, "jobs.json")
open(jpath, "wb").write(design_text)
subprocess.run([TOOL, "deploy", jpath, "--angle", "60", "-o", os.path.join(WORK, "jobs_dep")], check=False,
               stderr=subprocess.DEVNULL)
lpath = os.path.join(WORK, "self_weight.json")
json.dump({"format": "cshell.loads/1", "self_weight": {}}, open(lpath, "w"))
subprocess.run([TOOL, "analyze", os.path.join(WORK, "jobs_dep", "deployed.json"), "--load", lpath, "--modes", "2",
                "-o", os.path.join(WORK, "jobs_ana")], check=False, stderr=subprocess.DEVNULL)
cli = json.load(open(os.path.join(WORK, "jobs_ana", "report.json")))
st, body = request("POST", "/api/job", {"kind": "analyze", "modes": 2, "id": 23})
check("an analysis starts (202)", st == 202 and body.get("kind") == "analyze" and body.get("id") == 23, (st, body))
st, job, seen = wait_job()
check("the analysis ends done", st == 200 and job.get("state") == "done" and job.get("result") is True, (st, job))
check("the analysis reported its last stage", seen and seen[-1].get("stage") == "modes" and job["progress"]["stage"] == "modes",
      seen)
st, ana = request("GET", "/api/job/result")
e_rel = rel(ana["energy"], cli["equilibrium"]["energy"])
d_rel = rel(ana["max_displacement"], cli["displacement"]["max"])
hz_rel = max(rel(m["hz"], h) for m, h in zip(ana["modes"], cli["modes_hz"]))
print("api: analysis vs cshell analyze: energy %.3g, max displacement %.3g, modes %.3g (relative)" % (e_rel, d_rel, hz_rel))
check("the analysis equals cshell analyze (energy and displacement within 1e-10, frequencies 1e-8)",
      st == 200 and len(ana["modes"]) == 2 and e_rel < 1e-10 and d_rel < 1e-10 and hz_rel < 1e-8,
      (e_rel, d_rel, hz_rel, cli["modes_hz"]))
nv = sum(len(r["points"]) // 3 for r in ana["rods"])
check("per-vertex displacement and mode motions",
      all(len(r["displacement"]) * 3 == len(r["points"]) for r in ana["rods"]) and
      all(len(m["motion"]) == len(ana["rods"]) for m in ana["modes"]) and
      rel(max(max(r["displacement"]) for r in ana["rods"]), ana["max_displacement"]) < 1e-8, nv)
st, body = request("POST", "/api/deploy", {"angle": 60, "id": 24})
check("after the analysis the design deploys unloaded as before", st == 200 and rel(body["energy"], dep["energy"]) < 1e-12,
      (st, body.get("energy"), dep.get("energy")))

# optimization towards a surface: 6 iterations (the first trial steps are shortened until a trial equilibrium
# converges in its Newton budget), progress per iteration, the result becomes the design
obj = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "optimize", "dome.obj")).read()
st, s0 = request("GET", "/api/session")
st, body = request("POST", "/api/job", {"kind": "optimize", "target": {"obj": obj}, "max_iterations": 6, "id": 25})
check("an optimization starts (202)", st == 202 and body.get("kind") == "optimize", (st, body))
st2, busy = request("POST", "/api/deploy", {"angle": 50, "id": 26})
st, job, seen = wait_job()
check("a deployment during a job is 409 busy", st2 == 409 and busy.get("status") == "busy", (st2, busy))
its = sorted({p["iteration"] for p in seen if p.get("stage") == "optimize"})
check("the optimization ends done, reporting iterations with their terms", st == 200 and job.get("state") == "done" and
      len(its) >= 1 and all("target" in p["terms"] for p in seen if p.get("stage") == "optimize"), (job, seen[-3:]))
st, opt = request("GET", "/api/job/result")
h = opt.get("history", [])
check("the objective went down", st == 200 and len(h) >= 2 and h[-1][1] < h[0][1], (st, h))
check("per-vertex deviation from the target", all(len(r["deviation"]) * 3 == len(r["points"]) for r in opt["rods"]) and
      abs(max(opt["joint_deviation"]) - opt["max_deviation"]) < 1e-15, opt.get("max_deviation"))
check("the optimized design is the new base design", opt["summary"]["revision"] == s0["revision"] + 1 and
      opt["summary"]["edits"] == [], (opt.get("summary"), s0))
st, body = request("POST", "/api/deploy", {"angle": opt["angle_deg"], "id": 27})
check("its deployed state is the one shown", st == 200 and body["steps"] == 0 and
      rel(body["energy"], opt["energy"]) < 1e-12, (st, body.get("energy"), opt.get("energy")))

# cancel: a long optimization stopped at once leaves the design as it was
st, s1 = request("GET", "/api/session")
st, body = request("POST", "/api/job", {"kind": "optimize", "target": {"obj": obj}, "max_iterations": 500,
                                        "w_target": 10, "id": 28})
st, body = request("DELETE", "/api/job")
check("DELETE /api/job asks the job to stop", st == 200 and body.get("state") in ("cancelling", "cancelled"), (st, body))
st, job, seen = wait_job()
check("the job is cancelled", st == 200 and job.get("state") == "cancelled" and job.get("status") == "cancelled", (st, job))
st, body = request("GET", "/api/job/result")
check("a cancelled job's result is 409", st == 409 and body.get("status") == "cancelled", (st, body))
st, s2 = request("GET", "/api/session")
check("a cancelled optimization leaves the design", s2.get("revision") == s1.get("revision"), (s1, s2))

# towards the deployed state of another design with the same joints (the edited design of the same family)
st, other = request("POST", "/api/job", {"kind": "optimize", "target": {"design": {"format": "x"}}})
check("a target design that does not load is 400", st == 400 and "target.design" in other.get("error", ""), (st, other))
target = json.loads(design_text)
st, body = request("POST", "/api/job", {"kind": "optimize", "target": {"design": target}, "max_iterations": 1, "id": 29})
st, job, seen = wait_job()
st, body = request("GET", "/api/job/result")
check("an optimization towards another design's deployed state", st == 200 and body.get("kind") == "optimize" and
      len(body.get("joint_deviation", [])) == s2["joints"], (st, str(body)[:300]))

# inverse design: the flat layout of a surface, as `cshell flatten` writes it
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")
surf = json.load(open(os.path.join(root, "surfaces", "dome.json")))
for bad, what in [({"kind": "flatten"}, "surface"), ({"kind": "flatten", "surface": {"surface": surf}, "rows": 1}, "rows"),
                  ({"kind": "flatten", "surface": {"surface": surf}, "topology": "c"}, "topology"),
                  ({"kind": "flatten", "surface": {"surface": {"format": "cshell.surface/1"}}}, "surface.surface"),
                  ({"kind": "flatten", "surface": {"obj": "v 0 0 0\n"}}, "surface.obj"),
                  ({"kind": "flatten", "surface": {"surface": surf}, "design": {"width": -1}}, "design.width")]:
    st, body = request("POST", "/api/job", bad)
    check("a bad flatten request (%s) is 400 naming it" % what, st == 400 and what in body.get("error", ""), (st, body))
st, s3 = request("GET", "/api/session")
st, body = request("POST", "/api/job", {"kind": "flatten", "surface": {"surface": surf}, "rows": 6, "cols": 6,
                                        "max_iterations": 40, "id": 30})
check("a flattening starts (202)", st == 202 and body.get("kind") == "flatten", (st, body))
st, job, seen = wait_job()
st, flat = request("GET", "/api/job/result")
# (its 40 iterations may end between two polls: the cancelled flattening below sees their progress)
check("the flattening ends done after its iterations", st == 200 and job.get("state") == "done" and
      flat.get("iterations") == 40 and flat["objective"]["end"] < 0.01 * flat["objective"]["start"], (st, str(flat)[:300], seen[-2:]))
check("the flat layout is the new base design", flat["summary"]["revision"] == s3["revision"] + 1 and
      flat["summary"]["joints"] == 36, flat.get("summary"))
st, mine = request("GET", "/api/export/design.json")
fpath = os.path.join(WORK, "flat_cli.json")
subprocess.run([TOOL, "flatten", os.path.join(root, "surfaces", "dome.json"), "--rows", "6", "--cols", "6",
                "--max-iterations", "40", "-o", fpath], check=False, stderr=subprocess.DEVNULL)
cli_design = json.load(open(fpath))
dn = max(abs(a - b) for p, q in zip(mine["nodes"], cli_design["nodes"]) for a, b in zip(p, q))
print("api: flattened nodes vs cshell flatten: largest difference %.3g m" % dn)
check("the flattened layout equals cshell flatten's (nodes within 1e-12 m, same curves and deployment angle)",
      len(mine["nodes"]) == len(cli_design["nodes"]) and dn < 1e-12 and mine["curves"] == cli_design["curves"] and
      abs(mine["deployment"]["angle_deg"] - cli_design["deployment"]["angle_deg"]) < 1e-9,
      (dn, mine.get("deployment"), cli_design.get("deployment")))
st, body = request("POST", "/api/deploy", {"angle": flat["angle_deg"], "id": 31})
check("the flattened design deploys to the surface's mean angle", st == 200 and abs(body["angle_deg"] - flat["angle_deg"]) < 1e-9,
      (st, str(body)[:200]))
st, body = request("POST", "/api/job", {"kind": "flatten", "surface": {"surface": surf}, "max_iterations": 1000, "id": 32})
t0 = time.time()
while time.time() - t0 < 120:
    st, b = request("GET", "/api/job")
    p = b.get("progress") or {}
    if b.get("state") != "running" or (p.get("stage") == "planarize" and p.get("iteration", 0) > 0):
        break
    time.sleep(0.05)
request("DELETE", "/api/job")
st, job, seen = wait_job()
check("a flattening reports its iterations and stops when cancelled", p.get("stage") == "planarize" and
      p.get("iteration", 0) > 0 and job.get("state") == "cancelled", (p, job))

# inverse design as one job (`cshell inverse`): the planarization, then the optimization of its layout
# towards the same surface; progress of both stages, the result against `cshell inverse`
for bad, what in [({"kind": "inverse"}, "surface"),
                  ({"kind": "inverse", "surface": {"surface": surf}, "flatten_max_iterations": 0}, "flatten_max_iterations"),
                  ({"kind": "inverse", "surface": {"surface": surf}, "max_iterations": 0}, "max_iterations"),
                  ({"kind": "inverse", "surface": {"surface": surf}, "target_cells": 1}, "target_cells"),
                  ({"kind": "inverse", "surface": {"surface": surf}, "angle": 200}, "angle")]:
    st, body = request("POST", "/api/job", bad)
    check("a bad inverse request (%s) is 400 naming it" % what, st == 400 and what in body.get("error", ""), (st, body))
st, s4 = request("GET", "/api/session")
inv_req = {"kind": "inverse", "surface": {"surface": surf}, "rows": 6, "cols": 6, "flatten_max_iterations": 40,
           "max_iterations": 3, "id": 33}
st, body = request("POST", "/api/job", inv_req)
check("an inverse design starts (202)", st == 202 and body.get("kind") == "inverse", (st, body))
st, job, seen = wait_job()
st, inv = request("GET", "/api/job/result")
# (40 flattening iterations may end between two polls: the cancelled runs below see that stage's progress)
stages = [p.get("stage") for p in seen]
check("the inverse design ends done, reporting its optimization's iterations", st == 200 and job.get("state") == "done" and
      any(p.get("stage") == "optimize" and p.get("iteration", 0) > 0 for p in seen) and
      "flatten" not in stages[stages.index("optimize"):], (st, job.get("state"), sorted(set(map(str, stages)))))
check("its result: the optimized design with its deviation and the planarization",
      inv.get("kind") == "inverse" and inv.get("field") == "deviation" and inv["flatten"]["iterations"] == 40 and
      inv["flatten"]["reachable"] is True and inv["iterations"] == 3 and
      all(len(r["deviation"]) * 3 == len(r["points"]) for r in inv["rods"]) and
      inv["summary"]["revision"] == s4["revision"] + 1 and inv["summary"]["joints"] == 36, str(inv)[:300])
ipath = os.path.join(WORK, "inverse_cli")
subprocess.run([TOOL, "inverse", os.path.join(root, "surfaces", "dome.json"), "--rows", "6", "--cols", "6",
                "--flatten-max-iterations", "40", "--max-iterations", "3", "-o", ipath], check=False, stderr=subprocess.DEVNULL)
cli_rep = json.load(open(os.path.join(ipath, "report.json")))
cli_opt = json.load(open(os.path.join(ipath, "optimized.json")))
st, mine = request("GET", "/api/export/design.json")
j0, j1 = rel(inv["history"][0][1], cli_rep["initial"]["objective"]), rel(inv["history"][-1][1], cli_rep["final"]["objective"])
dn = max(abs(a - b) for p, q in zip(mine["nodes"], cli_opt["nodes"]) for a, b in zip(p, q))
print("api: inverse vs cshell inverse: objective at the start %.3g, at the end %.3g (relative), nodes %.3g m" % (j0, j1, dn))
print("api: inverse: shown state %s, aligned onto the optimizer's by %.3g m rms; max deviation %.4g m (cshell inverse: %s)"
      % (inv.get("state"), inv.get("aligned_rms", -1), inv.get("max_deviation", -1), cli_rep["final"].get("max_deviation")))
check("the inverse design equals cshell inverse's (objectives within 1e-12, optimized nodes within 1e-12 m)",
      j0 < 1e-12 and j1 < 1e-12 and len(mine["nodes"]) == len(cli_opt["nodes"]) and dn < 1e-12, (j0, j1, dn))
st, body = request("POST", "/api/deploy", {"angle": inv["angle_deg"], "id": 34})
check("its deployed state is the one shown", st == 200 and body["steps"] == 0 and rel(body["energy"], inv["energy"]) < 1e-12,
      (st, body.get("energy"), inv.get("energy")))
# cancelled in either stage: the design as before the job
for where, req in [("flatten", dict(inv_req, flatten_max_iterations=1000, id=35)),
                   ("optimize", dict(inv_req, max_iterations=500, w_target=10, id=36))]:
    st, s5 = request("GET", "/api/session")
    st, body = request("POST", "/api/job", req)
    t0 = time.time()
    while time.time() - t0 < 120:
        st, b = request("GET", "/api/job")
        p = b.get("progress") or {}
        if b.get("state") != "running" or (p.get("stage") == where and p.get("iteration", 0) > 0):
            break
        time.sleep(0.05)
    request("DELETE", "/api/job")
    st, job, seen = wait_job()
    st, s6 = request("GET", "/api/session")
    check("an inverse design reports its %s stage's iterations and, cancelled there, stops, the design unchanged" % where,
          p.get("stage") == where and p.get("iteration", 0) > 0 and job.get("state") == "cancelled" and
          s6.get("revision") == s5.get("revision"), (p, job.get("state"), s5.get("revision"), s6.get("revision")))

# an analysis cancelled within its load ramp (each ramp step a Newton solve and an eigen-solve): it stops
# within a Newton iteration, not at the end of the stage (about 9 s on this design), and the server goes on
st, body = request("POST", "/api/generate", {"family": "lattice", "options": {"nx": 10, "ny": 10, "dx": 0.05, "dy": 0.05},
                                             "edits": ["mobius:height=0.1,rx=20,ry=10"],
                                             "design": {"deploy_angle": 60, "deploy_steps": 10}, "id": 37})
st, dep10 = request("POST", "/api/deploy", {"angle": 60, "id": 38})
for bad, what in [({"kind": "analyze", "ramp": 1}, "ramp"), ({"kind": "analyze", "ramp": True, "ramp_max": -1}, "ramp_max")]:
    st, body = request("POST", "/api/job", bad)
    check("a bad analysis request (%s) is 400 naming it" % what, st == 400 and what in body.get("error", ""), (st, body))
st, body = request("POST", "/api/job", {"kind": "analyze", "modes": 20, "ramp": True, "id": 39})
t0 = time.time()
stage_seen = None
while time.time() - t0 < 120:
    st, b = request("GET", "/api/job")
    stage_seen = (b.get("progress") or {}).get("stage")
    if b.get("state") != "running" or stage_seen == "ramp":
        break
    time.sleep(0.05)
time.sleep(1.0)
t1 = time.time()
request("DELETE", "/api/job")
while time.time() - t1 < 120:
    st, b = request("GET", "/api/job")
    if b.get("state") not in ("running", "cancelling"):
        break
    time.sleep(0.01)
lag = time.time() - t1
print("api: an analysis cancelled in its load ramp stopped %.3f s after DELETE /api/job" % lag)
check("an analysis cancelled within its load ramp stops within 1 s", stage_seen == "ramp" and b.get("state") == "cancelled" and
      lag < 1.0, (stage_seen, b.get("state"), lag))
st, body = request("POST", "/api/deploy", {"angle": 60, "id": 40})
check("after it the server answers, the design as before", st == 200 and body["steps"] == 0 and
      rel(body["energy"], dep10["energy"]) < 1e-12, (st, body.get("energy"), dep10.get("energy")))

print("api: %d failures" % len(failures))
sys.exit(1 if failures else 0)
