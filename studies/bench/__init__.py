"""Benchmarks, each also a command of ``python -m studies`` (:data:`studies.cli.FORWARDED`):
the step driver (``bench``), whole crushing runs, meshing and library generation. Each
times its work beside a baseline run in the same process."""
