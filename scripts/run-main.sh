#!/usr/bin/env bash
# The README's main command: set up, build, and run the main job on the built-in defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
./build/bin/btf pipeline --out out/pipeline
