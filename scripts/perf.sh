#!/usr/bin/env bash
# The README's performance command: `ftnav bench` over the cases the scale issue names
# (lbf on random-N, N = 10^3 .. 10^6 in 2D and 10^4 in 3D; every controller at 10^5; orca on
# circle-N; lbf and orca on rvo2-circle-N, RVO2's own Circle at N agents), for 1 and 2 threads, into docs/performance/bench.csv and a table spliced into
# README.md between the perf markers. Run it on a quiet machine: it times wall-clock steps.
# Takes about 10 minutes on 2 cores. Usage: scripts/perf.sh
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
ftnav=build/release/apps/ftnav
out=docs/performance
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bench() { "$ftnav" bench --quiet --threads 1,2 --repeats 3 "$@"; }
bench --controllers lbf --scenarios random --sizes 1000,10000,100000 --steps 20 --out "$tmp/1.csv"
bench --controllers lbf --scenarios random --sizes 1000000 --steps 5 --warmup 2 --out "$tmp/2.csv"
bench --controllers lbf --scenarios random --sizes 10000 --dimensions 3 --steps 10 --out "$tmp/3.csv"
bench --controllers lbf-paper,gradient,orca,cbf-qp,apf --scenarios random --sizes 100000 --steps 10 --out "$tmp/4.csv"
bench --controllers orca --scenarios circle --sizes 1000,100000 --steps 10 --out "$tmp/5.csv"
bench --controllers lbf,orca --scenarios rvo2-circle --sizes 10000,100000 --steps 20 --warmup 10 --out "$tmp/6.csv"
{ head -1 "$tmp/1.csv"; for f in "$tmp"/[1-6].csv; do tail -n +2 "$f"; done; } > "$out/bench.csv.tmp"
mv "$out/bench.csv.tmp" "$out/bench.csv"
load=$(cut -d' ' -f1-3 /proc/loadavg)
/usr/bin/python3 - "$out/bench.csv" "$load" <<'PY'
import csv, re, sys
rows = list(csv.DictReader(open(sys.argv[1])))
r0 = rows[0]
lines = ["Machine: %s, %s; %s %s, ftnav %s; load average after the run: %s. "
         "Median of 3 repeats of timed steps after warm-up (`ftnav bench`); state B/agent counts "
         "every array the simulation holds, statics included."
         % (r0["cpu"], r0["host"], r0["compiler"], r0["flags"].split()[0], r0["version"], sys.argv[2]),
         "",
         "| scenario | work | dim | N | controller | threads | agent-steps/s | ns / agent-step (wall) | CPU ns / agent-step | state B / agent | note |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
# what each family's steps are (src/builtin.cpp): the rows compare like with like only within a family
work = {"random-N": "uniform starts and goals, disk R = max(98, 5 sqrt N) m, dt 2e-3 s, paper parameters",
        "circle-N": "antipodal swap, neighbours 3 m apart, dt 1e-3 s, a fence of statics; orca: 10 neighbours within 15 m",
        "rvo2-circle-N": "RVO2's Circle at N: radius 0.8 N m, r 1.5 m, dt 0.25 s, 2 m/s; orca: its parameters"}
for r in rows:
    lines.append("| %s | %s | %s | %s | %s | %s | %.3g | %.0f | %.0f | %.0f | %s |" % (
        r["scenario"], work.get(r["scenario"], ""), r["dimension"], r["N"], r["controller"], r["threads"],
        float(r["agent_steps_per_second"]), float(r["ns_per_agent_step"]),
        float(r["cpu_ns_per_agent_step"]), float(r["state_bytes_per_agent"]), r["note"]))
table = "\n".join(lines)
open("docs/performance/README-table.md", "w").write(table + "\n")
begin, end = "<!-- perf:begin -->", "<!-- perf:end -->"
for doc in ("README.md", "docs/performance.md"):
    text = open(doc).read()
    new, n = re.subn(re.escape(begin) + ".*?" + re.escape(end), begin + "\n" + table + "\n" + end, text, flags=re.S)
    if n != 1:
        raise SystemExit(doc + ": the perf markers are missing")
    open(doc + ".tmp", "w").write(new)
PY
mv README.md.tmp README.md
mv docs/performance.md.tmp docs/performance.md
echo "perf: $out/bench.csv, README.md and docs/performance.md updated"
