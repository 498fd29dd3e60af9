"""The paper's published values (Tables 5 and 6) and what decisions derive from them."""

from __future__ import annotations

import math

import pytest

from idiorust import paper


def test_tables_cover_the_papers_rows() -> None:
    m1 = [s for (w, s) in paper.TABLE5 if w == "M1"]
    assert m1 == ["ID"] + [f"R{i}" for i in range(1, 10)]
    assert [s for (w, s) in paper.TABLE5 if w == "M2"] == ["ID", "R8"]
    assert set(paper.TABLE6) == {k for k in paper.TABLE5 if k[1] != "ID"}
    assert paper.paper_worlds() == ("M1", "M2")


def test_phi_recomputed_from_the_papers_means() -> None:
    # decisions: mean T / mean sigma = 6.69 in M1; the rows' F imply 6.76-6.90.
    assert round(paper.paper_phi("M1"), 2) == 6.69
    implied = [paper.paper_implied_phi(w, s) for (w, s) in paper.TABLE5 if w == "M1"]
    assert round(min(implied), 2) == 6.76
    assert round(max(implied), 2) == 6.90
    # the two M2 rows imply different phi
    m2 = [paper.paper_implied_phi("M2", s) for s in ("ID", "R8")]
    assert not math.isclose(m2[0], m2[1], rel_tol=0.01)


def test_recomputed_f_formula() -> None:
    # By hand from Table 5: the ten M1 rows average T 299.7 and sigma 44.8, so phi = 6.690;
    # I_D's row (T 218, sigma 21) gives F = (218 + 6.690 * 21) / 2 = 179.24 (published: 180).
    assert paper.TABLE5[("M1", "ID")].T == 218 and paper.TABLE5[("M1", "ID")].sigma == 21
    assert paper.paper_phi("M1") == pytest.approx(299.7 / 44.8)
    assert paper.paper_recomputed_f("M1", "ID") == pytest.approx(179.24, abs=0.005)
    with pytest.raises(KeyError):
        paper.paper_phi("M3")


def test_significant_pairs_match_the_finding_text() -> None:
    # finding 2: significant except R8 (all three), R7 (sigma) and R9 (T)
    pairs = paper.significant_pairs("M1")
    not_significant = sorted(k for k, v in pairs.items() if not v)
    assert not_significant == [("R7", "sigma"), ("R8", "F"), ("R8", "T"), ("R8", "sigma"),
                               ("R9", "T")]  # fmt: skip
    assert len(pairs) == 27
    m2 = paper.significant_pairs("M2")
    assert m2 == {("R8", "T"): False, ("R8", "sigma"): True, ("R8", "F"): True}
    with pytest.raises(KeyError):
        paper.TABLE6[("M1", "R1")].get("mu")
