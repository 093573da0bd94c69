"""README's "From Python" example runs as written."""

import os
import re

from conftest import ROOT


def test_the_readme_example_runs(tmp_path):
    text = (ROOT / "README.md").read_text()
    section = text.split("## From Python", 1)[1].split("\n## ", 1)[0]
    (code,) = re.findall(r"```python\n(.*?)```", section, re.S)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    assert (tmp_path / "my_gyro.toml").read_text().startswith("# gyrolat allan")
