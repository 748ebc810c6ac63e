"""``terrainnav fetch-dem --bbox W,S,E,N --dem COP30 -o area.tif``: a DEM from OpenTopography's API."""

from __future__ import annotations

import warnings

import click

from .options import FiniteFloat, Numbers, OneLineCommand, handle_errors, output_opt

#: Datasets listed in --help (any case is accepted).
_DATASETS = ("SRTMGL3", "SRTMGL1", "SRTMGL1_E", "NASADEM", "COP30", "COP90", "AW3D30", "AW3D30_E", "EU_DTM",
             "SRTM15Plus", "GEBCOIceTopo", "GEBCOSubIceTopo", "GEDI_L3")


@click.command("fetch-dem", cls=OneLineCommand)
@click.option("--bbox", type=Numbers(4, "W,S,E,N"), required=True, metavar="W,S,E,N",
              help="The box in lon/lat degrees (WGS 84): west, south, east, north.")
@click.option("--dem", "dem", type=click.Choice(_DATASETS, case_sensitive=False), default="COP30",
              show_default=True, metavar="NAME",
              help=f"Dataset of the API, any case: {', '.join(_DATASETS)} (docs/dem.md gives their cell sizes, "
                   f"licences and area limits).")
@output_opt(help="GeoTIFF to write; written to a temporary file and renamed.")
@click.option("--api-key", default=None, metavar="KEY",
              help="OpenTopography API key [default: $OPENTOPOGRAPHY_API_KEY]. An option is visible to other "
                   "users in the process list: prefer the environment variable.")
@click.option("--api-url", default=None, metavar="URL",
              help="Base URL of the global DEM endpoint (a mirror, or a test server) "
                   "[default: https://portal.opentopography.org/API/globaldem].")
@click.option("--cache/--no-cache", default=True, show_default=True,
              help="Keep downloads in the user cache ($XDG_CACHE_HOME/terrainnav/dem, else "
                   "~/.cache/terrainnav/dem) and answer a box fetched before from there.")
@click.option("--timeout", type=FiniteFloat(0.1, 3600), default=60.0, show_default=True, metavar="S",
              help="Seconds to wait for the server at each step.")
@click.option("--retries", type=click.IntRange(0, 10), default=3, show_default=True,
              help="Further attempts when the server is down, too slow, or the download breaks.")
@click.option("--progress/--no-progress", default=True, show_default=True, help="Download progress bar on stderr.")
@handle_errors
def command(bbox, dem, output, api_key, api_url, cache, timeout, retries, progress):
    """Download the DEM of a lon/lat box from OpenTopography's global DEM API.

    \b
    Example:
      export OPENTOPOGRAPHY_API_KEY=...
      terrainnav fetch-dem --bbox -84.30,36.55,-84.20,36.65 --dem COP30 -o area.tif
      terrainnav build-graph area.tif --size 64 -o area.npz
    """
    from ..fetch import API_URL, DATASETS, fetch_dem

    if api_key:
        warnings.warn("--api-key is visible to other users in the process list (ps); prefer "
                      "OPENTOPOGRAPHY_API_KEY in the environment")
    r = fetch_dem(bbox, dem, output, api_key=api_key, api_url=api_url or API_URL, cache=cache, timeout=timeout,
                  retries=retries, progress=progress)
    w, s, e, n = r["bounds"]
    where = "from the cache" if r["cached"] else f"{r['bytes'] / 1e6:.2f} MB downloaded"
    click.echo(f"wrote {output}: {r['dataset']} ({DATASETS[r['dataset']].resolution}), {r['shape'][0]}x"
               f"{r['shape'][1]} cells, lon {w:.5f}..{e:.5f}, lat {s:.5f}..{n:.5f} ({where})")
