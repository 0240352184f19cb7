"""The nominal parts' verification made in the fillet stage's tail (docs/design.md 17.19): called once, with the
realization's nominal parts, when at most one fillet attempt is left; its report is the serial verification's;
an error it meets is raised where the serial verification would raise it."""

from __future__ import annotations

import multiprocessing as mp

import pytest

from core.errors import InputError
from core.nominal_ahead import NominalAhead
from core.realize import fillet, realize
from core.verifier import verify
from tests.example_model import TETRA, tetra_sphere


@pytest.fixture(scope="module")
def sphere4():
    return tetra_sphere()


def _report(rep) -> dict:
    out = rep.to_dict()
    out.pop("timings")
    return out


def test_called_once_in_the_tail_with_the_nominal_parts_and_its_report_is_the_serial_one(sphere4, monkeypatch):
    shape, model = sphere4
    attempts: list[fillet.Attempt] = []
    real_attempt = fillet.Attempt

    def spy(*args, **kw):
        attempts.append(real_attempt(*args, **kw))
        return attempts[-1]

    monkeypatch.setattr(fillet, "Attempt", spy)
    ahead = NominalAhead(TETRA, curved=True)
    alive_at_call: list[int] = []

    def beside(parts):
        alive_at_call.append(sum(a.proc.is_alive() for a in attempts))
        ahead(parts)

    r = realize(shape, model, clearance=0.4, fillet=1.0, beside_rounds=beside)
    assert len(attempts) >= 4 and alive_at_call in ([0], [1])  # four parts rounded side by side, then the tail
    assert ahead.parts is not None and all(a is b for a, b in zip(ahead.parts, r.nominal_parts))
    assert [p.label for p in r.nominal_parts] == ["part 1", "part 2", "part 3", "part 4"]
    made = ahead.report_for(r.nominal_parts)
    assert made is not None
    assert _report(made) == _report(verify(list(r.nominal_parts), directions=TETRA, gap=0.0, curved=True))
    assert ahead.report_for(r.parts) is None  # other solids: the pipeline verifies them itself
    assert not mp.active_children()


def test_not_called_without_fillets(sphere4):
    shape, model = sphere4
    calls: list[int] = []
    realize(shape, model, clearance=0.4, beside_rounds=lambda parts: calls.append(len(parts)))
    assert calls == []


def test_an_error_is_raised_where_the_serial_verification_would_raise_it(sphere4, monkeypatch):
    shape, _ = sphere4

    def overlapping(*args, **kw):
        raise InputError("parts 1 and 2 overlap on purpose")

    monkeypatch.setattr("core.verifier.verify", overlapping)
    parts = [shape, shape.moved(shape.location)]
    ahead = NominalAhead(TETRA[:2], curved=True)
    ahead(parts)  # the fillet stage goes on
    assert ahead.report_for([shape]) is None
    with pytest.raises(InputError, match="on purpose"):
        ahead.report_for(parts)
