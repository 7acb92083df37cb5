"""``python -m rodsweep``: the same command line as the ``rodsweep`` entry point."""

from rodsweep.cli import main

main()
