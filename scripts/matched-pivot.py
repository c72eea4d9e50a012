#!/usr/bin/env python3
"""The matched suite's table.csv as one line per case and speed limit, one cell per controller:
success, median / max makespan [s], median arrival / settling bound, path / straight, deadlock
detections. Used by scripts/results.sh for the README. Usage: matched-pivot.py TABLE_CSV"""
import csv
import sys


def num(text, digits=3):
    if text == "":
        return "—"
    x = float(text)
    return "%.*g" % (digits, x)


def cell(r):
    success = "%d %%" % round(100 * float(r["success_rate"]))
    makespan = "—" if r["median_makespan"] == "" else "%s / %s s" % (num(r["median_makespan"]), num(r["max_makespan"]))
    return " · ".join([success, makespan, num(r["arrival_over_bound"]), num(r["path_ratio"]), r["deadlocks_detected"]])


rows = list(csv.DictReader(open(sys.argv[1])))
controllers, groups, at = [], [], {}
for r in rows:
    if r["controller"] not in controllers:
        controllers.append(r["controller"])
    if r["group"] not in groups:
        groups.append(r["group"])
    at[(r["group"], r["controller"])] = r
print("Each cell: success · makespan median / max · arrival / bound (median) · path / straight · "
      "deadlock detections.")
print()
print("| case, limit | cases | " + " | ".join(controllers) + " |")
print("|---|---|" + "---|" * len(controllers))
for g in groups:
    cases = next(at[(g, c)]["cases"] for c in controllers if (g, c) in at)
    print("| %s | %s | %s |" % (g, cases, " | ".join(cell(at[(g, c)]) if (g, c) in at else "" for c in controllers)))
