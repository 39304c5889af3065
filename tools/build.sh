#!/usr/bin/env bash
# Sets up, then builds segsweep (Release) into build/. Extra arguments go to cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
mkdir -p build
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" > build/cmake.log 2>&1 || { cat build/cmake.log; exit 1; }
cmake --build build -j"$(nproc)"
