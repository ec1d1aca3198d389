"""Scenario files: shipped ones load; malformed ones fail with file, line, key path and value named."""
import re
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

from cqp_env.scenarios import ScenarioError, load_scenario

SHIPPED = sorted((Path(__file__).parents[1] / "scenarios").glob("*.yaml"))
VALID = """\
name: ok
segments:
  - name: a
    problems: {m: 50, bias: [0, 0, 0, 0, 0, 0, 0], noise: 1.0}
    frames: 5
  - name: b
    problems: {m: 50, bias: [0, 0, 0, 1, 0, 0, 0]}
    frames: 5
    join: {gradual: 2}
env: {B: 3}
learners: [frozen, adagrad]
seeds: [0, 1]
"""


def _write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_load(path):
    scenario = load_scenario(path)
    assert scenario.frames >= 2 and scenario.learners and scenario.seeds


def test_valid_scenario_fields(tmp_path):
    scenario = load_scenario(_write(tmp_path, VALID))
    assert [s.name for s in scenario.segments] == ["a", "b"]
    assert scenario.switch_frames() == [5] and scenario.frames == 10
    assert scenario.segments[1].blend == 2 and scenario.env.B == 3
    assert scenario.segments[1].knobs["bias"] == [0, 0, 0, 1, 0, 0, 0]


