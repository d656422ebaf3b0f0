"""Fixtures for every test."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest


@pytest.fixture(autouse=True)
def close_figures():
    """Close the pyplot figures a test opened (tests hold the figures they check; left open, they add
    up across the run to matplotlib's 20-figure warning, which the suite turns into an error inside
    whichever later test opens the next figure)."""
    yield
    plt.close("all")
