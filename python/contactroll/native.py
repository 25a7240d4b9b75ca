"""The native core's simulators, chosen by the core config's model."""

from __future__ import annotations

import json


def native_simulator(core_config: dict, core=None):
    """The native simulator of a core config: ``_core.DistributedSimulator`` for ``model =
    "distributed"``, else the lumped ``_core.Simulator`` (of ``core``, default
    ``contactroll._core``).

    Raises
    ------
    ValueError
        ``"field: reason"`` when the core rejects the config.
    """
    if core is None:
        from . import _core as core

    distributed = core_config.get("model") == "distributed"
    build = core.DistributedSimulator if distributed else core.Simulator
    return build(json.dumps(core_config, allow_nan=False))
