"""``python -m contactroll`` and the ``contactroll`` script: the command line."""

import os
import sys

from .interrupt import Interrupted, install, interrupted


def main() -> int:
    """Entry point of the ``contactroll`` script: Ctrl-C is one line and exit code 130 from
    here on, also while the command line's modules are still being imported."""
    install()
    # The command line's matrices are at most 14×14: OpenBLAS's worker threads only spin
    # (0.3 s of CPU per `simulate` on two cores). Read when numpy loads; the user's setting wins.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    try:
        from .cli import main as cli_main

        return cli_main()
    except (Interrupted, KeyboardInterrupt):
        return interrupted()


if __name__ == "__main__":
    sys.exit(main())
