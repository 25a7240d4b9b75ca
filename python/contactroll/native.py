"""The native core's simulators, chosen by the core config's model."""

from __future__ import annotations

import json


def native_simulator(core_config: dict):
    """The native simulator of a core config: ``_core.DistributedSimulator`` for ``model =
    "distributed"``, else the lumped ``_core.Simulator``.

    Raises
    ------
    ValueError
        ``"field: reason"`` when the core rejects the config.
    """
    from . import _core

    distributed = core_config.get("model") == "distributed"
    build = _core.DistributedSimulator if distributed else _core.Simulator
    return build(json.dumps(core_config, allow_nan=False))
