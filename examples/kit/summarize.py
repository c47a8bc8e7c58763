"""The table of docs/kit.md "Ten designs, one kit" from the runs of run_examples.sh:
python3 examples/kit/summarize.py OUTDIR PARTS...  (OUTDIR/partsM/{kit.json,report.json}, the
seconds from OUTDIR/sweep.csv).

Per kit: Σ F over the designs from the kit (report.json "final", the stages' tracked equilibria,
and "initial" for reference), the largest rms deviation of a design from its curved original (%
of the diagonal; tracked, and kit.json's deployed afresh) and the mean of the latter, the parts in use of each kind (of
those asked for), the pieces (elements) to make, and the mean Jaccard index of the sets of linear
and end parts that two designs use (1: every pair of designs uses the same parts). Then per kit
the projection of the new design n01 onto it (OUTDIR/projectM): F and the rms deviation of the
rationalized design (before) and on the kit's parts (after; tracked, and deployed afresh), the
kit's parts it uses and the time."""
import csv
import itertools
import json
import os
import sys


def seconds(out, m):
    """The seconds of kit m: its row of OUTDIR/sweep.csv (`cshell kit --sweep`), else OUTDIR/partsM.seconds."""
    table = os.path.join(out, "sweep.csv")
    if os.path.exists(table):
        for r in csv.DictReader(open(table)):
            if r["linear_parts"] == str(m):
                return "%.0f" % float(r["seconds"])
    path = os.path.join(out, "parts%s.seconds" % m)
    return open(path).read().strip() if os.path.exists(path) else "?"


def row(out, m):
    kit = json.load(open(os.path.join(out, "parts%s" % m, "kit.json")))
    rep_path = os.path.join(out, "parts%s" % m, "report.json")
    rep = json.load(open(rep_path)) if os.path.exists(rep_path) else None
    secs = seconds(out, m)
    used = {k: sum(1 for p in kit[k] if p["count"] > 0) for k in ("linear_parts", "end_parts", "angular_parts_deg")}
    asked = {k: len(kit[k]) for k in used}
    pieces = sum(len(d["elements"]) for d in kit["designs"])
    sets = [{(e["kind"], e["part"]) for e in d["elements"] if e["kind"] != "angular"} for d in kit["designs"]]
    pairs = list(itertools.combinations(sets, 2))
    jac = sum(len(a & b) / len(a | b) for a, b in pairs) / len(pairs) if pairs else 1.0
    fresh = max(d["deviation"] for d in kit["designs"])
    mean = sum(d["deviation"] for d in kit["designs"]) / len(kit["designs"])
    F0 = F = tracked = None
    if rep:
        fin = [d["final"] for d in rep["designs"]]
        if all(fin):
            F = sum(x["F"] for x in fin)
            tracked = max(x["rms_deviation"] for x in fin)
        F0 = sum(d["initial"]["F"] for d in rep["designs"] if d["initial"])
    fmt = lambda x, f: "—" if x is None else f % x
    return "| %s | %s | %s | %s | %.2f | %.2f | %d/%d, %d/%d, %d/%d | %d | %.2f | %s |" % (
        m, fmt(F0, "%.3g"), fmt(F, "%.3g"), fmt(tracked and 100 * tracked, "%.2f"), 100 * fresh, 100 * mean,
        used["linear_parts"], asked["linear_parts"], used["end_parts"], asked["end_parts"],
        used["angular_parts_deg"], asked["angular_parts_deg"], pieces, jac, secs)


def project_row(out, m):
    base = os.path.join(out, "project%s" % m)
    kit = json.load(open(os.path.join(base, "kit.json")))
    d = json.load(open(os.path.join(base, "report.json")))["designs"][0]
    secs_path = base + ".seconds"
    secs = open(secs_path).read().strip() if os.path.exists(secs_path) else "?"
    used = sum(1 for k in ("linear_parts", "end_parts", "angular_parts_deg") for p in kit[k] if p["count"] > 0)
    total = sum(len(kit[k]) for k in ("linear_parts", "end_parts", "angular_parts_deg"))
    fin, ini = d["final"], d["initial"]
    fmt = lambda x, f: "—" if x is None else f % x
    return "| %s | %s | %s | %s | %s | %.2f | %d/%d | %s |" % (
        m, fmt(ini and ini["F"], "%.3g"), fmt(fin and fin["F"], "%.3g"), fmt(ini and 100 * ini["rms_deviation"], "%.2f"),
        fmt(fin and 100 * fin["rms_deviation"], "%.2f"), 100 * kit["designs"][0]["deviation"], used, total, secs)


def table(columns, out, parts, sub, need, make_row):
    """A markdown table of the runs OUTDIR/<sub>M that have their file need."""
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for m in parts:
        if os.path.exists(os.path.join(out, "%s%s" % (sub, m), need)):
            print(make_row(out, m))


def main():
    out, parts = sys.argv[1], sys.argv[2:]
    table(["linear parts", "Σ F start", "Σ F on the kit", "max deviation (%)", "max deviation, fresh (%)",
           "mean deviation, fresh (%)", "parts used (linear, end, angular)", "pieces", "Jaccard reuse", "time (s)"],
          out, parts, "parts", "kit.json", row)
    print()
    table(["kit (linear parts)", "F before", "F on the kit", "deviation before (%)", "deviation on the kit (%)",
           "on the kit, fresh (%)", "kit parts used", "time (s)"], out, parts, "project", "report.json", project_row)


if __name__ == "__main__":
    main()
