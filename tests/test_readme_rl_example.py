"""README "Train your own agent": the ten-line SB3 example, run as written (a few
thousand PPO steps), gives a deterministic policy that completes an episode on T; and the
centred log-γ map it relies on (a = 0 → γ_c, end points γ_min and 1, inverse)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from flexbase.supervisors.gamma_map import SAFE_GAMMA_CENTER, action_to_gamma, gamma_to_action

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_example() -> str:
    text = README.read_text()
    sec = text.split("## Train your own agent", 1)[1]
    return re.search(r"```python\n(.*?)```", sec, re.S).group(1)


def test_centred_log_gamma_map():
    a = np.linspace(-1.0, 1.0, 41)
    g = action_to_gamma(a, 1e-5, SAFE_GAMMA_CENTER)
    assert g[0] == pytest.approx(1e-5) and g[20] == pytest.approx(SAFE_GAMMA_CENTER)
    assert g[-1] == pytest.approx(1.0) and np.all(np.diff(g) > 0)
    # log-linear on each half: equal steps of a give equal ratios of γ
    np.testing.assert_allclose(np.diff(np.log(g[:21])), np.log(SAFE_GAMMA_CENTER / 1e-5) / 20)
    np.testing.assert_allclose(np.diff(np.log(g[20:])), -np.log(SAFE_GAMMA_CENTER) / 20)
    np.testing.assert_allclose(gamma_to_action(g, 1e-5, SAFE_GAMMA_CENTER), a, atol=1e-12)
    # without a centre: the plain map (a = 0 → sqrt(γ_min)), bit for bit as before
    np.testing.assert_array_equal(action_to_gamma(a, 1e-5), np.exp(0.5 * (1 - a) * np.log(1e-5)))
    with pytest.raises(ValueError, match="gamma_center"):
        action_to_gamma(0.0, 1e-2, 1e-3)


def test_readme_sb3_example_trains_and_completes_T():
    import torch

    torch.set_num_threads(1)
    code = readme_example()
    assert "LogGammaAction" in code and ".learn(" in code
    body = [
        ln for ln in code.splitlines() if ln.strip() and not ln.startswith(("import ", "from "))
    ]
    assert len(body) <= 12, body  # "a ten-line example" (imports aside)
    ns: dict = {}
    exec(compile(code, str(README), "exec"), ns)  # noqa: S102 (our own README)
    env, info = ns["env"], ns["info"]
    assert env.unwrapped.maneuver.name == "T"
    assert info["termination_reason"] == ""  # completed: truncated at the end, not unstable
    assert env.unwrapped._k == env.unwrapped.n_steps == 600
