"""Experiments by name: every study that writes a page or a figure in docs/ is one module here, registered in
`registry.EXPERIMENTS` and run as `cqp-env experiment NAME [--quick]` (docs/experiments.md).

An experiment module holds SUMMARY (one line), PAGE (the docs page its blocks go into), PARAMETERS ({"full": …,
"quick": …}, every seed, world range, frame count and budget it uses), run(parameters) -> data (JSON-able, the
product's commands and functions doing the work) and blocks(data) -> {block: Markdown}. The data is stored in
docs/results/NAME.json and the quick variant's in docs/results/NAME.quick.json; the page's blocks are generated
from the stored data only, so tests/test_experiment_pages.py can regenerate every page and compare.
"""
