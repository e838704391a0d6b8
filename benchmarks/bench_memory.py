"""Memory of ``habsom score`` on long CSV logs: streamed in blocks, against the log read whole.

Run: ``python benchmarks/bench_memory.py`` (several minutes: it writes a 5-million-scan CSV
of 16 ranges and a time, about 0.5 GB, into a temporary folder, then removes it), or
``--scans 1000000`` for a shorter run.

Each measurement runs in a fresh process and reports its peak resident memory
(``ru_maxrss``) above the same process's memory once everything is imported and the command
has run once on a tiny log (so imports and compiled kernels do not count). The high-water
mark of imports can hide a smaller peak, so the verdict uses the run's own peak (Linux's
``VmHWM``, reset through ``/proc/self/clear_refs`` just before the run) above the memory
resident then:

- **habsom score**: the command itself (``habsom score LOG --out OUT.csv``, called in the
  process), which streams a CSV log in blocks, on a fifth of the scans and on all of them:
  flat memory means the two peaks differ by little, and both stay within 100 MB.
- **read whole**: :func:`habsom.pipeline.score_log` then ``write_outputs`` (the log and every
  result held at once, as ``habsom score`` did before it streamed) on a few smaller logs, for
  the growth per million scans.
- **width**: a header of a million columns (refused at its first line) and a table of
  :data:`habsom.io.csv.MAX_COLUMNS` columns (read), timed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SENSORS = 16
GEN_BLOCK = 200_000
_ROW = "%.1f," + ",".join(["%.3f"] * SENSORS) + "\n"


def write_log(path: Path, scans: int, seed: int = 0) -> None:
    """A CSV of ``scans`` rows: ``time_s`` at 10 Hz and 16 ranges (m), written in blocks."""
    rng = np.random.default_rng(seed)
    with path.open("w") as fh:
        fh.write("time_s," + ",".join(f"range_{j}" for j in range(SENSORS)) + "\n")
        for lo in range(0, scans, GEN_BLOCK):
            n = min(GEN_BLOCK, scans - lo)
            block = np.column_stack(
                [0.1 * np.arange(lo, lo + n), rng.uniform(0.2, 4.5, size=(n, SENSORS))]
            )
            fh.write((_ROW * n) % tuple(block.ravel().tolist()))  # one format call a block


_CHILD = r"""
import json, resource, sys, time
from pathlib import Path
mode, src, out, tiny = sys.argv[1:5]
from habsom.cli import app
from habsom.pipeline import ScoreConfig, score_log, write_outputs

def cli(log):
    app.app(["score", log, "--out", out], standalone_mode=False)

def whole(log):
    config = ScoreConfig(out=Path(out))
    result = score_log(log, config)
    write_outputs(result, config)
    return len(result.novelty)

run = cli if mode == "score" else whole
run(tiny)  # imports, compiled kernels, first-call caches: before the baseline
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

def status(key):  # kB, from Linux's /proc/self/status
    with open("/proc/self/status") as fh:
        return next(int(l.split()[1]) for l in fh if l.startswith(key + ":"))

with open("/proc/self/clear_refs", "w") as fh:  # reset the peak (VmHWM) to what is resident
    fh.write("5")
now = status("VmRSS")
t0 = time.perf_counter()
run(src)
seconds = time.perf_counter() - t0
hwm = status("VmHWM")
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
with open(out) as fh:
    n = sum(1 for _ in fh) - 1
print(json.dumps({"scans": n, "base_mb": base / 1024, "resident_mb": now / 1024,
                  "peak_mb": peak / 1024, "above_mb": (peak - base) / 1024,
                  "above_resident_mb": (hwm - now) / 1024, "seconds": seconds}))
