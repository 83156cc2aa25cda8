"""The README's two commands are what the Makefile runs: `make example` is the worked example's
command, `make test` the test suite (issue 30, item 4: a README read in ten minutes)."""

import re

from tests.docs import shown

README = shown.ROOT / "README.md"


def _section(title: str) -> str:
    text = README.read_text(encoding="utf-8")
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def _recipe(target: str) -> list[str]:
    """The command lines of a Makefile target."""
    lines = (shown.ROOT / "Makefile").read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if re.match(rf"^{target}:", line))
    recipe = []
    for line in lines[start + 1:]:
        if not line.startswith("\t"):
            break
        if not line.lstrip().startswith("@#"):
            recipe.append(line.strip())
    return recipe


def test_the_two_commands_are_make_example_and_make_test():
    section = _section("The two commands")
    fenced = section[section.index("```sh\n") + 6:]
    commands = [line.split("#")[0].strip() for line in fenced[:fenced.index("```")].splitlines()]
    assert commands == ["make example", "make test"]


def test_make_example_runs_the_worked_examples_command():
    assert _recipe("example") == [shown.EXAMPLE.replace("trajmatch", "$(BIN)/trajmatch", 1)]
    assert f"`make example` runs `{shown.EXAMPLE}`" in _section("Worked example")


def test_make_test_runs_the_whole_suite():
    assert _recipe("test") == ["$(BIN)/python -m pytest -q"]


def test_the_contents_name_every_section():
    text = README.read_text(encoding="utf-8")
    contents = text[text.index("Contents:"):text.index("\n\n", text.index("Contents:"))]
    sections = [line[3:] for line in text.splitlines() if line.startswith("## ")]
    assert [re.sub(r"\]\(#.*", "", part).strip("[ ·\n") for part in contents[len("Contents:"):].split("·")] == sections
