"""BibTeX for gsph and for the methods a simulation used.

:func:`cite` returns the entry of the software (from ``CITATION.cff``) and of the method
paper, Inutsuka (2002), and, given a :class:`gsph.Simulation`, the papers of the scheme,
the gravity solver, the cooling and chemistry models and the test problem it ran.
"""
from . import __version__

__all__ = ["cite", "REFERENCES"]

#: BibTeX entries by key. Bibliographic data checked against the publishers' and ADS
#: records; a DOI is given only where it could be checked.
REFERENCES = {
    "gsph": f"""@software{{gsph,
  author  = {{{{The gsph developers}}}},
  title   = {{gsph: Godunov smoothed particle hydrodynamics in Python}},
  version = {{{__version__}}},
  year    = {{2026}},
  license = {{BSD-3-Clause}}
}}""",
    "Inutsuka2002": """@article{Inutsuka2002,
  author  = {Inutsuka, Shu-ichiro},
  title   = {Reformulation of Smoothed Particle Hydrodynamics with Riemann Solver},
  journal = {Journal of Computational Physics},
  year    = {2002},
  volume  = {179},
  number  = {1},
  pages   = {238--267},
  doi     = {10.1006/jcph.2002.7053}
}""",
    "Monaghan1992": """@article{Monaghan1992,
  author  = {Monaghan, J. J.},
  title   = {Smoothed Particle Hydrodynamics},
  journal = {Annual Review of Astronomy and Astrophysics},
  year    = {1992},
  volume  = {30},
  pages   = {543--574},
  doi     = {10.1146/annurev.aa.30.090192.002551}
}""",
    "Monaghan1997": """@article{Monaghan1997,
  author  = {Monaghan, J. J.},
  title   = {{SPH} and {Riemann} Solvers},
  journal = {Journal of Computational Physics},
  year    = {1997},
  volume  = {136},
  number  = {2},
  pages   = {298--307},
  doi     = {10.1006/jcph.1997.5732}
}""",
    "Balsara1995": """@article{Balsara1995,
  author  = {Balsara, Dinshaw S.},
  title   = {von {Neumann} Stability Analysis of Smoothed Particle Hydrodynamics:
             Suggestions for Optimal Algorithms},
  journal = {Journal of Computational Physics},
  year    = {1995},
  volume  = {121},
  pages   = {357--372}
}""",
    "BarnesHut1986": """@article{BarnesHut1986,
  author  = {Barnes, Josh and Hut, Piet},
  title   = {A hierarchical {$O(N \\log N)$} force-calculation algorithm},
  journal = {Nature},
  year    = {1986},
  volume  = {324},
  pages   = {446--449},
  doi     = {10.1038/324446a0}
}""",
    "KoyamaInutsuka2002": """@article{KoyamaInutsuka2002,
  author  = {Koyama, Hiroshi and Inutsuka, Shu-ichiro},
  title   = {An Origin of Supersonic Motions in Interstellar Clouds},
  journal = {The Astrophysical Journal Letters},
  year    = {2002},
  volume  = {564},
  pages   = {L97}
}""",
    "Townsend2009": """@article{Townsend2009,
  author  = {Townsend, R. H. D.},
  title   = {An Exact Integration Scheme for Radiative Cooling in Hydrodynamical
             Simulations},
  journal = {The Astrophysical Journal Supplement Series},
  year    = {2009},
  volume  = {181},
  pages   = {391}
}""",
    "Cen1992": """@article{Cen1992,
  author  = {Cen, Renyue},
  title   = {A Hydrodynamic Approach to Cosmology: Methodology},
  journal = {The Astrophysical Journal Supplement Series},
  year    = {1992},
  volume  = {78},
  pages   = {341}
}""",
    "HuiGnedin1997": """@article{HuiGnedin1997,
  author  = {Hui, Lam and Gnedin, Nickolay Y.},
  title   = {Equation of State of the Photoionized Intergalactic Medium},
  journal = {Monthly Notices of the Royal Astronomical Society},
  year    = {1997},
  volume  = {292},
  pages   = {27}
}""",
    "Evrard1988": """@article{Evrard1988,
  author  = {Evrard, August E.},
  title   = {Beyond {N}-body: {3D} cosmological gas dynamics},
  journal = {Monthly Notices of the Royal Astronomical Society},
  year    = {1988},
  volume  = {235},
  pages   = {911--934},
  doi     = {10.1093/mnras/235.3.911}
}""",
    "Sedov1959": """@book{Sedov1959,
  author    = {Sedov, L. I.},
  title     = {Similarity and Dimensional Methods in Mechanics},
  publisher = {Academic Press},
  address   = {New York},
  year      = {1959}
}""",
    "Taylor1950": """@article{Taylor1950,
  author  = {Taylor, Geoffrey Ingram},
  title   = {The formation of a blast wave by a very intense explosion.
             {I}. Theoretical discussion},
  journal = {Proceedings of the Royal Society of London. Series A},
  year    = {1950},
  volume  = {201},
  pages   = {159--174},
  doi     = {10.1098/rspa.1950.0049}
}""",
    "Sod1978": """@article{Sod1978,
  author  = {Sod, Gary A.},
  title   = {A survey of several finite difference methods for systems of nonlinear
             hyperbolic conservation laws},
  journal = {Journal of Computational Physics},
  year    = {1978},
  volume  = {27},
  number  = {1},
  pages   = {1--31},
  doi     = {10.1016/0021-9991(78)90023-2}
}""",
    "Noh1987": """@article{Noh1987,
  author  = {Noh, W. F.},
  title   = {Errors for calculations of strong shocks using an artificial viscosity
             and an artificial heat flux},
  journal = {Journal of Computational Physics},
  year    = {1987},
  volume  = {72},
  number  = {1},
  pages   = {78--120},
  doi     = {10.1016/0021-9991(87)90074-X}
}""",
    "PriceMonaghan2007": """@article{PriceMonaghan2007,
  author  = {Price, D. J. and Monaghan, J. J.},
  title   = {An energy-conserving formalism for adaptive gravitational force softening
             in smoothed particle hydrodynamics and {N}-body codes},
  journal = {Monthly Notices of the Royal Astronomical Society},
  year    = {2007},
  volume  = {374},
  number  = {4},
  pages   = {1347--1358},
  doi     = {10.1111/j.1365-2966.2006.11241.x}
}""",
    "McNally2012": """@article{McNally2012,
  author  = {McNally, Colin P. and Lyra, Wladimir and Passy, Jean-Claude},
  title   = {A well-posed {K}elvin-{H}elmholtz instability test and comparison},
  journal = {The Astrophysical Journal Supplement Series},
  year    = {2012},
  volume  = {201},
  number  = {2},
  pages   = {18},
  doi     = {10.1088/0067-0049/201/2/18}
}""",
    "LoubereShashkov2005": """@article{LoubereShashkov2005,
  author  = {Loub{\\`e}re, Rapha{\\"e}l and Shashkov, Mikhail J.},
  title   = {A subcell remapping method on staggered polygonal grids for
             arbitrary-{L}agrangian-{E}ulerian methods},
  journal = {Journal of Computational Physics},
  year    = {2005},
  volume  = {209},
  number  = {1},
  pages   = {105--138},
  doi     = {10.1016/j.jcp.2005.03.019}
}""",
}

