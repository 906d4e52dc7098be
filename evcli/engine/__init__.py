"""The two engines (backward: whole-trace numpy; forward: time loop vectorised over a batch) and
the one trace schema and energy ledger they share."""
