"""docs/cli.md against the parser of ``wpsynth`` (wpsynth.cli.build_parser); the links of the
README and docs/ resolve, and the commands they show parse.

docs/cli.md has one section ``## `wpsynth <command>` `` per subcommand, each with a table whose
first column names its arguments in backticks (`` `FOLDER` ``, `` `-o`, `--output` ``). The test
reads those names back and requires exactly the parser's: every subcommand, every positional
(by its metavar, else its dest, upper-cased) and every option string, and nothing the parser
does not have. ``python tests/test_docs.py`` prints a skeleton of the page from the parser.
"""

from __future__ import annotations

import argparse
import re
import shlex
import sys
from pathlib import Path

CLI_MD = Path(__file__).resolve().parents[1] / "docs" / "cli.md"
HEADING = re.compile(r"^## `wpsynth ([a-z0-9-]+)`\s*$")
TICKED = re.compile(r"`([^`]+)`")


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:  # argparse keeps no public list of its actions
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _name(action: argparse.Action) -> str:
    return (action.metavar or action.dest).upper()


def parser_arguments() -> dict[str, set[str]]:
    """Subcommand -> the names docs/cli.md must give: positionals and option strings."""
    from wpsynth.cli import build_parser

    out = {}
    for command, sub in _subparsers(build_parser()).items():
        names = set()
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            names.update(action.option_strings or [_name(action)])
        out[command] = names
    return out


def documented_arguments(text: str) -> dict[str, set[str]]:
    """Subcommand -> the names in the first column of its section's tables in ``text``."""
    out: dict[str, set[str]] = {}
    current = None
    for line in text.splitlines():
        m = HEADING.match(line)
        if m:
            current = m.group(1)
            assert current not in out, f"docs/cli.md: two sections for {current}"
            out[current] = set()
        elif line.startswith("## "):
            current = None
        elif current and line.startswith("|") and not set(line) <= set("|- "):
            first = line.split("|")[1]
            for name in TICKED.findall(first):
                out[current].add(name.split()[0].rstrip(","))
    for command in out:
        out[command].discard("argument")
    return out


def test_cli_md_names_every_subcommand_and_nothing_else():
    documented = documented_arguments(CLI_MD.read_text())
    parsed = parser_arguments()
    assert set(documented) == set(parsed), (
        f"missing from docs/cli.md: {sorted(set(parsed) - set(documented))}; "
        f"not in the parser: {sorted(set(documented) - set(parsed))}"
    )


def test_cli_md_names_every_argument_and_nothing_else():
    documented = documented_arguments(CLI_MD.read_text())
    problems = []
    for command, names in parser_arguments().items():
        have = documented.get(command, set())
        if names - have:
            problems.append(f"wpsynth {command}: missing {sorted(names - have)}")
        if have - names:
            problems.append(f"wpsynth {command}: not in the parser {sorted(have - names)}")
    assert not problems, "; ".join(problems)


def test_the_reader_sees_a_missing_and_an_extra_option():
    """The reader of docs/cli.md is what the two tests above trust: a page that drops one
    option and invents another must come out different from the parser."""
    parsed = parser_arguments()
    text = CLI_MD.read_text()
    assert "| `--fresh` |" in text, "docs/cli.md lost wpsynth build's --fresh row"
    edited = text.replace("| `--fresh` |", "| `--freshly` |")
    build = documented_arguments(edited)["build"]
    assert "--fresh" in parsed["build"] - build and "--freshly" in build - parsed["build"]


def _anchors(path: Path) -> set[str]:
    """GitHub's anchors of a Markdown file's headings (lower case, punctuation dropped)."""
    out = set()
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            out.add(re.sub(r"[^\w\- ]", "", title).replace(" ", "-"))
    return out


def test_relative_links_of_the_readme_and_docs_resolve():
    repo = CLI_MD.parents[1]
    pages = [repo / "README.md", *sorted((repo / "docs").glob("*.md"))]
    broken = []
    for page in pages:
        for link in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if re.match(r"[a-z]+:", link):
                continue
            file, _, anchor = link.partition("#")
            target = (page.parent / file) if file else page
            if not target.exists():
                broken.append(f"{page.name}: {link} (no such file)")
            elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
                broken.append(f"{page.name}: {link} (no such heading)")
    assert not broken, broken


def test_commands_shown_in_the_readme_and_docs_parse():
    """Every ``$ wpsynth ...`` line of README.md and docs/*.md is accepted by the parser (the
    tour's commands were run by hand; this keeps them in step with the parser)."""
    from wpsynth.cli import build_parser

    repo = CLI_MD.parents[1]
    lines = []
    for page in [repo / "README.md", *sorted((repo / "docs").glob("*.md"))]:
        for line in page.read_text().splitlines():
            if line.startswith("$ wpsynth "):
                lines.append((page.name, shlex.split(line[2:], comments=True)[1:]))
    assert len(lines) >= 20, lines
    bad = []
    for page, argv in lines:
        try:
            build_parser().parse_args(argv)
        except SystemExit:
            bad.append(f"{page}: wpsynth {' '.join(argv)}")
    assert not bad, bad


DATE = re.compile(r"\b\d{1,2} (Jan|Feb|Mar|Apr|May|Jun|Jul|Aug|Sep|Oct|Nov|Dec)[a-z]* \d{4}\b")


def test_readme_is_short_and_keeps_dates_in_its_table():
    """The README is for a user (issue 24): at most 250 lines, and a date appears only in the
    headline table's column, never as a dated note in the prose (those are the git log's)."""
    lines = (CLI_MD.parents[1] / "README.md").read_text().splitlines()
    assert len(lines) <= 250, len(lines)
    dated = [line for line in lines if DATE.search(line) and not line.startswith("|")]
    assert not dated, dated


def skeleton() -> str:
    """A docs/cli.md skeleton from the parser: a section per subcommand, a row per argument."""
    from wpsynth.cli import build_parser

    lines = ["# The `wpsynth` command", ""]
    for command, sub in _subparsers(build_parser()).items():
        lines += [f"## `wpsynth {command}`", "", "```", sub.format_usage().strip(), "```", ""]
        lines += ["| argument | default | meaning |", "| --- | --- | --- |"]
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            names = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{_name(action)}`"
            default = "" if action.default in (None, False) else f"{action.default}"
            lines.append(f"| {names} | {default} | {action.help or ''} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.stdout.write(skeleton())
