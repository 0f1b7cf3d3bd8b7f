"""``python -m fenceless``: the command line."""

from fenceless.experiments.cli.main import main

if __name__ == "__main__":
    raise SystemExit(main())
