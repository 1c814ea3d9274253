"""The checks of `mindeye doctor` and the TUI's Doctor screen: does every configured plugin load
and have what it needs, is there audio? Rows of (status, what, advice)."""

from __future__ import annotations

from .errors import MindeyeError
from .plugins import get_host
from .session.components import confirmer_members


def diagnose(loaded) -> list[tuple[str, str, str]]:
    """(status, what, advice) rows; status is 'ok', 'warn' or 'fail'."""
    host = get_host()
    config = loaded.config
    rows: list[tuple[str, str, str]] = []
    for failure in host.failures:
        rows.append(("fail", f"plugin {failure.plugin} ({failure.distribution})",
                     f"failed at {failure.stage}: {failure.error}. Reinstall or fix it, or leave "
                     f"it out with MINDEYE_LOAD_PLUGINS."))
    try:
        host.check_plugin_sections(config, where=str(loaded.path or "config"))
    except MindeyeError as exc:
        rows.append(("fail", "plugin sections", str(exc)))
    for kind, name in _selected_plugins(host, loaded, rows):
        what = f"{kind} {name!r}"
        try:
            reg = host.get(kind, name)
            options = host.validate_options(kind, name, config.plugin_options(name))
        except MindeyeError as exc:
            rows.append(("fail", what, str(exc)))
            continue
        try:
            problems = reg.self_check(options)
        except Exception as exc:  # noqa: BLE001 - a broken self-check is one failed row
            problems = [f"its self-check raised {type(exc).__name__}: {exc}"]
        if problems:
            rows.extend(("fail", what, p) for p in problems)
        else:
            rows.append(("ok", what, f"from {reg.distribution}"))
    rows.append(_audio_row())
    return rows


def _selected_plugins(host, loaded, rows) -> list[tuple[str, str]]:
    """(kind, name) of every plugin the config selects; a confirmer combination is checked
    member by member, with the session's own resolver."""
    selected = []
    for kind, name in loaded.config.selected().items():
        if kind != "confirmer":
            selected.append((kind, name))
            continue
        try:
            members = confirmer_members(host, loaded, name)
        except MindeyeError as exc:
            rows.append(("fail", f"confirmer {name!r}", str(exc)))
            continue
        selected.extend(("confirmer", member) for member in members)
    return selected


def _audio_row() -> tuple[str, str, str]:
    try:
        import sounddevice
    except OSError as exc:
        return ("warn", "audio output", f"PortAudio is missing ({exc}); speech will be written to "
                "WAV files. Install it with `apt-get install libportaudio2` to hear it.")
    try:
        device = sounddevice.query_devices(kind="output")
    except Exception:  # noqa: BLE001 - sounddevice raises PortAudioError for "no device"
        return ("warn", "audio output", "no audio output device; speech will be written to WAV "
                "files in the session folder.")
    return ("ok", "audio output", str(device.get("name", "default device")))
