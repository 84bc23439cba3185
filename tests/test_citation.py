"""gsph.cite: BibTeX of the package and of the methods a simulation used."""
import re

import pytest

import gsph
from gsph.citation import REFERENCES

ENTRY = re.compile(r"^@(\w+)\{([^,\s]+),", re.MULTILINE)


def entries(bib):
    """(type, key) of every entry, after checking that the text is valid-looking BibTeX."""
    depth = 0
    for ch in bib:
        depth += {"{": 1, "}": -1}.get(ch, 0)
        assert depth >= 0, "closing brace without an opening one"
    assert depth == 0, "unbalanced braces"
    found = ENTRY.findall(bib)
    keys = [k for _, k in found]
    assert len(keys) == len(set(keys)), f"duplicate keys: {keys}"
    # each entry is one block: as many entries as '@' at a line start
    assert len(found) == len(re.findall(r"^@", bib, re.MULTILINE))
    for block in bib.strip().split("\n\n"):
        assert block.startswith("@") and block.endswith("}")
        assert block.count("{") == block.count("}")
    return found


def keys_of(bib):
    return [k for _, k in entries(bib)]


def test_every_reference_is_valid_bibtex():
    for key, entry in REFERENCES.items():
        assert keys_of(entry) == [key]
        assert re.search(r"^\s+year\s+=\s+\{\d{4}\}", entry, re.MULTILINE)


def test_no_argument_is_package_and_method_paper():
    bib = gsph.cite()
    assert keys_of(bib) == ["gsph", "Inutsuka2002"]
    assert f"version = {{{gsph.__version__}}}" in bib
    assert "The gsph developers" in bib and "{2026}" in bib
    assert "10.1006/jcph.2002.7053" in bib


def test_godunov_sod_run():
    sim = gsph.Simulation(gsph.problems.sod(n=40))
    sim.run(0.01, progress=False)
    keys = keys_of(gsph.cite(sim))
    assert keys == ["gsph", "Inutsuka2002", "Sod1978"]


def test_standard_sph_with_balsara():
    sim = gsph.Simulation(gsph.problems.sod(n=40),
                          hydro=gsph.hydro.StandardSPH(switch="balsara"))
    keys = keys_of(gsph.cite(sim))
    for key in ("gsph", "Inutsuka2002", "Monaghan1992", "Monaghan1997", "Balsara1995",
                "Sod1978"):
        assert key in keys
    plain = keys_of(gsph.cite(gsph.Simulation(gsph.problems.sod(n=40),
                                              hydro=gsph.hydro.StandardSPH())))
    assert "Balsara1995" not in plain and "Monaghan1997" in plain


def test_tree_gravity_run():
    sim = gsph.Simulation(gsph.problems.plummer(n=200), hydro=False,
                          gravity=gsph.gravity.Tree())
    keys = keys_of(gsph.cite(sim))
    assert "BarnesHut1986" in keys and "10.1038/324446a0" in gsph.cite(sim)
    assert "Monaghan1992" not in keys
    assert "PriceMonaghan2007" not in keys  # no hydro: h stays fixed, no dh/dx terms


def test_dh_terms_cite_price_monaghan():
    scene = gsph.problems.evrard(n=200)
    for gravity, cited in ((gsph.gravity.Direct(dh_terms=True), True),
                           (gsph.gravity.Direct(), False),
                           (gsph.gravity.Direct(softening=0.05), False)):
        keys = keys_of(gsph.cite(gsph.Simulation(scene, gravity=gravity)))
        assert ("PriceMonaghan2007" in keys) == cited


@pytest.mark.parametrize("cooling, key", [
    (gsph.thermo.ConstantCoolingTime(tau=1.0), "Townsend2009"),
    (gsph.thermo.PowerLaw(A=1.0, beta=2.0), "Townsend2009"),
    (gsph.thermo.KoyamaInutsuka2002(), "KoyamaInutsuka2002"),
])
def test_cooling_models(cooling, key):
    class Fake:   # cite() only reads the attributes, so no unit system is needed
        hydro = gsph.hydro.Godunov()
        gravity = None
        chemistry = None
        scene = None
    Fake.cooling = cooling
    assert key in keys_of(gsph.cite(Fake()))


def test_chemistry_and_scenes():
    class Fake:
        hydro = gsph.hydro.Godunov()
        gravity = gsph.gravity.Direct()
        cooling = None
        chemistry = gsph.thermo.HydrogenIonisation()

    for name, expected in [("evrard", ["Evrard1988"]), ("sedov", ["Sedov1959", "Taylor1950"]),
                           ("noh", ["Noh1987"]), ("kelvin_helmholtz", ["McNally2012"]),
                           ("leblanc", ["LoubereShashkov2005"]), ("custom", [])]:
        Fake.scene = type("S", (), {"name": name})()
        keys = keys_of(gsph.cite(Fake()))
        assert keys[:2] == ["gsph", "Inutsuka2002"]
        assert "Cen1992" in keys and "HuiGnedin1997" in keys
        assert "BarnesHut1986" not in keys          # direct summation has no paper
        assert all(k in keys for k in expected)
