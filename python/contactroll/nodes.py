"""The node data of a distributed result, ``nodes.parquet`` (docs/results.md): per recorded
instant and node, the displacements of the contact roll and the mill roll from the initial
equilibrium (m) and the line load (N/m), decimated. One row per (instant, node): columns
``t`` (s), ``node``, ``y`` (m from the tending side), ``contact_roll``, ``mill_roll`` (m),
``line_load`` (N/m)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["NODES", "write_nodes", "read_nodes"]

NODES = "nodes.parquet"


def write_nodes(nodes: dict[str, np.ndarray], path: Path) -> None:
    """Write the core's node data (``t`` of length m, ``y`` of length n, the rest m × n)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t, y = np.asarray(nodes["t"]), np.asarray(nodes["y"])
    m, n = len(t), len(y)
    table = pa.table(
        {
            "t": np.repeat(t, n),
            "node": np.tile(np.arange(n, dtype=np.int32), m),
            "y": np.tile(y, m),
            **{
                k: np.asarray(nodes[k], dtype=float).reshape(m * n)
                for k in ("contact_roll", "mill_roll", "line_load")
            },
        }
    )
    pq.write_table(table, path)


def read_nodes(path: Path) -> dict[str, np.ndarray]:
    """Read ``nodes.parquet`` back into the core's layout (``t``, ``y``, m × n arrays)."""
    import pyarrow.parquet as pq

    table = pq.ParquetFile(path).read().to_pydict()
    node = np.asarray(table["node"])
    n = int(node.max()) + 1 if len(node) else 0
    m = len(node) // n if n else 0
    out = {"t": np.asarray(table["t"])[::n] if n else np.empty(0), "y": np.asarray(table["y"][:n])}
    for k in ("contact_roll", "mill_roll", "line_load"):
        out[k] = np.asarray(table[k]).reshape(m, n)
    return out
