"""Table of the grouped and sequential runs of run.sh: per rate wall, CPU, steps and the end
values, and the largest relative difference of the force history between the two runs.

    python benchmarks/measured/groups/collect.py /tmp/groups_bench > benchmarks/measured/groups/table.md
"""

import json
import sys
from pathlib import Path

import numpy as np

from cartilage_fem.studies.indentation_report import history_columns

work = Path(sys.argv[1])
print("| run | rate (mm/min) | ranks | complete | steps | wall (s) | CPU, slowest rank (s) | force at end (N) "
      "| max D_c at end | force history vs the other run, max rel. diff |")
print("|" + " --- |" * 10)
for name, other in (("grouped", "sequential"), ("sequential", "grouped")):
    for rate in ("5", "15", "60", "120"):
        rate_dir = work / name / f"rate_{rate}"
        if not (rate_dir / "summary.json").exists():
            continue
        s = json.loads((rate_dir / "summary.json").read_text())
        diff = ""
        other_dir = work / other / f"rate_{rate}"
        if s.get("complete") and (other_dir / "summary.json").exists() and \
                json.loads((other_dir / "summary.json").read_text()).get("complete"):
            a, b = history_columns(rate_dir), history_columns(other_dir)
            if len(a["t_s"]) == len(b["t_s"]) and np.allclose(a["t_s"], b["t_s"], rtol=1e-9):
                fa, fb = np.asarray(a["force_N"]), np.asarray(b["force_N"])
                diff = f"{np.max(np.abs(fa - fb)) / np.max(np.abs(fb)):.1e} (of the peak)"
            else:
                diff = f"other time steps ({len(a['t_s'])} and {len(b['t_s'])} rows)"
        print(f"| {name} | {rate} | {s['ranks']} | {s.get('complete')} | {s.get('steps', '')} "
              f"| {s.get('wall_time_s', float('nan')):.0f} | {s.get('cpu_time_s', float('nan')):.0f} "
              f"| {s.get('force_N', float('nan')):.4g} | {s.get('collagen_max_damage', float('nan')):.3f} | {diff} |")
for name in ("grouped", "sequential"):
    time_file = work / f"{name}.time"
    if time_file.exists():
        print(f"\n{name}, the whole `mpiexec` process (both ranks): {time_file.read_text().strip()}")