"""


def run_child(mode: str, src: Path, out: Path, tiny: Path) -> dict[str, float]:
    r = subprocess.run(
        [sys.executable, "-c", _CHILD, mode, str(src), str(out), str(tiny)],
        capture_output=True,
        text=True,
        check=True,
    )
    result: dict[str, float] = json.loads(r.stdout.strip().splitlines()[-1])
    return result


def width(folder: Path) -> dict[str, float]:
    """Seconds to refuse a million-column header, and to read a table at the limit."""
    from habsom.errors import InputError
    from habsom.io.csv import MAX_COLUMNS, read_csv

    wide = folder / "million.csv"
    wide.write_text(",".join(f"range_{j}" for j in range(1_000_000)) + "\n1\n")
    t0 = time.perf_counter()
    try:
        read_csv(wide)
        refused = False
    except InputError:
        refused = True
    t_million = time.perf_counter() - t0
    at_limit = folder / "limit.csv"
    rows = np.random.default_rng(0).uniform(0.2, 4.5, size=(3, MAX_COLUMNS))
    with at_limit.open("w") as fh:
        fh.write(",".join(f"range_{j}" for j in range(MAX_COLUMNS)) + "\n")
        np.savetxt(fh, rows, fmt="%.3f", delimiter=",")
    t0 = time.perf_counter()
    table = read_csv(at_limit)
    t_limit = time.perf_counter() - t0
    assert table.data.shape == (3, MAX_COLUMNS)
    return {"million_refused": refused, "million_s": t_million, "limit_s": t_limit}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=5_000_000, help="Scans in the large CSV.")
    ap.add_argument(
        "--whole", type=int, nargs="+", default=[250_000, 500_000], help="Sizes read whole."
    )
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="habsom-bench-memory-") as tmp:
        d = Path(tmp)
        tiny = d / "tiny.csv"
        write_log(tiny, 100)
        rows = []
        small = max(args.scans // 5, 1)
        for n in (small, args.scans):
            src = d / f"log{n}.csv"
            t0 = time.perf_counter()
            write_log(src, n)
            gen_s = time.perf_counter() - t0
            r = run_child("score", src, d / "out.csv", tiny)
            rows.append(("habsom score", r))
            print(
                f"  wrote {n} scans in {gen_s:.0f} s; habsom score: {json.dumps(r)}",
                file=sys.stderr,
            )
            src.unlink()
        for n in args.whole:
            src = d / f"whole{n}.csv"
            write_log(src, n)
            r = run_child("whole", src, d / "out.csv", tiny)
            rows.append(("read whole", r))
            print(f"  read whole: {json.dumps(r)}", file=sys.stderr)
            src.unlink()
        w = width(d)
    print(
        "| path | scans | peak above imports (MB) | peak above resident after imports (MB) | seconds |"
    )
    print("|---|---:|---:|---:|---:|")
    for mode, r in rows:
        print(
            f"| {mode} | {r['scans']:,.0f} | {r['above_mb']:.0f} | "
            f"{r['above_resident_mb']:.0f} | {r['seconds']:.1f} |"
        )
    s_small, s_big = rows[0][1], rows[1][1]
    growth = s_big["above_resident_mb"] - s_small["above_resident_mb"]
    flat = abs(growth) <= 100 and s_big["above_resident_mb"] <= 100
    print(
        f"\nhabsom score: {s_big['above_resident_mb']:.0f} MB above the resident memory after imports for {s_big['scans']:,.0f} scans, "
        f"{growth:+.0f} MB against {s_small['scans']:,.0f} scans: memory "
        + ("stays flat (within 100 MB)" if flat else "is NOT flat (over 100 MB)")
    )
    wholes = [r for m, r in rows if m == "read whole"]
    if len(wholes) >= 2:
        a, b = wholes[0], wholes[-1]
        per_m = (b["above_mb"] - a["above_mb"]) / ((b["scans"] - a["scans"]) / 1e6)
        print(f"read whole (score_log): {per_m:.0f} MB more per million scans")
    print(
        f"a million-column header: {'refused' if w['million_refused'] else 'read'} in "
        f"{w['million_s']:.2f} s; a table at the 65,536-column limit read in {w['limit_s']:.2f} s"
    )


if __name__ == "__main__":
    main()
