"""``python -m templan``: the same as the ``templan`` command.

:func:`run` is also the console script's entry point: it loads the command
line (about half a second of imports) inside its own ``try``, so that Ctrl+C
while templan is still starting ends as quietly as Ctrl+C during a command
(``templan: interrupted``, exit code 130), not with a traceback of the imports.
"""

import sys


def run() -> int:
    """Load :mod:`templan.cli` and run :func:`templan.cli.main`; return the exit code."""
    try:
        from .cli import main
    except KeyboardInterrupt:
        sys.stderr.write("templan: interrupted\n")
        return 130
    return main()


if __name__ == "__main__":
    sys.exit(run())
