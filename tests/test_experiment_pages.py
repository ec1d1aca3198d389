"""Pages that cannot drift: every generated block of docs/ is what its experiment writes from its stored data
(a hand edit or a changed template fails), and every experiment's quick variant, run now, gives its stored quick
result (a change in the code that computes it fails). `cqp-env experiment NAME --render` / `--quick` refresh them
when a change is meant; the timing suite's page is held to its stored results the same way."""
import difflib
import importlib.util
import json

import pytest

from cqp_env.experiments import study
from cqp_env.experiments.command import page_text, run_experiment
from cqp_env.experiments.registry import EXPERIMENTS, RECORDS
from cqp_env.experiments.study import REPO

NAMES = sorted(EXPERIMENTS)


@pytest.mark.parametrize("name", NAMES)
def test_the_page_is_what_its_stored_data_writes(name):
    module = EXPERIMENTS[name]
    page = REPO / module.PAGE
    expected, found = page_text(name, module), page.read_text()
    diff = "".join(difflib.unified_diff(expected.splitlines(True), found.splitlines(True),
                                        f"{module.PAGE} from {study.data_path(name).name}", f"{module.PAGE} now"))
    assert not diff, f"{module.PAGE} differs from experiment {name}'s data (`cqp-env experiment {name} --render` " \
                     f"rewrites it):\n{diff}"


@pytest.mark.parametrize("name", NAMES)
def test_the_quick_variant_gives_its_stored_result(name, tmp_path):
    stored = study.read_data(study.data_path(name, quick=True))
    fresh = run_experiment(EXPERIMENTS[name], quick=True, workdir=tmp_path)
    found = study.differences(stored, fresh)
    assert not found, (f"experiment {name} --quick no longer gives {study.data_path(name, quick=True).name} "
                       f"(`cqp-env experiment {name} --quick` stores the new one):\n" + "\n".join(found[:20]))


def test_the_timings_pages_are_the_suites_stored_results():
    spec = importlib.util.spec_from_file_location("timings_page", REPO / "benchmarks" / "timings" / "page.py")
    page = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(page)
    stored = page.RESULTS / "timings.json"
    results = json.loads(stored.read_text())
    assert page.page(results) == stored.with_suffix(".md").read_text(), \
        "docs/results/timings.md differs from timings.json (`python benchmarks/timings/page.py` rewrites it)"
    performance = page.PERFORMANCE.read_text()
    assert page.performance_page(performance, results) == performance, \
        "docs/performance.md's table differs from timings.json (`python benchmarks/timings/page.py` rewrites it)"


@pytest.mark.parametrize("name", sorted(RECORDS))
def test_every_record_is_named_on_its_page(name):
    page = REPO / RECORDS[name][0]
    assert name in page.read_text(), f"{RECORDS[name][0]} does not say it is record {name}"
