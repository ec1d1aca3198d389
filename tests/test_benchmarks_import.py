"""Every benchmark script imports against the package as it is now: a moved or renamed module breaks the import
of a script that no test runs end to end (benchmarks are run by hand, so nothing else would notice)."""
import importlib.util
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("*.py"))


@pytest.mark.parametrize("path", BENCHMARKS, ids=[p.stem for p in BENCHMARKS])
def test_benchmark_imports(path):
    spec = importlib.util.spec_from_file_location(f"benchmark_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # runs the imports and definitions; main() runs only as a script
    assert callable(getattr(module, "main", None)), f"{path.name}: no main()"
