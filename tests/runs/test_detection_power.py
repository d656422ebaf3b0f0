"""`mspsf validate` must fail under each deliberate perturbation, naming the quantities that moved.

Each run is the quick default (1e7 photons per b in 8 batches) for b = 0.2 and 0.4611 /mm against the
shipped reference, in a fresh store, with the perturbation of :mod:`mspsf.runs.perturbations` active.
A run passes the regression check only if every entry is within t* combined standard errors of its
reference; the perturbations must push entries beyond it (status "fail", printed as REGRESSION). The
shared-code bug (x bin centres a quarter bin off in both engines) must be caught although the two
engines still agree with each other. The unperturbed job's false-alarm rate is measured in
docs/validation.md (studies/false_alarms.py), so a pass there and a fail here both mean something.
"""

import pytest

from mspsf.runs.perturbations import PERTURBATIONS, perturbed
from mspsf.runs.verdict_studies import failing_entries, run_job

pytestmark = pytest.mark.slow

EXPECTED = {
    "g=0.89": "k_radial_slice",  # a family expected among the failures (widths grow with 1 - g)
    "b+3%": "c_eff",
    "a*10": "c_eff",
    "x+quarter-bin": "c_eff",  # the fixed fit window (3-23 mfp of x) sees another part of the decay
}


@pytest.mark.parametrize("name", list(PERTURBATIONS))
def test_validate_fails_under_the_perturbation(name, tmp_path, capsys):
    options = ["-b", "0.2", "0.4611", "--store", str(tmp_path / "store"), "--side-view-photons", "1e5"]
    summary = run_job(tmp_path, options, perturbed(name))
    err = capsys.readouterr().err
    assert summary["exit_status"] == 1
    regressions = [row["quantity"] for row in failing_entries(summary) if row["status"] == "fail"]
    assert regressions, summary["failures"]
    assert any(q.startswith(EXPECTED[name]) for q in regressions), regressions
    for quantity in regressions:
        assert f"REGRESSION {quantity}" in err
    if name == "x+quarter-bin":  # shared by both engines: their comparison cannot see it
        assert not any(f.startswith("DISAGREEMENT") and "volpath" not in f for f in summary["failures"])
