"""`make bench`: every benchmark table, pinned to one CPU core."""

import os

os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: filterpy's timings swing 3x without it

from bench import (  # noqa: E402
    batching,
    filters,
    foundation,
    integration,
    logs,
    pipeline,
    replay,
    results_table,
    sensors,
    startup,
    time_update,
)


def print_table(title: str, rows: list[dict]) -> None:
    """The rows as a markdown table under `## title`."""
    cols = list(dict.fromkeys(k for r in rows for k in r))
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    cells = [[fmt(r.get(c, "")) for c in cols] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    print(f"\n## {title}\n")
    print("| " + " | ".join(c.ljust(w) for c, w in zip(cols, widths)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for row in cells:
        print("| " + " | ".join(v.ljust(w) for v, w in zip(row, widths)) + " |")


def main() -> None:
    print_table("Start-up of the commands that run nothing (subprocesses, one core)", startup.run())
    print_table("Truth, IMU and SINS (one core)", foundation.run())
    print_table("Sensor streams (one core)", sensors.run())
    print_table(
        f"Filters: one predict + update, {filters.N} states, {filters.M} measurements (one core)", filters.run()
    )
    print_table("Integrated navigation (one core)", integration.run())
    print_table("CKF time update: the JAX path against the native kernel (one core)", time_update.run())
    print_table("Run logs (one core)", logs.run())
    print_table("Recorded data: replay and import (one core)", replay.run())
    print_table(
        "Batched Monte Carlo (batch-size sweep on the device JAX sees; 8 paper runs on one worker)", batching.run()
    )
    print_table("Results table (2,000 synthetic runs, one core)", results_table.run())
    print_table("Pipeline (2 dask workers)", pipeline.run())


if __name__ == "__main__":
    main()
