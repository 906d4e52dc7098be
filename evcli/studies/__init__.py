"""Studies: what a command asks of the engine, planned, validated and run: one vehicle over a
cycle (``run``), many runs (``batch``), a grid or a sample of variants (``sweep``). Studies
format nothing; their results go to ``evcli.outputs``."""
