"""docs/writing-plugins.md's detector, intent classifier and confirmer, from the doc's own text,
as a third party would use them: registered through the documented fixture they show in
`plugins list` and `doctor`, run together in a session, and `mindeye eval intent` scores the
classifier beside a built-in one."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from .conftest import LOOK_AT_KETTLE_THEN_CUP, components_for, make_recording

EXAMPLES = {"A detector": ("doc-detector", "detector", "recorded-boxes"),
            "An intent classifier": ("doc-classifier", "intent_classifier", "gaze-on-object"),
            "A confirmer with its own prompt": ("doc-confirmer", "confirmer", "double-blink")}


@pytest.fixture
def documented(mindeye_plugin, doc_example, tmp_path, monkeypatch):
    """The host with the three documented plugins, and a config in tmp_path selecting them."""
    for heading, (plugin, _kind, _name) in EXAMPLES.items():
        host = mindeye_plugin(doc_example(heading), name=plugin)
    (tmp_path / "mindeye.toml").write_text(
        '[detector]\nname = "recorded-boxes"\n[intent]\nname = "gaze-on-object"\n'
        '[confirm]\nname = "double-blink+keys"\n')
    monkeypatch.chdir(tmp_path)
    return host


def _cli(args):
    from click.testing import CliRunner

    from mindeye_kit.cli import _install_commands, cli

    _install_commands()
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    text = result.stdout
    return json.loads(text[min(i for i in (text.find("["), text.find("{")) if i >= 0):])


def test_the_documented_plugins_show_in_plugins_list_and_doctor(documented):
    from mindeye_kit.config import load_config
    from mindeye_kit.diagnosis import diagnose

    rows = {r["name"]: r for r in _cli(["plugins", "list", "--json"])}
    for _plugin, kind, name in EXAMPLES.values():
        assert (rows[name]["kind"], rows[name]["status"]) == (kind, "ok"), rows[name]
    checks = {what: (status, detail) for status, what, detail in diagnose(load_config())}
    for what in ("detector 'recorded-boxes'", "intent_classifier 'gaze-on-object'",
                 "confirmer 'double-blink'"):
        assert checks[what][0] == "ok", (what, checks.get(what))


@pytest.mark.slow
def test_the_documented_plugins_run_a_session_together(documented, tmp_path):
    from mindeye_kit.config import load_config
    from mindeye_kit.session import Session, SessionSettings
    from mindeye_kit.session.components import make_confirmer
    from mindeye_kit.types import ObjectsUpdated, QuestionAsked

    host, loaded = documented, load_config()
    confirmer = make_confirmer(host, loaded, loaded.config.confirm.name)
    components = replace(components_for(host, make_recording(LOOK_AT_KETTLE_THEN_CUP)),
                         detector=host.create("detector", "recorded-boxes", {}),
                         classifier=host.create("intent_classifier", "gaze-on-object", {}),
                         confirmer=confirmer)
    session = Session(components, SessionSettings(settle_s=2.0, max_attempts=1),
                      out_dir=tmp_path / "s")
    asked, seen = [], set()

    def on_event(event):
        if isinstance(event, ObjectsUpdated):
            seen.update(o.label for o in event.objects)
        if isinstance(event, QuestionAsked):
            asked.append(event.intention.text)
            session.push_key("y")  # the keys member answers; double-blink hears the same stream

    outcome = session.run(on_event)
    assert outcome.success, outcome.reason
    assert asked == ["Pour water from the kettle into the cup"]
    assert [s.skill for s in components.robot.steps] == ["grasp", "pour", "go_home"]
    # What the detector's boxes gave the session while it ran (not the last frame's objects:
    # the detector runs in its own worker, and on a loaded machine a replay at full speed can
    # outrun it by more than the 3 s after which an undetected object is dropped).
    assert seen == {"kettle", "cup", "plant"}


@pytest.mark.slow
def test_eval_intent_scores_the_documented_classifier_beside_dwell(documented, tmp_path):
    from mindeye_kit.sim.synth import synth_dataset

    synth_dataset(tmp_path / "ds", subjects=2, minutes=0.5, seed=0)
    result = _cli(["eval", "intent", str(tmp_path / "ds"), "--protocol", "loso",
                   "--models", "dwell,gaze-on-object", "--json"])
    assert set(result["models"]) == {"dwell", "gaze-on-object"}
    mine = result["models"]["gaze-on-object"]
    assert len(mine["folds"]) == 2 and 0 <= mine["accuracy"]["mean"] <= 1
