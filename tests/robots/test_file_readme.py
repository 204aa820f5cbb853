"""The README's lines that load an arm from a file and plan run as written (after its first example)."""

import pathlib
import re

import numpy as np

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_loads_the_example_arm_and_plans():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    first = blocks[0].replace("res = plj.simulate_tracking", "# res = plj.simulate_tracking")
    first = first.replace("print(res.status", "# print(res.status").replace('plan.to_csv("plan.csv"', '# plan.to_csv(')
    chain = next(b for b in blocks if "import robots" in b)
    mine = next(b for b in blocks if "from_mjcf" in b)
    scope = {}
    exec(first, scope)
    exec(chain.splitlines()[0], scope)                # from passive_last_joint import robots
    exec(mine, scope)
    assert scope["tau"].shape == (501, 2) and np.all(np.isfinite(scope["tau"]))
    assert abs(scope["arm"].K - (1 / 3 + 1 + 0.001) / 1.5) < 1e-12            # rod + 1 kg + its sphere, about the joint
