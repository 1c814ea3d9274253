"""The "pupil-labs" source against a real local Companion server (HTTP + Time Echo + RTSP),
through the unmodified pupil-labs-realtime-api library."""

from __future__ import annotations

import threading
import time

import pytest

from mindeye_kit.errors import ConfigError
from mindeye_kit.protocols import GazeSource
from mindeye_kit.types import EyeEvent, GazeSample, SourceStatus
from mindeye_pupil_labs import PupilLabsError, PupilLabsSource
from mindeye_pupil_labs.mapping import event_time

pytest.importorskip("pupil_labs.realtime_api")

FAST = dict(heartbeat_s=0.3, stall_timeout_s=1.0, backoff_initial_s=0.2, backoff_max_s=0.5,
            connect_timeout_s=2.0, reorder_window_ms=100)


def open_source(companion, **options) -> PupilLabsSource:
    return PupilLabsSource(address="127.0.0.1", port=companion.http_port, **{**FAST, **options})


def run_for(source: PupilLabsSource, seconds: float, *, at=()) -> list:
    """Collect the stream for `seconds`; `at` = [(delay_s, fn)] run from timer threads."""
    timers = [threading.Timer(delay, fn) for delay, fn in at]
    timers.append(threading.Timer(seconds, source.close))
    for timer in timers:
        timer.start()
    events = []
    try:
        for event in source.stream():
            events.append((time.time_ns(), event))
    finally:
        for timer in timers:
            timer.cancel()
    return events


