"""``python -m dynamics``: see :mod:`dynamics.cli`."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
