"""The documentation is built and tested like code: a strict build, and every example runs."""
import importlib.util
import os
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).parents[1]
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))
BLOCK = re.compile(r"(<!--[^>]*-->\s*)?```python\n(.*?)```", re.S)


def examples(page):
    """The Python blocks of a page that run, in order (``<!-- not run: why -->`` before a
    block leaves it out)."""
    out = []
    for match in BLOCK.finditer(page.read_text()):
        note = match.group(1) or ""
        if "not run" in note:
            assert re.search(r"not run: \S", note), f"{page}: say why a block is not run"
            continue
        out.append(match.group(2))
    return out


PAGES_WITH_EXAMPLES = [p for p in PAGES if examples(p)]


def test_there_are_examples_to_run():
    names = {p.relative_to(ROOT).as_posix() for p in PAGES_WITH_EXAMPLES}
    assert {"README.md", "docs/guide/python.md", "docs/physics/extensions.md"} <= names


@pytest.mark.parametrize("page", PAGES_WITH_EXAMPLES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_examples_on_the_page_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                 # whatever an example writes stays here
    namespace = {"__name__": "__docs__"}
    for i, block in enumerate(examples(page)):
        exec(compile(block, f"{page.name} example {i + 1}", "exec"), namespace)


def readme_docs_command() -> str:
    """The command that builds the documentation, as the README prints it (an inline
    code span with ``mkdocs build``; its line breaks as spaces)."""
    spans = re.findall(r"`([^`]*\bmkdocs\s+build\b[^`]*)`", (ROOT / "README.md").read_text())
    found = [" ".join(span.split()) for span in spans]
    assert len(found) == 1, f"the README should give one docs build command, gives {found}"
    return found[0]


#: a line MkDocs (or a plugin: griffe, mkdocstrings) logs as a warning
WARNING_LINE = re.compile(r"^\s*WARNING\b.*$", re.M)


def build_warnings(output: str) -> list:
    """The warning lines of a build's output (``-q`` would have hidden them, and with
    them what ``--strict`` counts)."""
    return WARNING_LINE.findall(output)


def build_docs(folder, site):
    """The README's docs command run in ``folder``, building into ``site`` (``-d`` added,
    nothing else): ``(completed process, its stdout and stderr)``."""
    command = shlex.split(readme_docs_command())
    assert command[:4] == ["python", "-m", "mkdocs", "build"] and "--strict" in command, command
    assert not {"-q", "--quiet"} & set(command), "a quiet build hides the warnings"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, *command[1:], "-d", str(site)], cwd=folder, env=env,
                          capture_output=True, text=True)
    return done, done.stdout + done.stderr


def needs_docs_extra():
    if importlib.util.find_spec("mkdocs") is None or importlib.util.find_spec("mkdocstrings") is None:
        if os.environ.get("CI"):
            pytest.fail("CI must build the docs: pip install '.[docs]'")
        pytest.skip("the [docs] extra is not installed")


def test_documentation_builds_strictly(tmp_path):
    """The README's command (``python -m mkdocs build --strict``), as it prints it: broken
    links or anchors, a page missing from the nav, a public name without a docstring or a
    reference entry (docs/hooks.py), a docstring griffe cannot read: each is a WARNING
    line, which fails this test as well as the strict build."""
    needs_docs_extra()
    done, output = build_docs(ROOT, tmp_path / "site")
    assert done.returncode == 0, output[-3000:]
    assert build_warnings(output) == [], output[-3000:]
    assert (tmp_path / "site" / "api" / "solve" / "index.html").exists()
    home = (tmp_path / "site" / "index.html").read_text()
    assert "xec-sweep --out sweep_out" in home            # the README is the home page


def test_the_docs_check_fails_on_a_warning(tmp_path):
    """The check can fail: the scan finds a warning line (and no other), and the README's
    command on a project whose docstring has a numpy section griffe refuses (a parameter
    the signature lacks) logs a WARNING and exits non-zero."""
    assert build_warnings("INFO    -  Building documentation...\n"
                          "WARNING -  griffe: bad.py:4: Parameter 'y' does not appear in the "
                          "function signature\nINFO    -  Documentation built in 0.20 seconds\n") \
        == ["WARNING -  griffe: bad.py:4: Parameter 'y' does not appear in the function signature"]
    assert build_warnings("INFO    -  Cleaning site directory\nINFO    -  Documentation built "
                          "in 1.00 seconds (no WARNINGs)\n") == []
    needs_docs_extra()
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text("# Bad\n\n::: bad_docstring\n")
    (tmp_path / "bad_docstring.py").write_text(
        '"""A module with a bad docstring."""\n\n\ndef f(x):\n    """Twice x.\n\n'
        '    Parameters\n    ----------\n    y : float\n        Not a parameter of f.\n    """\n'
        '    return 2 * x\n')
    (tmp_path / "mkdocs.yml").write_text(
        "site_name: bad\nplugins:\n  - mkdocstrings:\n      handlers:\n        python:\n"
        "          paths: [.]\n          options:\n            docstring_style: numpy\n")
    done, output = build_docs(tmp_path, tmp_path / "site")
    assert any("Parameter 'y'" in line for line in build_warnings(output)), output[-3000:]
    assert done.returncode != 0, output[-3000:]


def test_the_hook_finds_an_undocumented_public_name():
    """docs/hooks.py's check is not vacuous: a reference without the solve room misses names."""
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    rendered = set()
    for page in (ROOT / "docs" / "api").glob("*.md"):
        rendered |= set(hooks.DIRECTIVE.findall(page.read_text()))
    assert hooks.missing(rendered) == []
    names = {name for name, _ in hooks.missing(rendered - {"xec_nlp.solve.api"})}
    assert "xec_nlp.solve_xec" in names


def test_readme_stays_short_and_gives_the_two_commands():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    assert 'pip install ".[plot]" && xec-sweep --out sweep_out' in text
    assert "python -m pytest -q -n 2 --dist loadfile tests" in text
    ci = (ROOT / ".ci" / "run").read_text()
    assert "python -m pytest -q -n 2 --dist loadfile tests" in ci
    # the README's install of the test extras is CI's, so a user's run skips what CI's does
    extras = re.compile(r'pip install[^\n]*-e "\.\[([a-z,]+)\]"')
    assert extras.findall(text) and set(extras.findall(text)[0].split(",")) == \
        set(extras.findall(ci)[0].split(",")), (extras.findall(text), extras.findall(ci))
