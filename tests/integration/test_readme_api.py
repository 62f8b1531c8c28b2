"""The README's Python API example runs as written (on the bundled sample)."""

import os
import re
from pathlib import Path

from tests.helpers import result_dir

ROOT = Path(__file__).resolve().parents[2]


def test_readme_python_example_runs(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python API", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(ROOT)
    code = code.replace('out="reports"', f'out={os.fspath(tmp_path)!r}')
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - the project's own README
    assert namespace["prep"].data.shape == (1500, 1)
    assert namespace["ctl"].result.noise_mode == "causal"
    assert namespace["same"] == namespace["run"].result
    assert namespace["plant"].drift_coef == namespace["ch"].drift.coef
    assert (result_dir(tmp_path / "chb00_01", "identify") / "result.json").is_file()
