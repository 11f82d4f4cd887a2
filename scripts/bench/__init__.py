"""Speed benchmarks: each prints a Markdown table (``--md PAGE`` writes it into the docs too).

Compare against an older commit in the same run with ``python scripts/bench_against.py``.
"""
