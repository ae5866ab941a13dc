#!/bin/sh
# The paper's four rates on the r1 Q1/Q1 plug on 2 ranks: side by side (--groups 2, two groups of
# one rank, two rates each), then one after the other on both ranks. Whole-process wall and CPU
# times (user + sys of every rank) go to <workdir>/{grouped,sequential}.time, the runs to
# <workdir>/{grouped,sequential}/; each run has its own swollen-state cache, so both swell.
#   sh benchmarks/measured/groups/run.sh /tmp/groups_bench      (from the repository, venv in .venv)
set -e
repo=$(pwd)
venv=${VENV:-$repo/.venv}
work=${1:-/tmp/groups_bench}
mkdir -p "$work"
cd "$work"
for name in grouped sequential; do
    cat > $name.toml <<TOML
[study]
rates = [5, 15, 60, 120]
level = "r1"
displacement_degree = 1
quadrature_degree = 2
[output]
directory = "$name"
log_level = "INFO"
TOML
done
export PYTHONPATH="$repo${PYTHONPATH:+:$PYTHONPATH}"
/usr/bin/time -f "wall %e s, user %U s, sys %S s" -o grouped.time \
    nice -n 10 "$venv/bin/mpiexec" -n 2 "$venv/bin/python" -m cartilage_fem.cli run grouped.toml --groups 2 \
    > grouped.log 2>&1
/usr/bin/time -f "wall %e s, user %U s, sys %S s" -o sequential.time \
    nice -n 10 "$venv/bin/mpiexec" -n 2 "$venv/bin/python" -m cartilage_fem.cli run sequential.toml \
    > sequential.log 2>&1
