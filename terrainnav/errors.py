"""The terrainnav exception tree.

Every error is a :class:`TerrainNavError` *and* the builtin a caller would
naturally catch (``ValueError``, ``LookupError``, ``OSError``), the way
rasterio's errors subclass builtins.  Messages name the file or value at fault.
"""

from __future__ import annotations


class TerrainNavError(Exception):
    """Base class of every error terrainnav raises on purpose."""


class InvalidDEMError(TerrainNavError, ValueError):
    """A raster that cannot be used as a DEM (unreadable, empty, all nodata...)."""


class InvalidMapError(TerrainNavError, ValueError):
    """A map file (``.npz``) that is not terrainnav's, or is damaged."""


class InvalidScenarioError(TerrainNavError, ValueError):
    """A scenario (JSON or in memory) that breaks the scenario contract."""


class InvalidGraphError(TerrainNavError, ValueError):
    """Graph arrays that break the CSR contract of :class:`terrainnav.Graph`."""


class NodeNotFound(TerrainNavError, LookupError):
    """A node id, cell or coordinate that names no node of the graph."""


class GoalUnreachable(TerrainNavError, ValueError):
    """The goal cannot be reached from the start on the graph the caller gave."""


class BudgetExceeded(TerrainNavError, ValueError):
    """A request whose size is over an explicit limit (tree size, RPP worlds...).

    The message says how large the request is and how to raise the limit.
    """


class InvalidParameterError(TerrainNavError, ValueError):
    """An argument or option value outside its domain (a negative radius, an unknown model...).

    Library functions raise it for misuse by the caller; a plain ``ValueError``
    escaping the package is a bug, not bad input.
    """


class DownloadError(TerrainNavError, OSError):
    """A download that failed: a refused request, a server that is down or too slow,
    a truncated body, or an answer that is not the raster asked for."""
