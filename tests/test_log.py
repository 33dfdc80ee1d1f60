"""The progress loggers: a counter says about COUNT_LINES lines per stage and always its end."""

from __future__ import annotations

import logging

import pytest

from biped_pin._log import COUNT_LINES, PROGRESS_LOG, count_progress


@pytest.mark.parametrize("total", [1, 7, 49, 1000])
def test_a_counter_says_a_bounded_number_of_lines_ending_at_the_total(caplog, total):
    progress = count_progress("analyze: basin")
    with caplog.at_level(logging.INFO, logger=PROGRESS_LOG.name):
        for done in range(1, total + 1):
            progress(done, total)
    lines = [r.getMessage() for r in caplog.records]
    assert 1 <= len(lines) <= COUNT_LINES + 1
    assert lines[-1] == f"analyze: basin: {total}/{total} walks done"
    counts = [int(line.split(": ")[-1].split("/")[0]) for line in lines]
    assert counts == sorted(counts)  # in order, never repeated
    assert len(set(counts)) == len(counts)
