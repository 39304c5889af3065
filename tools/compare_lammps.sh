#!/usr/bin/env bash
# segsweep against LAMMPS on the paper scene, in one sitting, alternating the
# two ROUNDS times so that load on a shared machine hits both alike. Prints
# each measurement and the ratio of the medians. Needs Debian's lammps.
# CORES > 1 runs segsweep on that many threads and LAMMPS on that many MPI
# ranks (tools/lammps/run_bench.sh).
#
#   bash tools/compare_lammps.sh [ROUNDS=3] [STEPS=20000] [CORES=1]
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-3}
steps=${2:-20000}
cores=${3:-1}
command -v lmp >/dev/null || { echo "compare_lammps.sh: needs lmp (apt-get install lammps)" >&2; exit 1; }
[ -x build/segsweep ] || bash tools/build.sh

ours=(); theirs=()
for r in $(seq "$rounds"); do
  rate=$(OMP_NUM_THREADS="$cores" ./build/segsweep bench --threads "$cores" --steps "$steps" --json |
         /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["runs"][0]["particle_steps_per_second"])')
  ours+=("$rate")
  # "" leaves the settling steps at run_bench.sh's own default.
  lrate=$(bash tools/lammps/run_bench.sh 1000 "$steps" "" "$cores" 2>/dev/null | sed -E 's/.*particle_steps_per_second=([^ ]+).*/\1/')
  theirs+=("$lrate")
  echo "round $r: segsweep $rate, lammps $lrate particle-steps/s"
done
/usr/bin/python3 - "${ours[*]}" "${theirs[*]}" <<'PY'
import statistics, sys
ours = [float(x) for x in sys.argv[1].split()]
theirs = [float(x) for x in sys.argv[2].split()]
a, b = statistics.median(ours), statistics.median(theirs)
print(f"median: segsweep {a:.3g}, lammps {b:.3g} particle-steps/s; ratio {a / b:.2f}")
PY
