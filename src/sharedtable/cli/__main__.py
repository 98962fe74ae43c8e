"""``python -m sharedtable.cli``: the same as the ``sharedtable`` command."""

from sharedtable.cli import main

main()
