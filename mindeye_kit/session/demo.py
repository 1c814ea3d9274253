"""`mindeye demo` / `mindeye run`: one session, in the TUI on a terminal, else headless.

Headless, the session runs in a worker thread and the main thread prints the transcript;
Ctrl-C stops the robot first, then the session saves its recording, then the process exits.
"""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import click

from ..errors import MindeyeError
from ..types import Outcome
from .transcript import printer


def _tui_live():
    """The TUI's `run_live(loaded, *, seed, session_factory)`, or None where there is no TUI."""
    try:
        from .. import tui
    except ImportError:
        return None
    return getattr(tui, "run_live", None)


def run_headless(session, echo=click.echo, also=None) -> Outcome:
    """Run the session in a worker and print its transcript; Ctrl-C = emergency stop.
    `also(event)` sees every event too (e.g. to hand keyboard answers over)."""
    result: dict[str, Outcome] = {}
    lines = printer(echo)
    lock = threading.Lock()

    def on_event(event) -> None:
        with lock:
            lines(event)
        if also is not None:
            also(event)

    worker = threading.Thread(target=lambda: result.setdefault("outcome", session.run(on_event)),
                              name="mindeye-session", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(timeout=0.2)
    except KeyboardInterrupt:
        echo("interrupted: stopping the robot, saving the session ...", err=True)
        session.emergency_stop("interrupted (Ctrl-C)")
        worker.join(timeout=30)
        raise
    return result.get("outcome") or session.outcome


_LEAVE_AT_ONCE = False


def allow_fast_exit() -> None:
    """Say that this command has ended its session and saved everything: if a plugin call
    that hit its timeout is still running, the process may leave at once (`cli.main` does it,
    see fast_exit_if_calls_linger). Only the console script acts on it, never a command run
    inside another process (a test's CliRunner)."""
    global _LEAVE_AT_ONCE
    _LEAVE_AT_ONCE = True


def fast_exit_if_calls_linger(code: int = 0) -> None:
    """End the process now when a command allowed it and a timed-out plugin call still runs.

    A timed-out call (an LLM stuck in torch, say) cannot be killed from Python; left alive at
    interpreter shutdown, native code aborts the process ("terminate called without an
    active exception", exit 134) after the session has already ended and saved. Everything
    is written and flushed by now, so leave at once with the real exit status."""
    import os

    if not _LEAVE_AT_ONCE:
        return
    lingering = [t for t in threading.enumerate()
                 if t.is_alive() and t.daemon and t.name.startswith("mindeye-")]
    if lingering:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def describe_plugins(session) -> str:
    names = session.c.names
    order = ("gaze_source", "detector", "intent_classifier", "llm", "confirmer", "voice", "robot")
    return ", ".join(f"{k.replace('_', ' ')}={names[k]}" for k in order if k in names)


def start_session(loaded_config, *, seed: int, out_dir: Path | None = None, headless: bool,
                  source_overrides: dict | None = None):
    from .machine import Session

    click.echo("MindEye Kit: starting the session (loading the models) ...", err=True)
    session = Session.from_config(loaded_config, out_dir=out_dir, seed=seed,
                                  source_overrides=source_overrides)
    return session


def _fall_back_where_missing(loaded_config, echo=click.echo) -> None:
    """The embedded default names parts other issues ship (the intent checkpoint). Where
    one is not there yet and the user did not choose it, say so plainly and use the
    nearest part that exists, rather than not running at all. Never a stand-in that only
    pretends: the fallback is a real, documented baseline."""
    from ..plugins import get_host

    cfg = loaded_config.config
    if loaded_config.origin("intent.name") != "default":
        return
    host = get_host()
    try:
        reg = host.get("intent_classifier", cfg.intent.name)
    except MindeyeError:
        problems = [f"no intent classifier named {cfg.intent.name!r} is installed"]
    else:
        doctor = getattr(reg.factory, "doctor", None)
        problems = doctor(**cfg.plugin_options(cfg.intent.name)) if callable(doctor) else []
    if problems and cfg.intent.name != "dwell":
        echo(f"note: {problems[0]}")
        echo(f"note: the demo uses the 'dwell' baseline (Shafti et al. 2019) instead of "
             f"{cfg.intent.name!r} until that is fixed.")
        cfg.intent.name = "dwell"


def run_demo(loaded_config, headless: bool, seed: int, *, out_dir: Path | None = None,
             source_overrides: dict | None = None, fallbacks: bool = True) -> Outcome | None:
    """The embedded default session. Exit status 0 when the session ends (either way);
    a plugin that can't start is a MindeyeError (one line, exit 2)."""
    if fallbacks:
        _fall_back_where_missing(loaded_config)
    # The TUI needs a terminal on both ends: `make demo </dev/null` is headless.
    interactive = sys.stdout.isatty() and sys.stdin.isatty()
    live = _tui_live() if not headless and interactive else None
    if live is not None:
        def factory():  # called in the TUI's worker: the models load there, not in the UI
            from .machine import Session

            return Session.from_config(loaded_config, out_dir=out_dir, seed=seed,
                                       source_overrides=source_overrides)

        return live(loaded_config, seed=seed, session_factory=factory)
    if source_overrides is None and loaded_config.config.gaze.source == "sim-user":
        # Headless nobody watches the scene: 10 frames/s keep detection exact and save CPU.
        configured = loaded_config.config.plugin_options("sim-user")
        source_overrides = {"frame_rate_hz": configured.get("frame_rate_hz", 10.0)}
    session = start_session(loaded_config, seed=seed, out_dir=out_dir, headless=True,
                            source_overrides=source_overrides)
    click.echo(f"session {session.session_id}: {describe_plugins(session)}")
    if session.scenario is not None:
        objects = ", ".join(o.label for o in session.scenario.objects)
        click.echo(f"scene: {objects}  (the simulated user's hidden intention: "
                   f"{session.scenario.intention})")
    outcome = run_headless(session)
    if outcome is None:
        raise MindeyeError("the session ended without an outcome; see its log in "
                           f"{session.out_dir / 'session.jsonl'}")
    click.echo(f"log: {session.out_dir / 'session.jsonl'}")
    if session.recording_path is not None:
        click.echo(f"recording: {session.recording_path}  "
                   f"(replay it with `mindeye replay {session.recording_path}`)")
    allow_fast_exit()
    return outcome
