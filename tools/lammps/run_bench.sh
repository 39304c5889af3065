#!/usr/bin/env bash
# LAMMPS reference benchmark for segsweep (see bench.in).
#
#   bash tools/lammps/run_bench.sh [GRAINS=1000] [STEPS=20000] [SETTLE=50000] [RANKS=1]
#
# Runs LAMMPS on RANKS MPI ranks (mpirun, the box cut across x, each rank
# bound to a core) with one OpenMP thread each and prints
#   lammps particle_steps_per_second=<v> grains=<N> steps=<N>
# where v = (grains + 1 intruder) * steps / loop time of the shaking run,
# taken from LAMMPS's own "Loop time" line. The full LAMMPS log is kept in
# $LAMMPS_BENCH_LOG (default: a temporary file, path printed on stderr).
set -euo pipefail

grains=${1:-1000}
steps=${2:-20000}
settle=${3:-50000}
ranks=${4:-1}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

lmp_bin=${LMP:-lmp}
command -v "$lmp_bin" >/dev/null || { echo "run_bench.sh: '$lmp_bin' not found (apt-get install lammps)" >&2; exit 1; }

log=${LAMMPS_BENCH_LOG:-$(mktemp -t lammps_bench.XXXXXX.log)}
workdir=$(mktemp -d -t lammps_bench.XXXXXX)
trap 'rm -rf "$workdir"' EXIT

export OMP_NUM_THREADS=1
# one rank needs no MPI launcher; -nocite keeps log.cite out of the cwd
launch=("$lmp_bin")
if (( ranks > 1 )); then
  command -v mpirun >/dev/null || { echo "run_bench.sh: RANKS=$ranks needs mpirun (Debian's lammps brings it)" >&2; exit 1; }
  # Open MPI refuses root unless told; a container's CI runs as root.
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  launch=(mpirun -np "$ranks" --bind-to core "$lmp_bin")
fi
(cd "$workdir" && "${launch[@]}" -nocite -in "$here/bench.in" -log "$log" -screen none \
    -var steps "$steps" -var grains "$grains" -var settle "$settle" -var ranks_x "$ranks") || {
  echo "run_bench.sh: lmp failed, see $log" >&2; tail -n 20 "$log" >&2; exit 1; }

# the shaking run is the last "Loop time" line
loop=$(grep '^Loop time of' "$log" | tail -n 1)
secs=$(awk '{print $4}' <<<"$loop")
atoms=$(awk '{print $(NF-1)}' <<<"$loop")
nsteps=$(awk '{print $9}' <<<"$loop")
[[ "$nsteps" == "$steps" ]] || { echo "run_bench.sh: unexpected loop line: $loop" >&2; exit 1; }

grep -E '^(INSERTED|SETTLED|SHAKEN)' "$log" >&2 || true
echo "run_bench.sh: log in $log" >&2
awk -v a="$atoms" -v s="$steps" -v t="$secs" -v g="$grains" \
  'BEGIN { printf "lammps particle_steps_per_second=%.4g grains=%d steps=%d\n", a*s/t, g, s }'
