"""Every body region's ISO/TS 15066 values, pinned against the standard's table.

The table below is typed from ISO/TS 15066:2016, Annex A, Table A.2 (as public copies of the table
give it) independently of vphri_mj/human/iso.py, so that a change of any region's value there fails here:
the quasi-static force limit [N], the effective spring constant [N/mm], the effective mass m_H [kg],
and whether transient contact is permitted (not for the skull / forehead and the face). Where it is
permitted the transient limit is twice the quasi-static one (ISO/TS 15066 Annex A).
"""

from __future__ import annotations

import pytest

from vphri_mj.human import iso

#: region: (quasi-static force [N], effective spring constant [N/mm], effective mass [kg], transient allowed)
ANNEX_A = {
    "skull": (130, 150, 4.4, False),  # skull / forehead
    "face": (65, 75, 4.4, False),
    "neck": (150, 50, 1.2, True),
    "back": (210, 35, 40, True),  # back / shoulders
    "chest": (140, 25, 40, True),
    "abdomen": (110, 10, 40, True),
    "pelvis": (180, 25, 40, True),
    "upper_arm": (150, 30, 3, True),  # upper arm / elbow joint
    "lower_arm": (160, 40, 2, True),  # lower arm / wrist joint
    "hand": (140, 75, 0.6, True),  # hand / fingers
    "thigh": (220, 50, 75, True),  # thigh / knee
    "lower_leg": (130, 60, 75, True),
}


def test_every_annex_a_region_is_there_and_no_other():
    assert set(iso.REGIONS) == set(ANNEX_A)


@pytest.mark.parametrize("name", sorted(ANNEX_A))
def test_region_values_are_the_standards(name):
    force, k, mass, transient = ANNEX_A[name]
    r = iso.region(name)
    # Exact: the table's numbers are typed in, not computed, so any change is a change of the table.
    assert r.quasi_static_N == force
    assert r.stiffness_N_per_mm == k
    assert r.stiffness_N_per_m == 1000 * k
    assert r.mass_kg == mass
    assert r.transient_allowed is transient
    # Transient contact: 2x the quasi-static force where allowed; where not, the tool holds a transient
    # contact to the quasi-static limit (no higher force is permitted for it).
    assert r.transient_N == (2 * force if transient else force)


@pytest.mark.parametrize("name", sorted(ANNEX_A))
def test_verdict_uses_the_regions_limits(name):
    force, _, _, transient = ANNEX_A[name]
    limit = 2 * force if transient else force
    inside, outside = (iso.verdict(limit, force, name, mount="clamped"),
                       iso.verdict(1.01 * limit, 1.01 * force, name, mount="clamped"))
    assert inside["iso_transient_limit_N"] == limit and inside["iso_quasi_static_limit_N"] == force
    assert inside["peak_within_transient_limit"] and inside["final_within_quasi_static_limit"]
    assert not outside["peak_within_transient_limit"] and not outside["final_within_quasi_static_limit"]
