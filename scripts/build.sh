#!/usr/bin/env bash
# Configures and builds the Release preset (build/release); the tool is build/release/apps/ftnav.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)" >/dev/null
