"""Reads a spgcrack Rerun recording with the Rerun SDK (rerun-sdk, PyPI) and checks
it against the run's history.csv: rows per entity and the reaction forces.

    python check_recording.py RECORDING.rrd HISTORY.csv

Prints one line per check and exits non-zero on the first failure.
"""

import csv
import sys
from collections import defaultdict

import rerun as rr


def main() -> int:
    rrd, history_path = sys.argv[1], sys.argv[2]
    with open(history_path, newline="") as f:
        # The first line is the units comment ("# units: SI (...)").
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    frames = len(rows)

    per_entity = defaultdict(int)
    forces = defaultdict(list)
    for chunk in rr.experimental.RrdReader(rrd).stream().to_chunks():
        per_entity[chunk.entity_path] += chunk.num_rows
        if chunk.entity_path.startswith("/plots/reaction_force/"):
            batch = chunk.to_record_batch()
            names = batch.schema.names
            times = [c for c in names if c == "sim_time"]
            values = [c for c in names if c.endswith("Scalars:scalars")]
            if times and values:
                # Durations in whole nanoseconds: as integers (to_pylist would make
                # datetime.timedelta, which holds only microseconds).
                t = [x.value for x in batch.column(times[0])]
                v = batch.column(values[0]).to_pylist()
                for ti, vi in zip(t, v):
                    forces[chunk.entity_path].append((ti, vi[0]))

    def check(ok: bool, what: str) -> None:
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            sys.exit(1)

    for e in ["/body/surface", "/body/particles", "/plots/energy/kinetic", "/plots/counts/enriched"]:
        check(per_entity[e] >= frames, f"{e}: {per_entity[e]} rows for {frames} frames")
    check(any(k.startswith("/cracks/") for k in per_entity), "a crack entity exists")
    for s, col in [("bottom", "reaction_bottom_y"), ("top", "reaction_top_y")]:
        got = sorted(forces[f"/plots/reaction_force/{s}"], key=lambda p: p[0])
        check(len(got) == frames, f"{s}: {len(got)} force samples for {frames} frames")
        worst = 0.0
        for row, (_, value) in zip(rows, got):
            want = float(row[col])
            worst = max(worst, abs(want - value) / max(abs(want), 1.0))
        check(worst <= 1e-12, f"{s}: largest relative difference to history.csv {worst:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
