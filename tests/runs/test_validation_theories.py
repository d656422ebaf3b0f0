"""The validation report's theory section (mspsf.runs.validation_theories) on a small Monte Carlo run:
each column is the quantity it names, computed by the function that defines it, and the transport
column agrees with the Monte Carlo where a perturbed medium does not."""

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr

from mspsf import model
from mspsf import validate as va
from mspsf.mc import TallyGrid, simulate
from mspsf.model.diffusion import diffusion_fwhm
from mspsf.model.transport import TransportDiscretisation
from mspsf.runs import transport_theory
from mspsf.runs.transport_theory import plane_tallies_for_dataset, transport_fwhm_for_dataset
from mspsf.runs.validation import ValidationConfig
from mspsf.runs.validation_theories import theory_section
from mspsf.store import Store
from mspsf.validate.small_angle import saa_table_for_dataset

DISTANCES = [60.0, 120.0]
COARSE = TransportDiscretisation(nodes=3, modes=12, k_per_decade=4)
"""A cheap solver: its FWHMs at b = 0.2 /mm, 60 and 120 mm, within 0.10 % and 0.18 % of the default's
(38.916 / 146.945 against 38.955 / 146.675 mm; with 2 nodes per panel 38.362, -1.5 %)."""


@pytest.fixture(scope="module")
def run():
    """The validation's tank at b = 0.2 /mm, 4e6 photons in 4 batches (about 4 s), and its section."""
    config = ValidationConfig(
        scatterings=(0.2,), photons=4_000_000, batches=4, check_distances=tuple(DISTANCES)
    )
    grid = TallyGrid(dx=config.dx, dz=config.dz, dy=config.dy)
    batches = [
        simulate(
            config.tank(0.2), 1_000_000, seed=250 + i, tallies=("fluence", "axis"), grid=grid, progress=False
        )
        for i in range(4)
    ]
    ds = xr.concat(
        [b.to_dataset() for b in batches],
        dim="batch",
        compat="override",
        combine_attrs="override",
        coords="minimal",
    )
    measured = {va.quantity_name("c_eff_over_c", b=0.2): va.Estimate(0.33)}
    section = theory_section(config, {("main", 0.2, config.max_angle): ds}, measured, discretisation=COARSE)
    return config, ds, section


def test_theory_section_columns(run):
    config, ds, section = run
    rows = section["rows"]
    assert [r["x [mm]"] for r in rows] == DISTANCES
    medium = config.medium(0.2)
    np.testing.assert_allclose([r["paper model"] for r in rows], model.spread_fwhm(DISTANCES, medium))
    c = medium.extinction
    saa = saa_table_for_dataset(ds, DISTANCES, fit_range=(3 / c, 23 / c))
    np.testing.assert_allclose([r["SAA"] for r in rows], saa["fwhm"].values)
    np.testing.assert_allclose([r["diffusion"] for r in rows], diffusion_fwhm(medium, DISTANCES, 184.0))
    transport = transport_fwhm_for_dataset(ds, DISTANCES, discretisation=COARSE)
    np.testing.assert_allclose([r["transport"] for r in rows], transport)
    assert rows[0]["c_eff/c MC"] == 0.33 and rows[1]["c_eff/c MC"] is None
    assert rows[0]["c_eff/c SAA"] == pytest.approx(float(saa["c_eff_over_c"].item()))
    for r in rows:
        assert r["MC low"] <= r["MC FWHM [mm]"] <= r["MC high"]


def test_transport_column_within_the_monte_carlo_interval_and_a_perturbed_medium_outside(run):
    """At 60 mm (4e6 photons: the MC's 95 % interval about +-2.5 %) the transport FWHM lies within the
    MC's interval and the solver given b 5 % high (+7.7 % on this FWHM) outside it. Over 5 seed sets
    from os.urandom (studies/transport_theory_seeds.py) (transport - MC) / half-width was -0.92 to
    +0.85 for the right b and +1.25 to +13.21 for b x 1.05. At 120 mm (+-4 %) the perturbation moves
    the FWHM by 2 % only (+0.49 to +1.68; -0.02 to +0.58 for the right b; with the earlier panels and
    2 nodes the right b once scored +1.54): not checked there."""
    config, ds, section = run
    first = section["rows"][0]
    assert first["x [mm]"] == 60.0
    assert first["MC low"] <= first["transport"] <= first["MC high"], first
    medium = config.medium(0.2)
    wrong = dataclasses.replace(medium, scattering=1.05 * medium.scattering)
    perturbed = transport_fwhm_for_dataset(ds, DISTANCES[:1], medium=wrong, discretisation=COARSE)
    assert not first["MC low"] <= perturbed[0] <= first["MC high"], perturbed


