"""``python -m affsim.benchmarks.rl``."""

from affsim.benchmarks.rl import main

main()
