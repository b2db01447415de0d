"""The wiring table (issue 23 step 2): a role's inputs are its row of one table.

What is compared: the roles' ``inputs``/``outputs`` with the keys of
:data:`agclab.components.wiring.WIRING`; a controller that reads an input its role does not
give (``u.Pgen``) is refused, and compiles once that input is one more entry of the
controller's row, reading the signal the entry names (the compiler and the kernel's graph
have no list of inputs of their own); the signal vocabulary against the names the
trajectory files have always used.  Exact (names and structure, no tolerance).
"""

from __future__ import annotations

from dataclasses import replace

import pytest

import agclab as ag
from agclab.components import Controller, Param, ParamKind, State, expr as E
from agclab.components import signals as S
from agclab.components import base
from agclab.components.wiring import WIRING, Port, Role, Signal
from agclab.errors import ComponentError
from agclab.kernel import system_graph

ROLE_CLASSES = {Role.CONTROLLER: base.Controller, Role.UNIT: base.GeneratingUnit, Role.FACTS: base.Facts,
                Role.STORAGE: base.Storage, Role.SOURCE: base.Source, Role.AREA: base.AreaDynamics,
                Role.LINE: base.TieLineDynamics, Role.MODIFIER: base.SignalDelay}


@pytest.mark.parametrize("role", list(ROLE_CLASSES), ids=lambda r: r.value)
def test_the_roles_inputs_and_outputs_are_the_tables_keys(role):
    cls = ROLE_CLASSES[role]
    assert cls.inputs == tuple(WIRING[role].inputs)
    assert cls.outputs == tuple(WIRING[role].outputs)
    assert set(cls.required_outputs) <= set(cls.outputs)


class ReadsPgen(Controller):
    """A PI on ACE that also feeds back the area's generation (an input no controller has)."""

    inputs = Controller.inputs + ("Pgen",)
    KP = Param(0.2, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
    states = (State("int", "integral of ACE", "pu s"),)

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        y.uc = -(p.KP * u.ace + x.int) - 0.5 * u.Pgen


def test_a_new_role_input_is_one_line_of_the_wiring_table(monkeypatch):
    system = ag.load_builtin("seed-paper")
    with pytest.raises(ComponentError, match=r"declares input\(s\) 'Pgen'; a controller block is given "
                                             r"'ace', 'dace', 'df', 'Ptie'"):
        ag.compile_system(system, ag.ControllerSpec(ReadsPgen), facts=False)
    row = WIRING[Role.CONTROLLER]
    monkeypatch.setitem(WIRING, Role.CONTROLLER,
                        replace(row, inputs={**row.inputs, "Pgen": lambda s: Signal(S.pgen(s.area))}))
    cs = ag.compile_system(system, ag.ControllerSpec(ReadsPgen), facts=False)
    for i in range(cs.n_areas):
        ctrl = next(b for b in cs.blocks if b.role is Role.CONTROLLER and b.prefix == f"area{i + 1}")
        assert ctrl.inputs["Pgen"] == Signal(f"Pgen{i + 1}")
        read = {n.value for n in E.walk([system_graph(cs).signals[f"uc{i + 1}"]]) if n.op == "signal"}
        assert f"Pgen{i + 1}" in read


def test_a_port_an_input_reads_stays_open_and_the_others_become_signals():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.PI, facts=True)
    g = system_graph(cs)
    read = {b.name for blk in cs.blocks for b in blk.inputs.values() if isinstance(b, Port)}
    assert read and all(n.startswith(("flow:", "dflow:")) for n in read)
    assert not read & set(g.signals)
    for i in range(cs.n_areas):
        assert {S.pgen(i), S.ptie(i), S.dptie(i)} <= set(g.signals)


def test_the_signal_vocabulary_names_what_the_trajectory_files_hold():
    assert [S.df(0), S.ace(1), S.dace(2), S.ptie(0), S.dptie(0), S.pgen(0), S.u(0), S.uc(0)] == [
        "df1", "ace2", "dace3", "Ptie1", "dPtie1", "Pgen1", "u1", "uc1"]
    assert (S.pm(0, 1), S.pt(2, 0), S.flow("line12"), S.dflow("line12"), S.dline("line12")) == (
        "Pm1.2", "Pt3.1", "flow:line12", "dflow:line12", "dline12")
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.PI, facts=True)
    assert cs.signal_names[:3] == ("df1", "df2", "df3")
    assert {"ace1", "u3", "uc2", "Ptie1", "Pm1.1", "Pt1.1"} <= set(cs.signal_names)
