"""Sub-commands of the `agritwin` CLI, one module each (see agritwin/cli.py)."""
