#!/usr/bin/env bash
# The README's results command: every controller on every suite case (ftnav suite all), the
# table written to docs/results/ and spliced into README.md between the results markers; then
# the speed-limited controllers at one speed limit (ftnav suite matched) into
# docs/results/matched/ and between the matched markers; then every controller among obstacles
# (ftnav suite obstacles) into docs/results/obstacles/ and between the obstacles markers.
# Takes about 40 minutes on 2 cores (the matched part 20). Usage: scripts/results.sh [CONTROLLERS] [PARTS]
# (PARTS: a comma-separated subset of results,matched,obstacles; default all three). With
# CONTROLLERS (comma-separated; "" for every one) only their rows are rerun and replace their
# stored rows, the others kept (suites are deterministic: a controller whose code did not change
# gives the same rows); the machine line says which rows come from which commit.
# Over MPI ranks (docs/scale-out.md), the same tables: FTNAV_MPIRUN="mpirun -q -np 16 --hostfile
# hosts" scripts/results.sh (the launcher and its options, put before every suite).
set -euo pipefail
cd "$(dirname "$0")/.."
controllers="${1:-}"  # empty: every controller, tables written anew
scripts/setup.sh
scripts/build.sh
ftnav=build/release/apps/ftnav
read -r -a launch <<< "${FTNAV_MPIRUN:-}"  # empty: one process
suite() { "${launch[@]}" "$ftnav" suite "$@"; }
parts="${2:-results,matched,obstacles}"
has() { [[ ",$parts," == *",$1,"* ]]; }
# one part: every controller of its list (the stored tables replaced), or those of CONTROLLERS
# in it, whose rows replace their stored rows (scripts/merge-rows.py; the others kept)
refreshed=""
run_part() {  # NAME SUITE DIR CONTROLLERS
  if [ -z "$controllers" ]; then suite "$2" --controllers "$4" --out "$3"; return; fi
  local mine tmp
  mine=$(tr ',' '\n' <<< "$controllers" | grep -Fx -f <(tr ',' '\n' <<< "$4") | paste -sd, -)
  [ -n "$mine" ] || return 0
  # every controller of the part named: the tables written anew, as without CONTROLLERS
  if [ "$(tr ',' '\n' <<< "$mine" | sort | paste -sd,)" = "$(tr ',' '\n' <<< "$4" | sort | paste -sd,)" ]; then
    suite "$2" --controllers "$4" --out "$3"
    return
  fi
  tmp=$(mktemp -d)
  suite "$2" --controllers "$mine" --out "$tmp"
  /usr/bin/python3 scripts/merge-rows.py "$3" "$tmp" > /dev/null
  rm -rf "$tmp"
  refreshed="$refreshed,$1"
  eval "rerun_$1=\$mine"  # the controllers whose rows were rerun, for the machine line
}
every=lbf-paper,gradient,lbf,orca,cbf-qp,apf
if has results; then run_part results all docs/results "$every"; fi
if has matched; then run_part matched matched docs/results/matched lbf,orca,cbf-qp,apf; fi
if has obstacles; then run_part obstacles obstacles docs/results/obstacles "$every"; fi
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
machine="Machine: $(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -1), $(nproc) cores;"\
" ftnav $("$ftnav" --version | cut -d' ' -f2), commit $commit."
[ ${#launch[@]} -eq 0 ] || machine="$machine Over MPI: ${launch[*]}."
for part in results matched obstacles; do
  has "$part" || continue
  dir=docs/results
  [ "$part" = results ] || dir=docs/results/$part
  line="$machine"
  if [[ ",$refreshed," == *",$part,"* ]]; then
    # the rows kept come from the commit the stored table names
    before=$(head -1 "$dir/README-table.md" | grep -o 'commit [0-9a-f]*' | tail -1 | cut -d' ' -f2)
    rerun="rerun_$part"
    line="${machine%.} for the rows of ${!rerun}; the other rows as stored at commit ${before:-unknown} (scripts/merge-rows.py)."
  fi
  if [ "$part" = matched ]; then
    # one line per case and limit, a cell per controller (the full table: docs/results/matched/table.md)
    { echo "$line"; echo; /usr/bin/python3 scripts/matched-pivot.py "$dir/table.csv"; } > "$dir/README-table.md"
  else
    { echo "$line"; echo; cat "$dir/table.md"; } > "$dir/README-table.md"
  fi
  /usr/bin/python3 - "$part" "$dir/README-table.md" <<'PY'
import re, sys
part, table = sys.argv[1], open(sys.argv[2]).read()
readme = open("README.md").read()
begin, end = "<!-- %s:begin -->" % part, "<!-- %s:end -->" % part
new, n = re.subn(re.escape(begin) + ".*?" + re.escape(end), begin + "\n" + table + "\n" + end, readme, flags=re.S)
if n != 1:
    raise SystemExit("README.md: the %s markers are missing" % part)
open("README.md.tmp", "w").write(new)
PY
  mv README.md.tmp README.md
done
echo "results: docs/results/{,matched/,obstacles/}table.md ($parts), README.md updated"
