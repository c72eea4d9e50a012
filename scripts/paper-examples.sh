#!/usr/bin/env bash
# The README's main command: set up, build, run both paper examples with the paper's
# controller (lbf-paper), its gradient-only ablation and the well-posed lbf, draw the paper's
# figures for lbf-paper and lbf (scripts/figures.sh, which runs those two), and check each
# recorded run with `ftnav verify`. Outputs: out/<example>-<controller>/ and out/figures/;
# with --update-docs the figures replace the README's, docs/figures/ (tracked files).
# Sets up the machine (scripts/setup.sh, apt) only when there is no build yet.
set -euo pipefail
cd "$(dirname "$0")/.."
figures=out/figures
case "${1:-}" in
  --update-docs) figures=docs/figures ;;
  "") ;;
  *) echo "usage: scripts/paper-examples.sh [--update-docs]" >&2; exit 2 ;;
esac
ftnav=build/release/apps/ftnav
[ -x "$ftnav" ] || scripts/setup.sh
scripts/build.sh
FTNAV=$ftnav FIGURES=$figures scripts/figures.sh
for example in paper-example-1 paper-example-2; do
  "$ftnav" run "$example" --controller gradient --out "out/$example-gradient" --record-every 20
  for controller in lbf-paper gradient lbf; do
    # exit 3 means the run failed a check: that is a result here, not an error of the script
    "$ftnav" verify "out/$example-$controller" --worst 2 || true
  done
done
