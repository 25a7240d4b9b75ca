"""``python -m contactroll`` and the ``contactroll`` script: the command line."""

import sys

from .interrupt import Interrupted, install, interrupted


def main() -> int:
    """Entry point of the ``contactroll`` script: Ctrl-C is one line and exit code 130 from
    here on, also while the command line's modules are still being imported."""
    install()
    try:
        from .cli import main as cli_main

        return cli_main()
    except (Interrupted, KeyboardInterrupt):
        return interrupted()


if __name__ == "__main__":
    sys.exit(main())
