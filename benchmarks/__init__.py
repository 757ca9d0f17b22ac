"""cdprlab's benchmark suite: ``python -m benchmarks`` (or ``make bench``); see docs/performance.md."""
