"""The paper's default sweep (same as the ``xec-sweep`` command).

    python scripts/sweep.py --out sweep_out
"""
from xec_nlp.cli import sweep_main

if __name__ == "__main__":
    raise SystemExit(sweep_main())
