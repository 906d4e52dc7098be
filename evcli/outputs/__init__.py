"""Outputs: results turned into files: run, batch and sweep reports, figures, the atomic output
folder, and the diff of two results. Outputs simulate nothing."""
