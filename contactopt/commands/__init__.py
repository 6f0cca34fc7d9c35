"""Command-line subcommands; each module defines ``HELP``, ``add_arguments`` and ``run``."""
