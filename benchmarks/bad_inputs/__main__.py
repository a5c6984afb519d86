"""``python -m affsim.benchmarks.bad_inputs`` (also how each case's child interpreter starts)."""

from affsim.benchmarks.bad_inputs import main

main()
