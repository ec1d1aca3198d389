"""The README's examples run verbatim from a folder outside the repository, and its command lines parse."""
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def blocks(language: str) -> list[str]:
    """The README's fenced code blocks of one language, in order."""
    fences = re.findall(r"^```(\w*)\n(.*?)^```", README.read_text(), flags=re.S | re.M)
    return [body for lang, body in fences if lang == language]


def test_the_python_examples_run_verbatim_from_another_folder(tmp_path):
    policy, *snippets = blocks("python")
    assert policy.startswith("# my_policy.py")
    (tmp_path / "my_policy.py").write_text(policy)
    assert len(snippets) == 2, "README should hold the policy file, the env loop and the testing example"
    output = ""
    for i, snippet in enumerate(snippets):
        done = subprocess.run([sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, f"README python block {i + 2} failed:\n{snippet}\n{done.stderr[-3000:]}"
        output += done.stdout
    assert "adagrad-reset" in output and "sign-sgd" in output


def command_lines() -> list[str]:
    """Each `cqp-env …` line of the README's plain code blocks, without its comment."""
    lines = []
    for block in blocks(""):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("cqp-env "):
                lines.append(line)
    return lines


@pytest.mark.parametrize("line", command_lines())
def test_every_command_line_in_the_readme_parses(line):
    from cqp_env.cli import build_parser

    line = re.sub(r"\s*\[[^\]]*\]", "", line)  # optional parts, e.g. [--backend ray]
    for alternative in line.split(" / "):  # `cqp-env train / train-fcn`
        words = shlex.split(alternative if alternative.startswith("cqp-env") else f"cqp-env {alternative}")
        words = [w for w in words[1:] if "*" not in w]  # shell globs: the parser sees at least one file anyway
        if words[0] == "sweep" and len(words) > 1 and words[1].startswith("--"):
            words.insert(1, "scenarios/x.yaml")
        build_parser().parse_args(words)
