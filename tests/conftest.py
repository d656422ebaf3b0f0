"""Fixtures for every test."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest


@pytest.fixture(autouse=True)
def close_figures():
    """Close the pyplot figures a test opened (tests hold the figures they check; left open, they add
    up across the run to matplotlib's 20-figure warning, which the suite turns into an error inside
    whichever later test opens the next figure). Figures of module-scoped fixtures, made before the
    test starts, stay open for the module's other tests."""
    before = set(plt.get_fignums())
    yield
    for number in set(plt.get_fignums()) - before:
        plt.close(number)


@pytest.fixture(autouse=True, scope="module")
def close_module_figures():
    """Close every pyplot figure when a test module ends (those of its module-scoped fixtures too)."""
    yield
    plt.close("all")
