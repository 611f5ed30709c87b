"""Benchmark scripts, each runnable as ``python -m explorer.benchmarks.NAME``.

They print medians (with min and max over the repeats), ratios and the machine they ran on.
Timings are never asserted in tests: a shared, noisy machine would make such tests flaky.
"""
