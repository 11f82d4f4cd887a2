"""The documentation is built and tested like code: a strict build, and every example runs."""
import importlib.util
import os
import pathlib
import re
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


def test_documentation_builds_strictly(tmp_path):
    """Broken links or anchors, a page missing from the nav, a public name without a
    docstring or a reference entry (docs/hooks.py): each fails the build."""
    if importlib.util.find_spec("mkdocs") is None or importlib.util.find_spec("mkdocstrings") is None:
        if os.environ.get("CI"):
            pytest.fail("CI must build the docs: pip install '.[docs]'")
        pytest.skip("the [docs] extra is not installed")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d",
                           str(tmp_path / "site")], cwd=ROOT, env=env, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert (tmp_path / "site" / "api" / "solve" / "index.html").exists()
    home = (tmp_path / "site" / "index.html").read_text()
    assert "xec-sweep --out sweep_out" in home            # the README is the home page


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
