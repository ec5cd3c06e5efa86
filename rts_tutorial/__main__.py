"""Command line: ``python -m rts_tutorial {train-victim,evaluate,...}``. Bad input exits with code 2."""

from rts_tutorial.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
