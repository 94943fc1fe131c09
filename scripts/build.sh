#!/usr/bin/env bash
# Installs the Debian packages (if missing), configures and builds btfkit in build/.
# BTF_WERROR=ON (as CI sets it) makes compiler warnings errors.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBTF_WERROR="${BTF_WERROR:-OFF}" >/dev/null
cmake --build build -j"$(nproc)"
