"""The README's Python example runs as written (in a scratch directory)."""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has a Python example"
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)
    assert (tmp_path / "slew.csv").exists()
    assert namespace["traj"].verification.max_ratio <= 1 + 1e-8
    assert abs(namespace["sol"].beta - 0.6387905062) < 1e-9  # 36.6 deg back from the strokes