# (replace this line of VALID, by this text) -> (line number expected, key path and value in the message)
MALFORMED = {
    "bad scenario name": ("name: ok", "name: ../elsewhere", 1, r"name: must be letters, digits.*\(got '\.\./elsewhere'\)"),
    "unknown top key": ("seeds: [0, 1]", "seeds: [0, 1]\nsped: 3", 13, r"sped: unknown key.*\(got 'sped'\)"),
    "unknown segment key": ("    frames: 5\n  - name: b", "    frames: 5\n    colour: red\n  - name: b", 6,
                            r"segments\[0\]\.colour: unknown key"),
    "negative frames": ("    frames: 5\n  - name: b", "    frames: -5\n  - name: b", 5,
                        r"segments\[0\]\.frames: must be ≥ 1 \(got -5\)"),
    "frames range reversed": ("    frames: 5\n  - name: b", "    frames: [8, 3]\n  - name: b", 5,
                              r"segments\[0\]\.frames: range stop must be greater than start"),
    "blend knob missing on one side": ("{m: 50, bias: [0, 0, 0, 0, 0, 0, 0], noise: 1.0}", "{m: 50}", 7,
                                       r"segments\[1\]\.problems: knob 'bias' has no numeric default to blend from"),
    "both source and problems": ("    problems: {m: 50, bias: [0, 0, 0, 0, 0, 0, 0], noise: 1.0}\n",
                                 "    problems: {m: 50}\n    source: prepared:x\n", 3,
                                 r"segments\[0\]: give exactly one of 'source'"),
    "bad source kind": ("    problems: {m: 50, bias: [0, 0, 0, 0, 0, 0, 0], noise: 1.0}\n", "    source: ftp:frames\n", 4,
                        r"segments\[0\]\.source: source 'ftp:frames': unknown kind 'ftp'"),
    "kitti without stand-in": ("    problems: {m: 50, bias: [0, 0, 0, 0, 0, 0, 0], noise: 1.0}\n",
                               "    source: kitti:drives/0093\n", 3,
                               r"segments\[0\]: a kitti: source needs a 'stand_in'"),
    "unknown knob": ("{m: 50, bias: [0, 0, 0, 1", "{m: 50, brightness: 3, bias: [0, 0, 0, 1", 7,
                     r"segments\[1\]\.problems\.brightness: unknown random_problem knob"),
    "bad join": ("join: {gradual: 2}", "join: sudden", 9, r"segments\[1\]\.join: must be 'abrupt' or \{gradual: k\}"),
    "blend longer than segment": ("join: {gradual: 2}", "join: {gradual: 9}", 9,
                                  r"segments\[1\]\.join\.gradual: blend longer than the segment's 5 frames \(got 9\)"),
    "bad gradient option": ("env: {B: 3}", "env: {B: 3, gradient: symbolic}", 10,
                            r"env\.gradient: must be one of autodiff, fd \(got 'symbolic'\)"),
    "B not an integer": ("env: {B: 3}", "env: {B: 2.5}", 10, r"env\.B: must be an integer ≥ 1 \(got 2\.5\)"),
    "unknown learner": ("[frozen, adagrad]", "[frozen, adagrod]", 11, r"learners\[1\]: unknown learner.*adagrod"),
    "bad learner hyperparameter": ("[frozen, adagrad]", "[frozen, 'adagrad:lr=-1']", 11,
                                   r"learners\[1\]: invalid learner spec"),
    "duplicate segment name": ("  - name: b", "  - name: a", 6, r"segments\[1\]\.name: segment names must be unique"),
    "duplicate key": ("seeds: [0, 1]", "seeds: [0, 1]\nseeds: [2]", 13, r"seeds: duplicate key"),
    "unknown metric": ("seeds: [0, 1]", "seeds: [0, 1]\nmetrics: [accuracy, happiness]", 13,
                       r"metrics\[1\]: unknown metric.*happiness"),
    "seed knob": ("noise: 1.0}\n", "noise: 1.0, seed: 4}\n", 4, r"segments\[0\]\.problems\.seed: set the segment's own 'seed'"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_scenario_names_file_line_key_and_value(tmp_path, case):
    old, new, line, pattern = MALFORMED[case]
    assert old in VALID, case
    path = _write(tmp_path, VALID.replace(old, new, 1))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:{line}: "), message
    assert re.search(pattern, message), message


def test_not_yaml_empty_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"s\.yaml:3: not valid YAML"):
        load_scenario(_write(tmp_path, "segments:\n  - [unclosed\n"))
    with pytest.raises(ScenarioError, match="the file is empty"):
        load_scenario(_write(tmp_path, "", "empty.yaml"))
    with pytest.raises(ScenarioError, match="absent.yaml: no such scenario file"):
        load_scenario(tmp_path / "absent.yaml")
    with pytest.raises(ScenarioError, match="<scenario mapping>: <top>: missing required key 'segments'"):
        load_scenario({"name": "x"})
    with pytest.raises(ScenarioError, match="a folder, not a scenario file"):
        load_scenario(tmp_path)


def test_a_shipped_name_finds_its_scenario_beside_a_folder_of_that_name(tmp_path, monkeypatch):
    """`cqp-env contest drive_0093 --out drive_0093`, run again from the same folder, still reads the shipped file."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "drive_0093").mkdir()
    assert load_scenario("drive_0093").name == "drive_0093"


def test_python_tags_are_refused(tmp_path):
    path = _write(tmp_path, "segments: !!python/object/apply:os.system ['true']\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(path)


def test_relative_paths_resolve_against_the_scenario_folder(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    path = _write(sub, """\
        segments:
          - {name: real, source: kitti:../drives/d_sync, stand_in: prepared:cache/d, frames: 3}
        """)
    segment = load_scenario(path).segments[0]
    assert str(segment.spec) == f"kitti:{(tmp_path / 'drives' / 'd_sync').resolve()}"
    assert str(segment.stand_in) == f"prepared:{(sub / 'cache' / 'd').resolve()}"


def test_absent_kitti_drive_falls_back_to_stand_in_with_a_warning(tmp_path, monkeypatch):
    from cqp_env.online import scenario_frames as stream_module

    opened = []

    class Recorder:
        def __init__(self, spec, frames, seed, cache_dir):
            opened.append(str(spec))
            self.frames = frames

    monkeypatch.setattr("cqp_env.online.scenario_frames.SourceProblems", Recorder)
    path = _write(tmp_path, """\
        segments:
          - {name: drive, source: kitti:absent/2011_09_26_drive_0093_sync, stand_in: synthetic:urban-traffic, frames: 3}
        """)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        stream = stream_module.ScenarioFrames(load_scenario(path), cache_dir=tmp_path / "cache")
        stream.prepare()
        stream_module.ScenarioFrames(load_scenario(path), cache_dir=tmp_path / "cache").prepare()
    assert set(opened) == {"synthetic:urban-traffic"}
    absent = [w for w in caught if "absent" in str(w.message) and "stand-in" in str(w.message)]
    assert len(absent) == 1 and absent[0].category is stream_module.StandInWarning  # once per process
    assert stream.substitutions == [("drive", f"kitti:{(tmp_path / 'absent/2011_09_26_drive_0093_sync').resolve()}",
                                     "synthetic:urban-traffic")]


def test_gradual_problem_join_interpolates_knobs_from_their_defaults(tmp_path):
    from cqp_env.online.scenario_frames import ScenarioFrames

    scenario = load_scenario(_write(tmp_path, VALID.replace("noise: 1.0}", "noise: 3.0}")))
    stream = ScenarioFrames(scenario, seed=0)
    # segment b (frames 5..9) blends over its first 2 frames at weights 1/3 and 2/3, then is itself
    for index, t in ((4, 0.0), (5, 1 / 3), (6, 2 / 3), (7, 1.0)):
        meta = stream.frame(index).problem.meta
        assert meta["bias"][3] == pytest.approx(t * 1.0)
        assert meta["noise"] == pytest.approx(3.0 * (1 - t) + 1.0 * t)  # b leaves noise at its default, 1.0


def test_gradual_frame_join_draws_the_new_source_with_rising_probability(tmp_path, monkeypatch):
    from cqp_env.crf import random_problem
    from cqp_env.online.scenario_frames import ScenarioFrames

    problem = random_problem(20, seed=0)

    class Source:
        def __init__(self, spec, frames, seed, cache_dir):
            self.spec, self.frames = spec, frames

        def load(self, position):
            return problem, None

    monkeypatch.setattr("cqp_env.online.scenario_frames.SourceProblems", Source)
    scenario = load_scenario(_write(tmp_path, """\
        segments:
          - {name: old, source: "synthetic:residential", frames: 4, seed: 1}
          - {name: new, source: "synthetic:rural", frames: 12, seed: 2, join: {gradual: 10}}
        """))
    drawn_new = []
    for seed in range(300):
        stream = ScenarioFrames(scenario, seed=seed, cache_dir=tmp_path)
        frames = [stream.frame(i) for i in range(4, 16)]
        assert all(f.segment == "new" for f in frames) and frames[0].switch
        drawn_new.append([f.origin == "new" for f in frames])
        for j, f in enumerate(frames):  # the old drive continues past its 4 frames; the new one starts at 0
            assert f.position == (4 + j if f.origin == "old" else j)
            assert str(f.source.spec) == ("synthetic:residential" if f.origin == "old" else "synthetic:rural")
    share = np.mean(drawn_new, axis=0)
    expected = np.r_[(np.arange(10) + 1) / 11, 1.0, 1.0]
    np.testing.assert_allclose(share, expected, atol=0.09)


class _Recorder:
    """Stands in for SourceProblems: records the (spec, world seed) each prepared source was opened with."""

    opened = []

    def __init__(self, spec, frames, seed, cache_dir):
        self.opened.append((str(spec), seed))
        self.frames = frames


def _opened(monkeypatch, scenario, run_seed=None):
    from cqp_env.online.scenario_frames import ScenarioFrames

    _Recorder.opened = []
    monkeypatch.setattr("cqp_env.online.scenario_frames.SourceProblems", _Recorder)
    stream = ScenarioFrames(scenario, run_seed=run_seed)
    stream.prepare()
    return _Recorder.opened, stream


def test_a_user_profile_path_extends_a_shipped_one_relative_to_the_scenario(tmp_path, monkeypatch):
    (tmp_path / "profiles").mkdir()
    (tmp_path / "profiles" / "evening.yaml").write_text("extends: urban-traffic\nlighting: {exposure: 0.5}\n")
    path = _write(tmp_path, """\
        segments:
          - {name: evening, source: "synthetic:profiles/evening.yaml?shift=fog:0.5", frames: 3, seed: 4}
        """)
    spec = load_scenario(path).segments[0].spec
    profile_path = (tmp_path / "profiles" / "evening.yaml").resolve()
    assert str(spec) == f"synthetic:{profile_path}?shift=fog:0.5"
    assert spec.profile().lighting.exposure.lo == 0.5 and spec.profile().traffic.bus > 0  # urban-traffic's buses
    opened, _ = _opened(monkeypatch, load_scenario(path))
    assert opened == [(f"synthetic:{profile_path}?shift=fog:0.5", 4)]

    (tmp_path / "profiles" / "evening.yaml").write_text("extends: urban-traffic\nlighting: {exposure: -1}\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml:2: segments\[0\]\.source: .*evening\.yaml: lighting\.exposure"):
        load_scenario(path)


@pytest.mark.parametrize("source, message", [
    ("synthetic:moon", r"unknown profile 'moon'"),
    ("synthetic:absent.yaml", r"profile file .*absent\.yaml does not exist"),
    ("synthetic:rural?shift=dusk:2", r"shift 'dusk:2': the severity must be a number in \[0, 1\]"),
    ("synthetic:rural?shift=twilight:0.5", r"unknown overlay 'twilight'"),
    ("synthetic:rural?seed=3", r"give frames and seed as the segment's"),
    ("../drives/2011_09_26_drive_0093_sync", r"must be <kind>:<argument>"),
])
def test_bad_sources_name_the_file_line_key_and_spec(tmp_path, source, message):
    path = _write(tmp_path, f"segments:\n  - {{name: a, source: \"{source}\", frames: 3}}\n")
    with pytest.raises(ScenarioError, match=rf"s\.yaml:2: segments\[0\]\.source: .*{message}"):
        load_scenario(path)


def test_kitti_drives_are_found_by_date_folder_under_the_kitti_root(tmp_path, monkeypatch):
    root = tmp_path / "kitti"
    (root / "2011_09_28" / "2011_09_28_drive_0021_sync").mkdir(parents=True)
    monkeypatch.setenv("CQP_ENV_KITTI", str(root))
    path = _write(tmp_path, """\
        segments:
          - {name: campus, source: kitti:2011_09_28_drive_0021, stand_in: synthetic:residential, frames: 3, seed: 21}
          - {name: zone, source: kitti:2011_09_29_drive_0071, stand_in: synthetic:pedestrian-zone, frames: 3, seed: 71}
        """)
    scenario = load_scenario(path)
    assert str(scenario.segments[0].spec) == "kitti:2011_09_28_drive_0021"  # the root is looked up when run
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        opened, stream = _opened(monkeypatch, scenario)
    assert opened == [(f"kitti:{root / '2011_09_28' / '2011_09_28_drive_0021_sync'}", 21),
                      ("synthetic:pedestrian-zone", 71)]
    absent = [str(w.message) for w in caught if "stand-in" in str(w.message)]
    assert len(absent) == 1 and "2011_09_29_drive_0071" in absent[0], absent
    assert stream.substitutions == [("zone", "kitti:2011_09_29_drive_0071", "synthetic:pedestrian-zone")]


def test_the_default_kitti_root_is_data_kitti_beside_scenarios(monkeypatch):
    from cqp_env.sources.spec import SourceSpec

    monkeypatch.delenv("CQP_ENV_KITTI", raising=False)
    folder = SourceSpec.parse("kitti:2011_09_26_drive_0093").folder()
    assert folder == Path(__file__).parents[1] / "data" / "kitti" / "2011_09_26" / "2011_09_26_drive_0093_sync"
    assert (Path(__file__).parents[1] / "scenarios").is_dir()


def test_shipped_drive_scenarios_name_their_drives_by_recording_day():
    days = {"0021": "2011_09_28", "0038": "2011_09_28", "0043": "2011_09_28", "0071": "2011_09_29",
            "0059": "2011_09_26", "0093": "2011_09_26", "0095": "2011_09_26"}
    for path in SHIPPED:
        for segment in load_scenario(path).segments:
            if segment.kind == "kitti":
                date, drive = segment.spec.drive_id
                assert days[drive] == date, (path.name, str(segment.spec))


WORLDS = """\
segments:
  - {name: a, source: "synthetic:urban-traffic", frames: 3, seed: 93}
  - {name: b, problems: {m: 20}, frames: 3, seed: 94}
  - {name: c, source: "synthetic:urban-traffic?shift=dusk:0.5", frames: 3, seed: 95}
"""


@pytest.mark.parametrize("worlds, base", [("training", 1000), ("calibration", 2000), ("evaluation", 3000)])
def test_world_ranges_give_segment_i_of_run_seed_k_the_world_base_plus_10k_plus_i(tmp_path, monkeypatch, worlds, base):
    fixed = load_scenario(_write(tmp_path, WORLDS))
    assert fixed.worlds == "fixed" and fixed.world_seeds(5) == (93, 94, 95)
    scenario = load_scenario(_write(tmp_path, WORLDS + f"worlds: {worlds}\nseeds: [0, 7]\n"))
    assert scenario.world_seeds(0) == (base, base + 1, base + 2)
    assert scenario.world_seeds(7) == (base + 70, base + 71, base + 72)
    opened, stream = _opened(monkeypatch, scenario, run_seed=7)
    assert opened == [("synthetic:urban-traffic", base + 70), ("synthetic:urban-traffic?shift=dusk:0.5", base + 72)]
    # random problems are drawn from the world seed as frame segments are
    same = stream.frame(3).problem
    assert np.array_equal(same.unary, _opened(monkeypatch, scenario, run_seed=7)[1].frame(3).problem.unary)
    assert not np.array_equal(same.unary, _opened(monkeypatch, scenario, run_seed=6)[1].frame(3).problem.unary)
    with pytest.raises(ValueError, match="needs a run seed in 0..99"):
        scenario.world_seeds(None)


def test_worlds_errors_name_the_key(tmp_path):
    for text, pattern in (("worlds: testing\n", r"s\.yaml:5: worlds: must be one of fixed, training, calibration"),
                          ("worlds: evaluation\nseeds: [0, 100]\n", r"s\.yaml:6: seeds\[1\]: run seeds under worlds")):
        with pytest.raises(ScenarioError, match=pattern):
            load_scenario(_write(tmp_path, WORLDS + text))
    many = "segments:\n" + "".join(f"  - {{name: s{i}, problems: {{m: 20}}, frames: 2}}\n" for i in range(11))
    with pytest.raises(ScenarioError, match=r"worlds: worlds from a range take at most 10 segments"):
        load_scenario(_write(tmp_path, many + "worlds: training\n"))


def test_run_and_sweep_take_worlds_by_writing_each_run_seeds_worlds_into_the_scenario(tmp_path):
    from cqp_env.commands import scenario_for_run

    path = _write(tmp_path, WORLDS)
    assert scenario_for_run(path, 3, None, tmp_path / "out") == load_scenario(path)
    derived = scenario_for_run(path, 3, "evaluation", tmp_path / "out")
    assert derived.name == "s.evaluation" and derived.worlds == "fixed"
    assert [s.seed for s in derived.segments] == [3030, 3031, 3032]
    assert [str(s.spec) for s in derived.segments] == [str(s.spec) for s in load_scenario(path).segments]
    record = tmp_path / "out" / ".scenarios" / "s.evaluation__seed3.yaml"
    assert derived.path == record and load_scenario(record) == derived  # the record loads as the scenario that ran
    own = _write(tmp_path, WORLDS + "worlds: training\n", name="t.yaml")
    derived = scenario_for_run(own, 2, None, tmp_path / "out")
    assert derived.name == "t" and [s.seed for s in derived.segments] == [1020, 1021, 1022]
    with pytest.raises(ScenarioError, match="worlds: must be one of"):
        scenario_for_run(path, 0, "testing", tmp_path / "out")


@pytest.mark.parametrize("key, value, reason", [
    ("B", 0, "must be an integer ≥ 1"), ("iterations", True, "must be an integer ≥ 1"),
    ("max_delta", -1.0, "must be a finite number > 0"), ("theta_limit", float("inf"), "must be a finite number > 0"),
    ("reward", "later", "must be one of after, before"), ("loss_weights", [1, 2], "must be a mapping"),
])
def test_env_options_are_checked_in_one_place_whether_from_a_file_or_from_keywords(tmp_path, key, value, reason):
    from cqp_env.online.env import SegmentationStream

    body = "segments: [{name: a, problems: {m: 20}, frames: 2}]\n"
    shown = ".inf" if value == float("inf") else value
    with pytest.raises(ScenarioError, match=re.escape(f"env.{key}: {reason}")):
        load_scenario(_write(tmp_path, body + f"env: {{{key}: {shown}}}\n"))
    with pytest.raises(ValueError, match=re.escape(f"SegmentationStream: {key} {reason}")):
        SegmentationStream(load_scenario(_write(tmp_path, body, name="ok.yaml")), **{key: value})
    with pytest.raises(TypeError, match=r"unknown option 'itrations' \(did you mean 'iterations'\?\)"):
        SegmentationStream(load_scenario(_write(tmp_path, body, name="ok.yaml")), itrations=5)
