#!/usr/bin/env bash
# The README's results command: every controller on every suite case (ftnav suite all), the
# table written to docs/results/ and spliced into README.md between the results markers; then
# the speed-limited controllers at one speed limit (ftnav suite matched) into
# docs/results/matched/ and between the matched markers; then every controller among obstacles
# (ftnav suite obstacles) into docs/results/obstacles/ and between the obstacles markers.
# Takes about 40 minutes on 2 cores (the matched part 20). Usage: scripts/results.sh [CONTROLLERS] [PARTS]
# (PARTS: a comma-separated subset of results,matched,obstacles; default all three)
# Over MPI ranks (docs/scale-out.md), the same tables: FTNAV_MPIRUN="mpirun -q -np 16 --hostfile
# hosts" scripts/results.sh (the launcher and its options, put before every suite).
set -euo pipefail
cd "$(dirname "$0")/.."
controllers="${1:-lbf-paper,gradient,lbf,orca,cbf-qp,apf}"
scripts/setup.sh
scripts/build.sh
ftnav=build/release/apps/ftnav
read -r -a launch <<< "${FTNAV_MPIRUN:-}"  # empty: one process
suite() { "${launch[@]}" "$ftnav" suite "$@"; }
parts="${2:-results,matched,obstacles}"
has() { [[ ",$parts," == *",$1,"* ]]; }
if has results; then suite all --controllers "$controllers" --out docs/results; fi
if has matched; then suite matched --controllers lbf,orca,cbf-qp,apf --out docs/results/matched; fi
if has obstacles; then suite obstacles --controllers "$controllers" --out docs/results/obstacles; fi
machine="Machine: $(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -1), $(nproc) cores;"\
" ftnav $("$ftnav" --version | cut -d' ' -f2), commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)."
[ ${#launch[@]} -eq 0 ] || machine="$machine Over MPI: ${launch[*]}."
for part in results matched obstacles; do
  has "$part" || continue
  dir=docs/results
  [ "$part" = results ] || dir=docs/results/$part
  if [ "$part" = matched ]; then
    # one line per case and limit, a cell per controller (the full table: docs/results/matched/table.md)
    { echo "$machine"; echo; /usr/bin/python3 scripts/matched-pivot.py "$dir/table.csv"; } > "$dir/README-table.md"
  else
    { echo "$machine"; echo; cat "$dir/table.md"; } > "$dir/README-table.md"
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
