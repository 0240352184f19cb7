"""The thin pre-screen's repair rounds (mesh splits) leave the final rule its B-rep rounds (docs/design.md
section 7 "Pre-screen before the B-rep", section 20): the full Stanford bunny's first candidate failed
by 0.05 points after its one remaining B-rep round, and passed with --allow-thin (no pre-screen)."""

from types import SimpleNamespace

import core.realize.realization as rz


def test_prescreen_repairs_do_not_spend_the_final_rules_rounds(monkeypatch):
    before, repaired = object(), object()
    seen = {}

    def screen(shape, model, part, tau, *, allow_thin, thin_repairs, tooth_near):
        seen.update(model=model, thin_repairs=thin_repairs)
        return {"ran": True, "repairs": [{"round_excess": 0.0525, "changes": []}]}, repaired, None, 1

    monkeypatch.setattr(rz, "screen_candidate", screen)
    monkeypatch.setattr(rz, "retry_with_steps", lambda *args: args[-1])
    ctx = SimpleNamespace(
        shape=None,
        model=before,
        part=None,
        tau=0.005,
        opts=SimpleNamespace(allow_thin=False),
        thin_repairs=2,
        checks={},
        timings={},
    )
    rz.prescreen_thin(ctx)
    assert seen == {"model": before, "thin_repairs": 2}
    assert ctx.model is repaired  # the pre-screen's repair is what the B-rep is built from
    assert ctx.thin_repairs == 2  # was 1: the final rule had one round left, as with --allow-thin it has two
    assert ctx.checks["thin_prescreen"]["repairs"][0]["round_excess"] == 0.0525
