"""Every benchmark script imports against the package as it is now: a moved or renamed module breaks the import
of a script that no test runs end to end (benchmarks are run by hand, so nothing else would notice)."""
import importlib.util
import re
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("*.py"))


@pytest.mark.parametrize("path", BENCHMARKS, ids=[p.stem for p in BENCHMARKS])
def test_benchmark_imports(path):
    spec = importlib.util.spec_from_file_location(f"benchmark_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # runs the imports and definitions; main() runs only as a script
    assert callable(getattr(module, "main", None)), f"{path.name}: no main()"


def test_every_script_the_docs_cite_exists():
    """A page that names benchmarks/… names a file that is there (a removed script's page names its record)."""
    repo = Path(__file__).resolve().parents[1]
    pages = [repo / "README.md", *sorted((repo / "docs").rglob("*.md"))]
    missing = sorted({f"{page.relative_to(repo)}: {cited}" for page in pages
                      for cited in re.findall(r"benchmarks/[\w/]+\.py", page.read_text()) if not (repo / cited).exists()})
    assert not missing, "cited scripts that are gone:\n" + "\n".join(missing)
