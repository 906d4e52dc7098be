#!/usr/bin/env bash
# Regenerate the CI baseline after an intended change of results; commit it with the reason.
set -euo pipefail
cd "$(dirname "$0")/../.."
evsim batch configs/*.yaml --out outputs/baseline --quiet --force --no-plots
cp outputs/baseline/batch.json tests/baselines/batch.json
echo "tests/baselines/batch.json regenerated; 'git diff --stat tests/baselines' shows what moved"
