"""``python -m shoreviz``: the command line."""

from .cli import main

main()
