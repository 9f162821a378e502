"""The README's Python block runs as shown (in a scratch folder), and each `# number` comment is
what its line's expression gives, to every digit shown."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_readme_python_block_runs_and_gives_its_numbers(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) == 1, f"{len(blocks)} python blocks in README.md"
    monkeypatch.chdir(tmp_path)
    ns, checked = {}, 0
    for line in blocks[0].splitlines():
        code, _, comment = line.partition("#")
        code, comment = code.rstrip(), comment.strip()
        if re.fullmatch(r"-?\d+\.\d+(e-?\d+)?", comment):
            assert repr(eval(code, ns)) == comment, line
            checked += 1
        elif code:
            exec(code, ns)
    assert checked >= 1, "no number in the README's Python block"
    assert (tmp_path / "shell.vtp").stat().st_size > 0
