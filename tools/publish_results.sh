#!/usr/bin/env bash
# Copies what a finished sweep says (spec, manifest, tables, plots) into a
# folder that is committed, without the bulky HDF5 files.
#
#   bash tools/publish_results.sh RESULTS_FOLDER DESTINATION "COMMAND THAT MADE IT"
set -euo pipefail
source=${1:?results folder, e.g. results/fig1}
destination=${2:?destination, e.g. results/paper/fig1}
command=${3:?the command that made the results}
[ -f "$source/summary.csv" ] || { echo "publish_results.sh: $source has no summary.csv; run segsweep summarize first" >&2; exit 1; }
mkdir -p "$destination/plots"
cp "$source/spec.json" "$source/manifest.md" "$source/summary.md" "$source/summary.csv" "$source/summary_jobs.csv" "$destination/"
cp "$source"/plots/*.png "$destination/plots/" 2>/dev/null || true
{
  echo "# How these results were made"
  echo
  echo '```sh'
  echo "$command"
  echo '```'
  echo
  echo "segsweep $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $(date -u +%Y-%m-%d), $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
} > "$destination/COMMAND.md"
echo "published $source -> $destination"
