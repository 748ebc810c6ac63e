"""Regenerate ``data/jacksboro.tif`` from the DEM that matplotlib ships.

Source: ``matplotlib.cbook.get_sample_data('jacksboro_fault_dem.npz')``, a
344 x 403 int16 USGS 3-arc-second DEM (metres) with bounds in degrees.  See
``data/README.md`` for provenance and for why row 0 is the *north* edge
(the file's ``ymin`` key, 36.7329, is the northern latitude).

Usage::

    python data/make_jacksboro.py              # rewrite data/jacksboro.tif
    python data/make_jacksboro.py -o OUT.tif   # write elsewhere
    python data/make_jacksboro.py --check      # exit 1 if data/jacksboro.tif differs

The output is deterministic: no timestamps are written, every tag is fixed
here, so the same rasterio/GDAL build regenerates the file byte for byte.  The
GDAL version that wrote the file is recorded in the ``TERRAINNAV_GDAL`` tag.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "jacksboro.tif"
NODATA = -32768  # the usual int16 DEM nodata; the source has no missing cell


def source_arrays():
    """Elevation (int16, rows north -> south) and the transform of the source DEM."""
    import matplotlib.cbook as cbook
    from rasterio.transform import Affine

    d = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.ascontiguousarray(d["elevation"], dtype=np.int16)
    xmin, xmax = float(d["xmin"]), float(d["xmax"])
    north, south = float(d["ymin"]), float(d["ymax"])  # misnamed in the source: "ymin" is the top
    dx, dy = float(d["dx"]), float(d["dy"])
    h, w = z.shape
    # The bounds are cell *edges*: 403 * dx and 344 * dy span them exactly.
    if not (np.isclose(xmin + w * dx, xmax, atol=1e-9) and np.isclose(north - h * dy, south, atol=1e-9)):
        raise SystemExit("jacksboro source: bounds do not match shape * cell size; refusing to guess")
    return z, Affine(dx, 0.0, xmin, 0.0, -dy, north)


def write(out: Path) -> None:
    import rasterio

    z, transform = source_arrays()
    profile = {
        "driver": "GTiff", "width": z.shape[1], "height": z.shape[0], "count": 1,
        "dtype": "int16", "crs": "EPSG:4326", "transform": transform, "nodata": NODATA,
        "compress": "deflate", "predictor": 2, "zlevel": 9,
        "tiled": False, "blockysize": 16, "interleave": "band",
    }
    # A fixed, complete tag set: nothing time- or host-dependent.
    tags = {
        "TIFFTAG_IMAGEDESCRIPTION": "Jacksboro fault region (TN/KY, USA), USGS 3-arc-second DEM, metres",
        "TIFFTAG_SOFTWARE": "terrainnav data/make_jacksboro.py",
        "SOURCE": "matplotlib sample_data/jacksboro_fault_dem.npz (USGS 3-arc-second DEM)",
        "UNITS": "metre",
        "TERRAINNAV_GDAL": rasterio.__gdal_version__,
    }
    with rasterio.Env(GDAL_PAM_ENABLED="NO"):
        with rasterio.open(out, "w", **profile) as dst:
            dst.update_tags(**tags)
            dst.units = ("metre",)
            dst.set_band_description(1, "elevation")
            dst.write(z, 1)


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", type=Path, default=DEFAULT_OUT, help="output GeoTIFF (default: data/jacksboro.tif)")
    ap.add_argument("--check", action="store_true", help="regenerate into a temporary file and compare with --out")
    args = ap.parse_args(argv)
    if args.check:
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d) / "jacksboro.tif"
            write(tmp)
            same = args.out.is_file() and sha256(tmp) == sha256(args.out)
            print(f"{args.out}: {'identical' if same else 'DIFFERS from'} regenerated file (sha256 {sha256(tmp)})")
            return 0 if same else 1
    out = args.out
    if not out.parent.is_dir():
        print(f"{out}: output folder {out.parent} does not exist", file=sys.stderr)
        return 2
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part.tif", dir=out.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o644)  # mkstemp creates 0600
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    print(f"wrote {out} (sha256 {sha256(out)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
