"""Print the README's set-up commands, one a line: the indented command lines of its "Set-up" section.

`.ci/run` runs what this prints, so the README's set-up cannot drift from what CI tests.  Exit 1 with
one line when the section or its two commands are missing.
"""

import re
import sys
from pathlib import Path

text = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
section = re.search(r"^## Set-up[^\n]*\n(.*?)(?=^## )", text, re.S | re.M)
commands = re.findall(r"^    (pip install .+)$", section.group(1), re.M) if section else []
if len(commands) != 2:
    sys.exit(f"README.md: the Set-up section must hold two indented 'pip install ...' commands, found {len(commands)}")
print("\n".join(commands))
