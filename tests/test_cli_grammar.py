"""One command-line grammar: lists as `--learners A B` or repeated `--learner A` in every command that takes
them (likewise seeds and training scenarios), whole option names only, a message naming the form a command
takes, close matches for scenario names, and `--version`."""
import pytest

from cqp_env.cli import build_parser, main, parse


@pytest.mark.parametrize("command", [["run", "s.yaml"], ["sweep", "s.yaml"]])
def test_both_list_forms_mix_into_one_list(command):
    args = parse([*command, "--learner", "frozen", "--learners", "adagrad", "sgd", "--seed", "3", "--seeds", "4", "5",
                  "--out", "o"])
    assert args.learners == ["frozen", "adagrad", "sgd"] and args.seeds == [3, 4, 5]


@pytest.mark.parametrize("command", [["oracle", "s.yaml", "--out", "o"], ["reproduce"]])
def test_seeds_take_both_forms_where_learners_are_not_taken(command):
    assert parse([*command, "--seed", "1", "--seeds", "2"]).seeds == [1, 2]


def test_training_scenarios_take_both_forms():
    args = parse(["tune-learners", "--scenario", "a.yaml", "--scenarios", "b.yaml", "c.yaml", "--loss", "thesis",
                  "--out", "d", "--learner", "sgd", "--learner", "adam"])
    assert args.scenarios == ["a.yaml", "b.yaml", "c.yaml"] and args.learners == ["sgd", "adam"]


@pytest.mark.parametrize("argv, message", [
    (["run", "s.yaml", "--out", "o", "--learnrs", "frozen"], "--learnrs: no such option (did you mean --learners?)"),
    (["oracle", "s.yaml", "--out", "o", "--learner", "frozen"], "`oracle` takes no learners"),
    (["run", "--scenario", "s.yaml", "--out", "o"], "`run` takes its scenario as positional arguments"),
    (["tune-loss", "--scenario", "s", "--out", "o", "--learners", "a", "b"], "`tune-loss` takes --learner"),
    (["sweep", "s.yaml", "--out", "o", "--learn", "frozen"], "no such option"),  # no prefix matching
])
def test_a_form_a_command_does_not_take_gets_the_right_one(argv, message, capsys):
    with pytest.raises(SystemExit) as raised:
        parse(argv)
    err = capsys.readouterr().err
    assert raised.value.code == 2 and message in err and f"usage: cqp-env {argv[0]}" in err


def test_a_mistyped_scenario_name_or_suffix_gets_a_close_match(capsys):
    assert main(["run", "drive_0093_to_0071.yml", "--out", "o"]) == 2
    assert "did you mean 'drive_0093_to_0071'?" in capsys.readouterr().err
    assert main(["run", "problems_swich_small", "--out", "o"]) == 2
    assert "did you mean 'problems_switch_small'?" in capsys.readouterr().err


def test_version_and_help_on_every_option(capsys):
    with pytest.raises(SystemExit):
        parse(["--version"])
    assert capsys.readouterr().out.startswith("cqp-env ")
    parser = build_parser()
    assert "report" in parser.format_help()                    # the top-level page formats every command's help
    for name, sub in parser._subparsers._group_actions[0].choices.items():
        assert sub.format_help().startswith(f"usage: cqp-env {name}")
        for action in sub._actions:
            assert action.help, f"cqp-env {name} {action.option_strings or action.dest} has no help"
