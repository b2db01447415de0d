"""The objectives declare what the kernels integrate (issue 23 step 2).

What is compared: :attr:`agclab.objectives.Objective.quadrature` of each objective with its
definition (:mod:`agclab.objectives`' docstring), and the increments the generated stage
loop and fused step add to the objective columns: they follow the declaration (a changed
declaration changes the emitted line, and nothing else names the integrands).  Exact text.
"""

from __future__ import annotations

import re

import agclab as ag
from agclab import objectives
from agclab.kernel import Emitter, generate_source
from agclab.objectives import Integrand, Objective, Quadrature


def test_each_integral_objective_declares_its_integrand():
    q = {o: o.quadrature for o in Objective}
    assert q == {Objective.ITAE: Quadrature(Integrand.ABS_ACE, True),
                 Objective.IAE: Quadrature(Integrand.ABS_ACE, False),
                 Objective.ITSE: Quadrature(Integrand.SQ_ACE, True),
                 Objective.ISE: Quadrature(Integrand.SQ_ACE, False),
                 Objective.ITAE_FT: Quadrature(Integrand.FREQ_TIE, True),
                 Objective.EFFORT: Quadrature(Integrand.EFFORT, False),
                 Objective.MAX_DF: None}


def _increments(cs, obj: Objective) -> set[str]:
    """What the generated kernels add to ``obj``'s column of the work array."""
    em = Emitter(cs, 0.01)
    row = re.escape(em.w(em.oJ + obj.index))
    return set(re.findall(rf"{row} \+= (.*)", generate_source(cs, 0.01)))


def test_the_kernels_integrate_what_the_objectives_declare(monkeypatch):
    for kind in (ag.PI, ag.FPID):  # the fused step, the stage loop
        cs = ag.compile_system(ag.load_builtin("seed-paper"), kind, facts=True)
        got = _increments(cs, Objective.ITAE)
        assert got and all(re.fullmatch(r"wt\d? \* tq\d? \* ia(_\d)?", g) for g in got), got
        monkeypatch.setitem(objectives._QUADRATURE, Objective.ITAE, Quadrature(Integrand.SQ_ACE, False))
        again = ag.compile_system(ag.load_builtin("seed-paper"), kind, facts=True)  # a fresh emitter
        after = _increments(again, Objective.ITAE)
        assert after and all(re.fullmatch(r"wt\d? \* iq(_\d)?", g) for g in after), after
        monkeypatch.undo()
