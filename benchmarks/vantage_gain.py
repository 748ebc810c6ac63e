"""How much more the greedy cover sees than the K nodes that see the most (not a test; prints a table).

    .venv/bin/python benchmarks/vantage_gain.py [--only gate10,los10,los100] [--k 5,10]

On the full-resolution Jacksboro DEM (``data/jacksboro.tif``, 344 x 403
cells), for each visibility model: the cells covered by the union of the
viewsheds of the top-K nodes by count (ties to the lower node id), and by
:func:`terrainnav.vantage_cover.greedy_cover` (what ``terrainnav vantage``
chooses), with the greedy picks and the lazy evaluations.  The top-K union
is computed from each node's own :func:`terrainnav.visibility.viewshed`, not
from the greedy code.  ``los100`` runs the counting pass at range 100 cells
(minutes of CPU); the other two take seconds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: name -> (label, build_map keyword arguments)
MODELS = {
    "gate10": ("`gate`, observer 0 m, range 10 cells", {"visibility": "gate", "max_range": 10}),
    "los10": ("`los`, observer 2 m, range 10 cells", {"visibility": "los", "observer_height": 2.0, "max_range": 10}),
    "los100": ("`los`, observer 20 m, range 100 cells",
               {"visibility": "los", "observer_height": 20.0, "max_range": 100}),
}


def top_by_count_cover(m, counts, k):
    """Cells seen by the union of the ``k`` nodes that see the most (ties to the lower node id)."""
    from terrainnav.visibility import viewshed

    t = m.terrain
    h = np.where(t.valid, t.elevation, np.nan)
    order = np.lexsort((np.arange(len(counts)), -counts))[:k]
    seen = np.zeros(t.shape, dtype=bool)
    for v in order:
        r, c = m.graph.node_rc[v]
        seen |= viewshed(h, int(r), int(c), cell_size=t.cell_size, **m.visibility_model.build_kwargs())
    return order, int(seen.sum())


def _n(x):
    return f"{x:,}".replace(",", " ")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(MODELS))
    ap.add_argument("--k", default="5,10")
    args = ap.parse_args(argv)
    from terrainnav.coverage import visible_cell_counts
    from terrainnav.pipeline import build_map
    from terrainnav.vantage_cover import greedy_cover

    ks = [int(x) for x in args.k.split(",")]
    print("| model | K | top-K by count | greedy | greedy / top-K |")
    print("|---|---|---|---|---|")
    notes = []
    for name in args.only.split(","):
        label, kw = MODELS[name]
        m = build_map(ROOT / "data" / "jacksboro.tif", cost="tobler", store_visibility="never", **kw)
        t0 = time.process_time()
        counts = visible_cell_counts(m)
        cpu = time.process_time() - t0
        for k in ks:
            order, top = top_by_count_cover(m, counts, k)
            c = greedy_cover(m, k, counts=counts)
            print(f"| {label} | {k} | {_n(top)} | {_n(c.covered)} | {c.covered / top:.2f} |")
            rc = m.graph.node_rc
            notes.append(f"{name} K={k}: top-K {[tuple(map(int, rc[v])) for v in order]}; greedy "
                         f"{[tuple(map(int, rc[v])) for v in c.nodes]}; {c.evaluations} lazy evaluations "
                         f"of {m.graph.n_nodes} candidates; counting pass {cpu:.0f} s cpu")
    print()
    print("\n".join(notes))


if __name__ == "__main__":
    main()
