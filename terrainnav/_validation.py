"""Shared argument checks, so every public function words its errors alike."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import NodeNotFound


def as_float_grid(a, name: str = "heights") -> np.ndarray:
    """Return ``a`` as a C-contiguous float64 2-D array (a copy when needed)."""
    arr = np.asarray(a)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array, got {arr.ndim}-D with shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty (shape {arr.shape})")
    if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ValueError(f"{name} must be numeric, got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def check_node(node, n_nodes: int, name: str = "node") -> int:
    """Return ``node`` as a Python int in ``[0, n_nodes)`` or raise NodeNotFound."""
    if isinstance(node, (bool, np.bool_)) or not isinstance(node, (numbers.Integral, np.integer)):
        raise NodeNotFound(f"{name} must be an integer node id, got {node!r}")
    node = int(node)
    if not 0 <= node < n_nodes:
        raise NodeNotFound(f"{name} {node} not found in graph (nodes are 0..{n_nodes - 1})")
    return node


def check_generator(rng, name: str = "rng") -> np.random.Generator:
    """Insist on an explicit ``numpy.random.Generator`` (no global seeds)."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"{name} must be a numpy.random.Generator (e.g. numpy.random.default_rng(0)), "
            f"got {type(rng).__name__}"
        )
    return rng


def check_finite_nonneg(value, name: str) -> float:
    """Return ``value`` as float, refusing NaN, inf and negatives."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return v


def check_positive_int(value, name: str, minimum: int = 1) -> int:
    """Return ``value`` as int >= ``minimum``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if int(value) < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)