def test_plane_tallies_are_solved_once_per_store_and_process(tmp_path, monkeypatch, run):
    """A stored solve is loaded, not redone; one solved without a store (in the fixture's theory
    section at 60 and 120 mm) is kept in the process and saved into a store given later; another
    medium is solved."""
    config, ds, _ = run
    store = Store(tmp_path)
    first = plane_tallies_for_dataset(ds, [120.0], discretisation=COARSE, store=store)

    def refuse(*args, **kwargs):
        raise AssertionError("solved again although stored")

    monkeypatch.setattr(transport_theory, "transport_tallies", refuse)
    again = plane_tallies_for_dataset(ds, [120.0], discretisation=COARSE, store=store)
    xr.testing.assert_allclose(first, again)
    with pytest.raises(AssertionError, match="solved again"):
        plane_tallies_for_dataset(ds, [60.0], discretisation=COARSE, store=store)
    kept = plane_tallies_for_dataset(ds, DISTANCES, discretisation=COARSE)  # the fixture's, no store
    xr.testing.assert_allclose(first.sel(x=118.0), kept.sel(x=118.0))
    with pytest.raises(AssertionError, match="solved again"):  # another medium is solved
        plane_tallies_for_dataset(ds, [120.0], medium=config.medium(0.3), discretisation=COARSE)
    other = Store(tmp_path / "other")  # a solve kept in the process fills a new store without solving
    plane_tallies_for_dataset(ds, DISTANCES, discretisation=COARSE, store=other)
    assert len(list((tmp_path / "other" / transport_theory.TRANSPORT_KIND).rglob("*.nc"))) == 1


def test_bins_beyond_the_tank_leave_the_transport_column_empty_with_the_reason(run):
    """x bin centres a quarter bin off (the detection-power study's shared-code bug) put the last bin
    edge beyond the tank (its last bin, read at 180 mm): the column is NaN and the section says why,
    instead of the job crashing."""
    config, ds, _ = run
    config = dataclasses.replace(config, check_distances=(60.0, 180.0))
    shifted = ds.assign_coords(x=ds["x"].values + 0.25 * config.dx)
    measured = {va.quantity_name("c_eff_over_c", b=0.2): va.Estimate(0.33)}
    section = theory_section(
        config, {("main", 0.2, config.max_angle): shifted}, measured, discretisation=COARSE
    )
    assert all(np.isnan(row["transport"]) for row in section["rows"])
    assert "transport at b = 0.2 /mm not solved: the tally's x bins span" in section["text"]
    assert transport_theory.unsolved_reason(ds, config.check_distances) == ""


def test_a_tank_with_a_density_grid_is_refused_not_solved_as_a_uniform_slab(run):
    """The transport solution is for a homogeneous slab: a heterogeneous tank is refused by the solve
    and named as the transport column's reason, before any solve (a dropped check would solve the
    medium's uniform slab and give a column that looks valid)."""
    from mspsf.scene import DensityGrid
    from mspsf.validate.profiles import PlaneBins

    ds = run[1]
    tank, angle = transport_theory._setting(ds)
    lumpy = dataclasses.replace(tank, density=DensityGrid(np.ones((2, 2, 2))))
    with pytest.raises(ValueError, match="density grid"):
        transport_theory.plane_tallies(
            lumpy, angle, PlaneBins.of_dataset(ds), DISTANCES, discretisation=COARSE
        )
    heterogeneous = ds.assign_attrs(
        tank=json.dumps({**json.loads(ds.attrs["tank"]), "density": {"sha256": "0"}})
    )
    assert transport_theory.unsolved_reason(heterogeneous, DISTANCES) == transport_theory._HETEROGENEOUS