def test_live_gaze_and_eye_events_on_the_host_clock(companion):
    source = open_source(companion)
    assert isinstance(source, GazeSource)
    assert source.scene_size == (1600, 1200)  # Neon
    # The phone runs 250 ms behind; Time Echo measured it.
    assert abs(source.clock.offset_ns - 250_000_000) < 5_000_000
    events = run_for(source, 1.5)
    kinds = [e for _, e in events]
    assert kinds[0].status == "connected" and "Test Companion (Neon)" in kinds[0].message
    assert kinds[-1].status == "ended"
    samples = [(recv, e) for recv, e in events if isinstance(e, GazeSample)]
    assert len(samples) > 100
    assert all(e.worn for _, e in samples)
    # Every sample the phone sent is delivered, none skipped (unlike simple.Device's
    # newest-only queue): the server counts x up by one per packet.
    assert [e.x for _, e in samples[:100]] == [100.0 + i for i in range(100)]
    # On the host clock: each sample is released one 100 ms reorder window after it was
    # taken. Uncorrected phone timestamps would lag by 350 ms, a wrong sign by -150 ms.
    lags_ms = sorted((recv - e.t_ns) / 1e6 for recv, e in samples)
    assert 80 < lags_ms[len(lags_ms) // 2] < 300
    times = [event_time(e) for _, e in events if not isinstance(e, SourceStatus)]
    assert times == sorted(times)
    blinks = [e for _, e in events if isinstance(e, EyeEvent)]
    assert blinks and blinks[0].kind == "blink"
    assert blinks[0].end_ns - blinks[0].start_ns == 100_000_000


def test_a_dropped_link_pauses_reconnects_with_backoff_and_resumes(companion):
    source = open_source(companion, reconnect_timeout_s=10)
    events = run_for(source, 4.0, at=[(1.0, companion.drop), (2.0, companion.restore)])
    statuses = [(i, e) for i, (_, e) in enumerate(events) if isinstance(e, SourceStatus)]
    assert [e.status for _, e in statuses] == ["connected", "paused", "resumed", "ended"]
    paused = statuses[1][1]
    assert "lost the link to Test Companion" in paused.message
    assert "reconnecting" in statuses[1][1].message and "tries" in statuses[2][1].message
    resumed_at = statuses[2][0]
    after = [e for _, e in events[resumed_at:] if isinstance(e, GazeSample)]
    before = [e for _, e in events[:statuses[1][0]] if isinstance(e, GazeSample)]
    assert len(before) > 50 and len(after) > 50  # gaze flows again after the reconnect
    assert after[0].t_ns > before[-1].t_ns
    assert source.stats["reconnects"] == 1
    assert companion.rtsp_sessions >= 4  # gaze + eye events, twice


def test_a_link_that_does_not_come_back_ends_the_stream_by_itself(companion):
    source = open_source(companion, reconnect_timeout_s=1.0)
    threading.Timer(0.8, companion.drop).start()
    t = time.monotonic()
    statuses = [e for e in source.stream() if isinstance(e, SourceStatus)]
    assert time.monotonic() - t < 6
    assert [e.status for e in statuses] == ["connected", "paused", "ended"]
    assert "did not come back within 1 s" in statuses[-1].message
    source.close()


def test_glasses_taken_off_keep_samples_but_not_worn(companion):
    companion.worn = False
    samples = [e for _, e in run_for(open_source(companion), 0.8) if isinstance(e, GazeSample)]
    assert samples and not any(s.worn or s.valid for s in samples)


def test_device_recording_and_session_events_line_up_with_the_phone(companion):
    source = open_source(companion, record=True)
    assert companion.recording == "rec-0001" and source.recording_id == "rec-0001"
    from mindeye_kit.types import Answer, Answered, Intention

    host_t = time.time_ns()
    source.on_session_event(Answered(host_t, Intention("drink"), Answer.AGREE))
    deadline = time.monotonic() + 3
    while not companion.events and time.monotonic() < deadline:
        time.sleep(0.05)
    source.close()
    assert companion.recording is None  # stopped and saved on close
    (event,) = companion.events
    assert event["name"] == "mindeye.intention_confirmed"
    # Sent in the phone's clock, so it lines up with the phone's recording.
    assert abs(event["timestamp"] - (host_t - 250_000_000)) < 5_000_000


def test_an_unreachable_address_is_a_clear_error():
    with pytest.raises(PupilLabsError, match=r"could not reach the Companion app at "
                       r"http://127\.0\.0\.1:9/api/status .*same network"):
        PupilLabsSource(address="127.0.0.1", port=9, connect_timeout_s=1.0)


def test_discovery_that_finds_nothing_names_the_network_and_what_to_check():
    t = time.monotonic()
    try:
        found = PupilLabsSource(discovery_timeout_s=0.5)
    except PupilLabsError as exc:
        message = str(exc)
    else:  # a lab's real phone, or another test run's fake one, answers on this network
        where = f"{found.device_name} at {found.address}:{found.port}"
        found.close()
        pytest.skip(f"a Companion app answers mDNS here ({where}); this test needs none")
    assert time.monotonic() - t < 5
    assert "no Pupil Labs Companion app found by mDNS within 0.5 s on" in message
    assert "network" in message and "multicast" in message and "address" in message
    assert "\n" not in message


def test_created_through_the_plugin_host_with_validated_options(mindeye_host, companion):
    with pytest.raises(ConfigError, match="unknown key 'adress'"):
        mindeye_host.create("gaze_source", "pupil-labs", {"adress": "127.0.0.1"})
    source = mindeye_host.create("gaze_source", "pupil-labs",
                                 {"address": "127.0.0.1", "port": companion.http_port})
    try:
        assert source.scene_size == (1600, 1200)
    finally:
        source.close()


def test_scene_video_is_decoded_and_merged_with_gaze_in_time_order():
    pytest.importorskip("av")
    from pupil_companion_server import VIDEO_SIZE, CompanionServer, frame_brightness

    from mindeye_kit.types import SceneFrame

    companion = CompanionServer(scene_video=True, eye_events=False)
    try:
        events = [e for _, e in run_for(open_source(companion), 1.5)]
    finally:
        companion.close()
    frames = [e for e in events if isinstance(e, SceneFrame)]
    assert len(frames) > 20  # 30 fps for 1.5 s, less the decoder's start
    assert (frames[0].width, frames[0].height) == VIDEO_SIZE
    # The H.264 frames come out with the brightness they were encoded with, in order.
    means = [round(float(f.image.mean())) for f in frames[:5]]
    assert all(abs(m - frame_brightness(i)) <= 2 for i, m in enumerate(means))
    # Frames sit among the gaze samples of their instant, not in a block after them.
    body = [e for e in events if not isinstance(e, SourceStatus)]
    assert [event_time(e) for e in body] == sorted(event_time(e) for e in body)
    first = body.index(frames[0])
    assert any(isinstance(e, GazeSample) for e in body[first + 1:first + 20])


def test_doctor_checks_the_app_answers_at_the_configured_address(companion):
    assert PupilLabsSource.doctor(address="127.0.0.1", port=companion.http_port) == []
    assert PupilLabsSource.doctor() == []  # discovery is not run by the doctor
    (problem,) = PupilLabsSource.doctor(address="127.0.0.1", port=9)
    assert "does not answer at http://127.0.0.1:9/api/status" in problem


def _unique_name() -> str:
    import uuid

    return f"Phone {uuid.uuid4().hex[:8]}"


def test_discovery_finds_the_app_announced_by_mdns_and_connects(companion, mdns_on_loopback):
    name = _unique_name()
    companion.announce(name)
    source = PupilLabsSource(device_name=name, discovery_timeout_s=5.0, **FAST)
    assert (source.address, source.port) == ("127.0.0.1", companion.http_port)
    events = [e for _, e in run_for(source, 0.8)]
    assert name in events[0].message
    assert sum(isinstance(e, GazeSample) for e in events) > 50


def test_discovery_names_the_phones_it_saw_when_the_wanted_one_is_absent(companion,
                                                                         mdns_on_loopback):
    name = _unique_name()
    companion.announce(name)
    with pytest.raises(PupilLabsError, match=rf"no Companion app named 'Lab phone 7'.*'{name}'"):
        PupilLabsSource(device_name="Lab phone 7", discovery_timeout_s=1.5)


def test_a_discovered_phone_that_comes_back_at_a_new_address_is_found_again(companion,
                                                                             mdns_on_loopback):
    name = _unique_name()
    companion.announce(name)
    source = PupilLabsSource(device_name=name, discovery_timeout_s=5.0, reconnect_timeout_s=15,
                             **FAST)
    old_port = source.port
    events = [e for _, e in run_for(source, 5.0, at=[
        (0.8, companion.drop), (1.3, lambda: companion.restore(new_ports=True))])]
    statuses = [e.status for e in events if isinstance(e, SourceStatus)]
    assert statuses == ["connected", "paused", "resumed", "ended"]
    assert source.port == companion.http_port != old_port
    resumed = next(i for i, e in enumerate(events) if getattr(e, "status", "") == "resumed")
    assert sum(isinstance(e, GazeSample) for e in events[resumed:]) > 50


def test_a_stalled_consumer_keeps_every_gaze_sample_but_caps_queued_frames():
    pytest.importorskip("av")
    from pupil_companion_server import CompanionServer

    from mindeye_kit.types import SceneFrame

    companion = CompanionServer(scene_video=True, eye_events=False)
    try:
        source = open_source(companion, max_queued_frames=5)
        stream = source.stream()
        first = next(stream)  # connected
        time.sleep(1.5)  # the consumer is busy; ~45 frames arrive meanwhile
        threading.Timer(0.3, source.close).start()
        events = [first] + list(stream)
    finally:
        companion.close()
    frames = [e for e in events if isinstance(e, SceneFrame)]
    samples = [e for e in events if isinstance(e, GazeSample)]
    assert source.stats["frames_dropped_slow_consumer"] > 20
    assert len(frames) < 20
    xs = [s.x for s in samples]
    assert len(xs) > 150 and xs == [100.0 + i for i in range(len(xs))]


def test_glasses_unplugged_from_the_phone_pause_until_plugged_back(companion):
    def unplug():
        companion.glasses_connected = False

    def plug():
        companion.glasses_connected = True

    source = open_source(companion, reconnect_timeout_s=10)
    events = [e for _, e in run_for(source, 3.0, at=[(0.8, unplug), (1.6, plug)])]
    statuses = [e for e in events if isinstance(e, SourceStatus)]
    assert [e.status for e in statuses] == ["connected", "paused", "resumed", "ended"]
    assert "the glasses were disconnected from the phone" in statuses[1].message


# The hung coroutines are destroyed with their loop, as a real hang would leave them.
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_shutdown_that_hangs_still_ends_the_stream_with_a_status(companion):
    import asyncio

    source = open_source(companion)

    async def hang():  # a phone that never answers while we close
        await asyncio.sleep(60)

    source._shutdown = hang
    events = run_for(source, 0.5)
    statuses = [e for _, e in events if isinstance(e, SourceStatus)]
    assert statuses[0].status == "connected"
    assert statuses[-1].status == "ended" and "did not shut down in time" in statuses[-1].message
    assert [s.status for s in statuses].count("ended") == 1
