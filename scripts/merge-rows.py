#!/usr/bin/python3
"""Refresh some controllers' rows of a stored suite's tables: merge-rows.py STORED NEW.

STORED and NEW are directories written by `ftnav suite` (table.csv, cases.csv, table.md). The
rows of every controller that NEW holds replace that controller's rows of STORED, in STORED's
order; the other controllers' rows stay as they are. Suites are deterministic (the same case,
controller and build give the same row but for wall-clock columns), so rerunning only the
controllers whose code changed gives the tables a full rerun would. scripts/results.sh calls it
when given a list of controllers. A row of NEW that STORED lacks (a new case) is an error: rerun
the whole suite then.
"""
import csv
import hashlib
import io
import json
import os
import sys


def csv_rows(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def merge_csv(stored, new, key_columns):
    old, fresh = csv_rows(stored), csv_rows(new)
    if old[0] != fresh[0]:
        raise SystemExit(f"{stored}: its columns differ from {new}'s: rerun the whole suite")
    header = old[0]
    keys = [header.index(c) for c in key_columns if c in header]
    key = lambda row: tuple(row[k] for k in keys)
    replaced = {key(r): r for r in fresh[1:]}
    controllers = {r[0] for r in fresh[1:]}
    out, used = [header], set()
    for r in old[1:]:
        if r[0] in controllers:
            if key(r) not in replaced:
                raise SystemExit(f"{stored}: row {key(r)} is not in {new}: rerun the whole suite")
            r = replaced[key(r)]
            used.add(key(r))
        out.append(r)
    missing = set(replaced) - used
    if missing:
        raise SystemExit(f"{new}: rows {sorted(missing)[:3]} are not in {stored}: rerun the whole suite")
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerows(out)
    return text.getvalue(), controllers


def merge_md(stored, new, controllers):
    """table.md: one row per (controller, group), its first cell 'controller — group'."""
    def first_cell(line):
        return line.split("|")[1].strip() if line.startswith("| ") else None

    fresh = {first_cell(l): l for l in open(new).read().splitlines() if first_cell(l)}
    out = []
    for line in open(stored).read().splitlines():
        cell = first_cell(line)
        if cell and cell.split(" — ")[0] in controllers:
            if cell not in fresh:
                raise SystemExit(f"{stored}: row '{cell}' is not in {new}: rerun the whole suite")
            line = fresh[cell]
        out.append(line)
    return "\n".join(out) + "\n"


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    try:
        merge(*sys.argv[1:])
    except (OSError, csv.Error, json.JSONDecodeError, IndexError) as e:
        raise SystemExit(f"merge-rows.py: {e}")  # one line; nothing was written under a final name


def merge(stored, new):
    table, controllers = merge_csv(os.path.join(stored, "table.csv"), os.path.join(new, "table.csv"),
                                   ["controller", "group"])
    cases, _ = merge_csv(os.path.join(stored, "cases.csv"), os.path.join(new, "cases.csv"),
                         ["controller", "group", "scenario", "settings"])
    md = merge_md(os.path.join(stored, "table.md"), os.path.join(new, "table.md"), controllers)
    # every file checked before any is written: nothing half-merged
    for name, text in (("table.csv", table), ("cases.csv", cases), ("table.md", md)):
        with open(os.path.join(stored, name + ".tmp"), "w") as f:
            f.write(text)
    for name in ("table.csv", "cases.csv", "table.md"):
        os.replace(os.path.join(stored, name + ".tmp"), os.path.join(stored, name))
    # run.json lists each file's size and SHA-256: those of the merged files
    run = os.path.join(stored, "run.json")
    if os.path.exists(run):
        doc = json.load(open(run))
        for name in doc.get("files", {}):
            data = open(os.path.join(stored, name), "rb").read()
            doc["files"][name] = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        with open(run + ".tmp", "w") as f:
            json.dump(doc, f, indent=2)
            f.write("\n")
        os.replace(run + ".tmp", run)
    print(",".join(sorted(controllers)))


if __name__ == "__main__":
    main()
