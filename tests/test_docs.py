"""The documentation's commands are commands of the product: every `acas-*` line in the
README and docs/ parses with the real command's own parser (flags, choices, arguments), and
every page the README links to exists. What the commands do is tested where they run
(tests/trainer, tests/ros); `ros2 ...` lines are run in tests/ros/test_ros2_cli.py."""
from __future__ import annotations

import argparse
import re
import shlex
from importlib.metadata import entry_points

import pytest

from tests.conftest import REPO_ROOT

PAGES = [REPO_ROOT / "README.md", *sorted((REPO_ROOT / "docs").glob("*.md"))]
PLACEHOLDERS = {"POLICY": "acas_dqn_ros/acas_dqn_ros/weights/acas_dqn_coherent.pt",
                "...": "config/studies/tiny.yaml"}


def documented_commands() -> list[tuple[str, str]]:
    out = []
    for page in PAGES:
        for block in re.findall(r"```(?:bash|sh)?\n(.*?)```", page.read_text(), re.S):
            for line in block.replace("\\\n", " ").splitlines():
                line = re.split(r"\s+#\s", line)[0].strip()
                if line.startswith("acas-"):
                    out.append((page.relative_to(REPO_ROOT).as_posix(), line))
    return out


COMMANDS = documented_commands()


class Parsed(Exception):
    pass


def test_the_pages_show_commands():
    assert len(COMMANDS) > 30 and {page for page, _ in COMMANDS} >= {"README.md", "docs/tools.md"}


@pytest.mark.parametrize("page, line", COMMANDS, ids=[f"{p}:{c[:60]}" for p, c in COMMANDS])
def test_a_documented_command_parses(page, line, monkeypatch):
    argv = [PLACEHOLDERS.get(a, a) for a in shlex.split(line)]
    scripts = {ep.name: ep for ep in entry_points(group="console_scripts") if ep.name.startswith("acas-")}
    assert argv[0] in scripts, f"{page}: {argv[0]} is not a command of the product"
    real = argparse.ArgumentParser.parse_args

    def parse_then_stop(self, args=None, namespace=None):
        raise Parsed(real(self, args, namespace))

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_then_stop)
    with pytest.raises((Parsed, SystemExit)) as got:
        scripts[argv[0]].load()(argv[1:])
    if got.type is SystemExit:  # --help exits 0; a bad flag exits 2
        assert got.value.code == 0 and "--help" in argv, f"{page}: `{line}` does not parse"


def test_every_linked_page_exists():
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#:]+)\)", page.read_text()):
            assert (page.parent / target).exists(), f"{page.name} links to a missing {target}"