# references of the ready-made scenes, by Scene.name
_SCENES = {
    "evrard": ("Evrard1988",),
    "sedov": ("Sedov1959", "Taylor1950"),
    "sod": ("Sod1978",),
    "noh": ("Noh1987",),
    "kelvin_helmholtz": ("McNally2012",),
    "leblanc": ("LoubereShashkov2005",),
}


def _keys(sim):
    """Keys of the references of the methods ``sim`` uses, in a fixed order."""
    from .gravity import Tree
    from .hydro import Godunov, StandardSPH
    from .thermo import (ConstantCoolingTime, HydrogenIonisation, KoyamaInutsuka2002,
                         PowerLaw)

    keys = ["gsph", "Inutsuka2002"]
    hydro = getattr(sim, "hydro", None)
    if isinstance(hydro, Godunov):
        keys.append("Inutsuka2002")
    elif isinstance(hydro, StandardSPH):
        keys += ["Monaghan1992", "Monaghan1997"]
        if getattr(hydro, "switch", None) == "balsara":
            keys.append("Balsara1995")
    gravity = getattr(sim, "gravity", None)
    if isinstance(gravity, Tree):
        keys.append("BarnesHut1986")
    if gravity is not None and gravity.dh_terms and hydro is not None:
        keys.append("PriceMonaghan2007")  # the dh/dx terms of the adaptive softening
    cooling = getattr(sim, "cooling", None)
    if isinstance(cooling, KoyamaInutsuka2002):
        keys.append("KoyamaInutsuka2002")
    elif isinstance(cooling, (PowerLaw, ConstantCoolingTime)):
        keys.append("Townsend2009")
    if isinstance(getattr(sim, "chemistry", None), HydrogenIonisation):
        keys += ["Cen1992", "HuiGnedin1997"]
    scene = getattr(sim, "scene", None)
    keys += _SCENES.get(getattr(scene, "name", None), ())
    return list(dict.fromkeys(keys))   # drop repeats, keep the order


def cite(sim=None):
    """BibTeX of gsph and of the methods a simulation used.

    Parameters
    ----------
    sim : gsph.Simulation, optional
        A simulation (run or not). Its hydro scheme (:class:`gsph.hydro.Godunov`:
        Inutsuka 2002; :class:`gsph.hydro.StandardSPH`: Monaghan 1992 and 1997, with
        Balsara 1995 for ``switch="balsara"``), gravity solver (:class:`gsph.gravity.Tree`:
        Barnes & Hut 1986; ``dh_terms`` in a hydro run: Price & Monaghan 2007),
        cooling (:class:`gsph.thermo.KoyamaInutsuka2002`: Koyama & Inutsuka 2002;
        :class:`~gsph.thermo.PowerLaw` and :class:`~gsph.thermo.ConstantCoolingTime`:
        Townsend 2009, exact integration),
        chemistry (:class:`gsph.thermo.HydrogenIonisation`: Cen 1992, Hui & Gnedin 1997)
        and ready-made problem (``evrard``, ``sedov``, ``sod``, ``noh``,
        ``kelvin_helmholtz``, ``leblanc``) add their papers.
        None: the software and the method paper, Inutsuka (2002), only.

    Returns
    -------
    str
        BibTeX entries separated by blank lines, each key once: ``gsph`` (the software)
        first, then ``Inutsuka2002``, then the others.

    Examples
    --------
    >>> import gsph
    >>> print(gsph.cite().splitlines()[0])
    @software{gsph,
    >>> sim = gsph.Simulation(gsph.problems.sod(n=40), hydro=gsph.hydro.StandardSPH())
    >>> for line in gsph.cite(sim).splitlines():
    ...     if line.startswith("@"):
    ...         print(line)
    @software{gsph,
    @article{Inutsuka2002,
    @article{Monaghan1992,
    @article{Monaghan1997,
    @article{Sod1978,
    """
    keys = ["gsph", "Inutsuka2002"] if sim is None else _keys(sim)
    return "\n\n".join(REFERENCES[k] for k in keys) + "\n"
