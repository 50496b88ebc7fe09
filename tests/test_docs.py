"""The reference pages in docs/ keep up with the code they describe.

Each test walks the code (the pydantic models of robot and gait files, the
argument parser) and asserts every name it finds is documented, so a new field
or option fails here until it is written into the docs.
"""

import re
import tomllib
import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from piezocrawl.cli import command_options
from piezocrawl.config import robot_from_dict
from piezocrawl.gait import GaitSpec, load_gait
from piezocrawl.robot import Robot

DOCS = Path(__file__).resolve().parent.parent / "docs"
README = DOCS.parent / "README.md"


def _fields(model: type[BaseModel], seen=None) -> set[str]:
    """Every field name of ``model`` and of the models nested in its fields."""
    seen = set() if seen is None else seen
    if model in seen:
        return set()
    seen.add(model)
    names = set()
    for name, info in model.model_fields.items():
        names.add(name)
        stack = [info.annotation]
        while stack:
            tp = stack.pop()
            if isinstance(tp, type) and issubclass(tp, BaseModel):
                names |= _fields(tp, seen)
            stack.extend(typing.get_args(tp))
    return names


def _documented(page: str) -> set[str]:
    """Names written as code (`name`) on a docs page."""
    return set(re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`", (DOCS / page).read_text()))


def test_walker_finds_nested_fields():
    fields = _fields(Robot)
    # one from each level: robot, laminate, layer, actuator type, segment, payload, drive
    for name in ("width", "modulus_model", "youngs_modulus", "curl", "kind", "position"):
        assert name in fields
    assert "on_voltages" in fields


def test_every_robot_file_field_is_documented():
    missing = sorted(_fields(Robot) - _documented("robot-file.md"))
    assert not missing, f"docs/robot-file.md does not mention: {missing}"


def test_every_gait_file_field_is_documented():
    missing = sorted(_fields(GaitSpec) - _documented("gait-file.md"))
    assert not missing, f"docs/gait-file.md does not mention: {missing}"


def test_every_cli_option_is_documented():
    text = (DOCS / "cli.md").read_text()
    missing = []
    for command, options in command_options().items():
        if f"## `piezocrawl {command}`" not in text:
            missing.append(command)
        section = text.split(f"## `piezocrawl {command}`", 1)[-1].split("\n## ", 1)[0]
        for opt in options:
            if opt.startswith("--") and opt != "--help" and f"`{opt}" not in section:
                missing.append(f"{command} {opt}")
    assert not missing, f"docs/cli.md does not document: {missing}"


def _code_blocks(page: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", (DOCS / page).read_text(), re.S)


def test_robot_file_example_is_a_valid_robot():
    """The example: a 5 cm tail and three 10 cm actuators, so 35 cm long."""
    [block] = _code_blocks("robot-file.md", "toml")
    robot = robot_from_dict(tomllib.loads(block), "docs/robot-file.md")
    assert robot.n_actuators == 3 and len(robot.segments) == 4
    assert robot.total_length == pytest.approx(0.35)
    assert robot.actuator_type(0).capacitance == pytest.approx(180e-9)


def test_gait_file_examples_load_and_agree(tmp_path):
    """The TOML and CSV examples write out the same four states."""
    from piezocrawl import load_robot

    robot = load_robot("paper")
    [toml_text] = _code_blocks("gait-file.md", "toml")
    [csv_text] = _code_blocks("gait-file.md", "csv")
    (tmp_path / "g.toml").write_text(toml_text)
    (tmp_path / "g.csv").write_text(csv_text)
    a = load_gait(robot, tmp_path / "g.toml")
    b = load_gait(robot, tmp_path / "g.csv")
    expected = [[0, 0, 0, 0, 300], [0, 300, 1000, 300, 300], [300, 300, 1000, 300, 0]]
    assert a.states[:3].tolist() == expected and b.states.tolist() == a.states.tolist()


CHECK_WORDS = {
    "below": r"y >= 0|penetration",
    "pull": r"forces? >= 0|pull",
    "close": r"apart",
    "junction": r"junction",
    "flat_end": r"free end",
}
"""How the docs name each complementarity check (a ViolationKind value)."""


def test_every_complementarity_check_is_documented():
    """Certificate's docstring and model.md's status-2 row list what a certified
    solution passed: every kind of violation the search checks for is named in both
    (they used to omit the close-contact, junction and free-end checks)."""
    from piezocrawl._topology import ViolationKind
    from piezocrawl.equilibrium import Certificate

    assert set(CHECK_WORDS) == {k.value for k in ViolationKind}
    text = (DOCS / "model.md").read_text()
    (row,) = re.findall(r"^\| 2 `COMPLEMENTARITY` \|.*$", text, re.M)
    for kind, words in CHECK_WORDS.items():
        assert re.search(words, Certificate.__doc__), f"Certificate omits {kind}"
        assert re.search(words, row), f"model.md's status-2 row omits {kind}"


def test_model_page_numbers_the_nine_errata():
    text = (DOCS / "model.md").read_text()
    errata = text.split("## 7. Errata", 1)[1].split("\n## ", 1)[0]
    numbers = [int(n) for n in re.findall(r"^(\d+)\. \*\*", errata, re.M)]
    assert numbers == list(range(1, 10))


@pytest.mark.parametrize("path", [README, *sorted(DOCS.glob("*.md"))], ids=lambda p: p.name)
def test_docs_need_no_file_outside_the_repository(path):
    """The package's docs used to send readers to ../shared/design/MODEL.md."""
    text = path.read_text()
    assert "shared/design" not in text and "MODEL.md" not in text
    for target in re.findall(r"\]\(([^)#]+)", text):
        if not target.startswith(("http://", "https://")):
            assert (path.parent / target).exists(), f"{path.name} links to missing {target}"


def _error_example(path: Path) -> str:
    """The robot-file error example of a page: the code block that starts with the header."""
    header = r"invalid robot description in robot\.toml:"
    blocks = re.findall(rf"```\n({header}\n.*?)```", path.read_text(), re.S)
    assert len(blocks) == 1, f"{path.name}: expected one robot-file error example"
    return blocks[0].rstrip("\n")


@pytest.mark.parametrize("path", [README, DOCS / "robot-file.md"], ids=lambda p: p.name)
def test_error_example_is_what_the_program_prints(path):
    """The example's two mistakes made in the paper preset, a negative first layer
    thickness and a misspelt ``length``, print exactly the example: every line, and
    the full list of fields allowed in a segment (it once showed only the first five)."""
    from piezocrawl.config import preset_path
    from piezocrawl.errors import ConfigError

    data = tomllib.loads(preset_path("paper").read_text())
    data["laminates"]["mfc"]["layers"][0]["thickness"] = "-3 um"
    data["segments"][1]["lenght"] = data["segments"][1].pop("length")
    with pytest.raises(ConfigError) as exc:
        robot_from_dict(data, "robot.toml")
    assert _error_example(path) == str(exc.value)


def test_every_preset_is_named_where_the_presets_are_listed():
    """cli.md's ``--preset`` choices and robot-file.md's opening paragraph name every
    built-in preset (``paper-packaged`` was missing from both)."""
    from piezocrawl.config import PRESETS

    assert f"`--preset {'|'.join(PRESETS)}`" in (DOCS / "cli.md").read_text()
    opening = (DOCS / "robot-file.md").read_text().split("\n\n")[1]
    for name in PRESETS:
        assert f"`{name}`" in opening, f"robot-file.md's opening does not name {name}"


def test_index_lists_every_public_module():
    """docs/index.md's module table has a row for every public module of the package."""
    package = Path(__file__).resolve().parent.parent / "src" / "piezocrawl"
    modules = {p.stem for p in package.glob("*.py") if not p.stem.startswith("_")}
    modules |= {p.name for p in package.iterdir() if (p / "__init__.py").is_file()}
    # the first cell of a row may name two modules (`piezocrawl.robot`, `piezocrawl.config`)
    first_cells = re.findall(r"^\| (`piezocrawl\.[^|]*)\|", (DOCS / "index.md").read_text(), re.M)
    rows = {name for cell in first_cells for name in re.findall(r"`piezocrawl\.(\w+)`", cell)}
    assert modules - rows == set()


def test_index_describes_every_module():
    """docs/index.md names every module of the package, private ones and those of the
    subpackages included (the layout the code has, not the one it had)."""
    package = Path(__file__).resolve().parent.parent / "src" / "piezocrawl"
    text = (DOCS / "index.md").read_text()
    named = set(re.findall(r"`(?:piezocrawl\.)?([\w.]+)`", text))
    missing = []
    for path in package.rglob("*.py"):
        parts = path.relative_to(package).with_suffix("").parts
        if parts[-1] in ("__init__", "__main__"):
            continue
        if ".".join(parts) not in named:
            missing.append(".".join(parts))
    assert not missing, missing


def test_zero_gravity_paragraph_clamped_example():
    """model.md: at g = 0 a strip clamped at both ends can be propped by the ground.
    Nothing has weight, so the ground's push and the clamps' pull balance exactly; the
    page's numbers (+-149.7 mm, 1.22 mN) are the solver's, to the digits printed."""
    from piezocrawl import load_robot, solve

    text = (DOCS / "model.md").read_text()
    assert "at +-149.7 mm carrying 1.22 mN each" in " ".join(text.split())
    eq = solve(load_robot("paper"), [0, 300, 1000, 300, 0], g=0.0, clamp="both")
    ground = [c.force for c in eq.contacts]
    clamps = [r.force for r in eq.clamp_reactions]
    assert sum(ground) + sum(clamps) == pytest.approx(0.0, abs=1e-9 * sum(ground))
    assert [round(c.x_start * 1e3, 1) for c in eq.contacts] == [-149.7, 149.7]
    assert [round(f * 1e3, 2) for f in ground] == [1.22, 1.22]
