#!/usr/bin/env bash
# The figures of the README: both paper examples (paper section V) with the paper's
# controller (lbf-paper) and ours (lbf), each plotted by `ftnav plot`, then the chosen PNGs
# copied into FIGURES (default out/figures; scripts/paper-examples.sh --update-docs sets
# docs/figures, the README's). Builds nothing: FTNAV is the built tool (default
# build/release/apps/ftnav). Runs go to out/<example>-<controller>/.
set -euo pipefail
cd "$(dirname "$0")/.."
FTNAV=${FTNAV:-build/release/apps/ftnav}
FIGURES=${FIGURES:-out/figures}
if [ ! -x "$FTNAV" ]; then
  echo "error: $FTNAV: no such executable; build first (scripts/build.sh) or set FTNAV" >&2
  exit 1
fi
mkdir -p "$FIGURES"
for example in paper-example-1 paper-example-2; do
  for controller in lbf-paper lbf; do
    dir=out/$example-$controller
    # every 20th state: 0.02 s (example 1, dt 1e-3 s) or 0.04 s (example 2, dt 2e-3 s)
    "$FTNAV" run "$example" --controller "$controller" --out "$dir" --record-every 20
    "$FTNAV" plot "$dir" --quiet
    for figure in distances snapshots barrier; do
      cp "$dir/$figure.png" "$FIGURES/$example-$controller-$figure.png"
    done
  done
done
ls -l "$FIGURES"/*.png
