"""Helpers of the benchmarks and of the cross-check tests, outside the installed packages.

* :mod:`benchlib.numpy_reference` -- the plain-NumPy run of the engine's step functions;
* :mod:`benchlib.bench_support` -- deterministic candidate sets;
* :mod:`benchlib.baseline` -- today's scalar engine (main at commit 0034997) in a git worktree under
  /tmp, run in a subprocess.

Import with ``tools/`` on ``sys.path`` (``tools/bench_engine`` and the tests do that).
"""
