"""``make fuzz``: run every target for its share of the cases and report
``inputs N, findings K``; each finding's input is kept under ``regressions/``.

    python tests/fuzz/run.py [--cases 10000] [--seed S] [--targets dem,map,...] [--no-save]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402

import harness  # noqa: E402
import targets  # noqa: E402

#: Relative share of the cases per target (CLI cases are slower, so fewer).
SHARES = {"dem": 3, "map": 3, "scenario": 3, "realizations": 1, "geojson": 1, "within": 1, "bbox": 1, "dem-response": 1}


def all_targets():
    t = dict(targets.LIBRARY_TARGETS)
    try:
        import cli_targets

        t.update(cli_targets.CLI_TARGETS)
        SHARES.update(cli_targets.SHARES)
    except ImportError:
        pass
    return t


def run_target(name, strategy, check, n, seed):
    @settings(max_examples=n, database=None, deadline=None, derandomize=False, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(strategy())
    def prop(args):
        check(*args)

    if seed is not None:
        from hypothesis import seed as hseed

        prop = hseed(seed)(prop)
    prop()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10000)
    ap.add_argument("--seed", type=int)
    ap.add_argument("--targets")
    ap.add_argument("--no-save", action="store_true")
    ap.add_argument("--crash-every", type=int, default=4, help="run kernels on every K-th accepted input")
    a = ap.parse_args(argv)
    harness.RECORDER.mode = "collect"
    harness.RECORDER.save = not a.no_save
    targets.CRASH_EVERY["value"] = a.crash_every
    tg = all_targets()
    names = a.targets.split(",") if a.targets else list(tg)
    total = sum(SHARES.get(n, 1) for n in names)
    t0 = time.monotonic()
    for name in names:
        n = max(1, math.ceil(a.cases * SHARES.get(name, 1) / total))
        t1 = time.monotonic()
        before = len(harness.RECORDER.findings)
        strategy, check = tg[name]
        run_target(name, strategy, check, n, a.seed)
        print(f"{name}: {harness.RECORDER.by_target.get(name, 0)} inputs "
              f"({harness.RECORDER.accepted.get(name, 0)} accepted), "
              f"{len(harness.RECORDER.findings) - before} findings, {time.monotonic() - t1:.0f} s", flush=True)
    harness.WORKER.close()
    for f in harness.RECORDER.findings[:50]:
        print(f"  [{f['target']}] {f['problem'].splitlines()[0][:240]}" + (f"  -> {f['saved']}" if "saved" in f else ""))
    print(f"kernel runs in the crash worker: {harness.RECORDER.crash_checks}")
    print(f"inputs {harness.RECORDER.inputs}, findings {len(harness.RECORDER.findings)} "
          f"({time.monotonic() - t0:.0f} s)")
    return 1 if harness.RECORDER.findings else 0


if __name__ == "__main__":
    sys.exit(main())
