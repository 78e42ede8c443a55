"""The root rank's progress bar and rank-aware logging."""

import logging
from types import SimpleNamespace

from psph.log import logger
from psph.stepping.progress import ProgressBar


def test_progress_bar_only_on_root_and_on_a_terminal(capsys):
    root = SimpleNamespace(rank=0, size=2, is_root=True)
    other = SimpleNamespace(rank=1, size=2, is_root=False)
    assert ProgressBar(root, 10, None).bar is None  # pytest's stderr is not a terminal
    assert ProgressBar(other, 10, True).bar is None  # never on other ranks
    bar = ProgressBar(root, 3, True)
    for n in range(3):
        bar.after_step(None, {"time": (n + 1) * 1e-6, "removed_volume_pct": 1.5})
    assert bar.bar.n == 3 and bar.bar.postfix == "t = 3.00 us, removed 1.5 %"
    bar.close()
    assert "step/s" in capsys.readouterr().err


def test_non_root_ranks_log_only_warnings():
    try:
        log = logger(SimpleNamespace(rank=1, size=3))
        assert log.level == logging.WARNING and not log.isEnabledFor(logging.INFO)
        log = logger(SimpleNamespace(rank=0, size=3))
        assert log.level == logging.INFO
        assert log.handlers[0].formatter._fmt.startswith("psph[0]")
    finally:
        logger(SimpleNamespace(rank=0, size=1))
