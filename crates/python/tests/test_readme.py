"""Every ```python block of crates/python/README.md runs as written, in order,
in one namespace (so later blocks may use what earlier ones defined)."""

import re

from conftest import CRATE


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    text = (CRATE / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    assert len(blocks) >= 5, "the README should have an example per estimator"
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__readme__"}
    for i, code in enumerate(blocks, 1):
        exec(compile(code, f"README.md python block {i}", "exec"), namespace)
