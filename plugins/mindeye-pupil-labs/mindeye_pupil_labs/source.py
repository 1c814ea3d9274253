"""The "pupil-labs" gaze source: Pupil Invisible or Neon, live, through pupil-labs-realtime-api.

Why not the library's `simple.Device`: it keeps only the most recent item of each stream
(a one-slot deque), so a consumer that is busy for 10 ms loses gaze samples, and it has no
notion of a link that drops and comes back. This source runs the library's async API on its
own event-loop thread instead and keeps every sample:

- the phone is found by mDNS discovery (with a timeout) or at a configured address/port;
- gaze (with the worn flag), scene video and eye events (blinks, fixations; Neon with
  Companion >= 2.9) are read with the library's RTSP streamers and merged in time order;
- timestamps are moved onto the host clock with the Time Echo protocol (the library's
  TimeOffsetEstimator), measured at connect and again after every reconnect;
- a heartbeat on the REST status endpoint and a gaze watchdog notice a dropped link; the
  source then emits SourceStatus "paused", retries with exponential backoff, and emits
  "resumed" (or "ended" once `reconnect_timeout_s` has passed);
- optionally it starts a recording on the phone and stops (saves) it on close, and sends
  session events to the phone as device events, so the Pupil Cloud recording lines up
  with the session log.
"""

from __future__ import annotations

import asyncio
import logging
import queue
import threading
import time
from typing import Any, Iterator, Optional

from pydantic import BaseModel, ConfigDict, Field

from mindeye_kit.errors import MindeyeError
from mindeye_kit.types import GazeEvent, SceneFrame, SourceStatus

from .mapping import (
    DEVICE_NAME_BY_HARDWARE,
    SCENE_SIZE_BY_HARDWARE,
    ClockOffset,
    TimeOrderBuffer,
    eye_event_to_event,
    frame_to_scene,
    gaze_to_sample,
)

log = logging.getLogger(__name__)

_END = object()  # sentinel on the event queue
_RTSP_LOG_LEVEL = logging.WARNING  # aiortsp logs every RTSP step at INFO otherwise


class PupilLabsError(MindeyeError):
    """The Companion app could not be found, reached or commanded."""


# Device events sent to the phone for session events (see on_session_event).
SESSION_EVENT_NAMES = {
    "agree": "mindeye.intention_confirmed",
    "reject": "mindeye.intention_rejected",
    "timeout": "mindeye.intention_timeout",
}


class PupilLabsSource:
    """Live gaze and scene video from Pupil Invisible / Neon (Pupil Labs Realtime API)."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid")
        address: Optional[str] = Field(
            None, description="the phone's IP or host name; unset = find it by mDNS discovery")
        port: int = Field(8080, ge=1, le=65535, description="the Companion app's API port")
        device_name: Optional[str] = Field(
            None, description="with discovery: the phone's name in the app, when several are on "
                              "the network (default: the first found)")
        discovery_timeout_s: float = Field(10.0, gt=0, le=120)
        connect_timeout_s: float = Field(5.0, gt=0, le=60)
        scene_video: bool = Field(True, description="stream and decode the scene camera")
        eye_events: bool = Field(True, description="stream blinks/fixations where the app sends them")
        clock_offset: bool = Field(True, description="measure the phone->host clock offset (Time Echo)")
        clock_measurements: int = Field(20, ge=2, le=1000)
        reconnect_timeout_s: float = Field(60.0, ge=0, description="give up (ended) after this long")
        backoff_initial_s: float = Field(0.5, gt=0)
        backoff_max_s: float = Field(8.0, gt=0)
        heartbeat_s: float = Field(1.0, gt=0, description="how often the status endpoint is polled")
        stall_timeout_s: float = Field(3.0, gt=0, description="no gaze for this long = link lost")
        reorder_window_ms: float = Field(150.0, ge=0, le=2000)
        max_queued_frames: int = Field(
            30, ge=1, description="scene frames waiting for a slow consumer; newer ones are "
                                  "dropped (and counted) beyond this, gaze never is")
        record: bool = Field(False, description="start a recording on the phone; stop and save on close")
        send_session_events: bool = Field(True, description="session events -> device events")

    def __init__(self, **options: Any):
        self.options = self.Options(**options)
        self.stats: dict[str, Any] = {"reconnects": 0, "events_sent": 0, "events_failed": 0,
                                      "frames_dropped_slow_consumer": 0}
        self._frames_queued = 0
        self._frames_lock = threading.Lock()
        self.recording_id: str | None = None
        self.clock = ClockOffset()
        self._closed = threading.Event()
        self._ended = False  # an "ended" status is on the queue
        self._queue: "queue.Queue[Any]" = queue.Queue()
        self._task: asyncio.Task | None = None
        self._buffer = TimeOrderBuffer(int(self.options.reorder_window_ms * 1e6))
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._run_loop,
                                        name="pupil-labs realtime", daemon=True)
        self._thread.start()
        try:
            self._run(self._connect(), timeout=self.options.discovery_timeout_s
                      + 3 * self.options.connect_timeout_s + 10)
        except BaseException:
            self._stop_loop()
            raise

    # --- the GazeSource protocol ---------------------------------------------------------

    def stream(self) -> Iterator[GazeEvent]:
        if self._closed.is_set():
            raise PupilLabsError("this pupil-labs source was closed; create a new one")
        asyncio.run_coroutine_threadsafe(self._supervise(), self._loop)
        try:
            while True:
                item = self._queue.get()
                if item is _END:
                    return
                if isinstance(item, SceneFrame):
                    with self._frames_lock:
                        self._frames_queued -= 1
                yield item
        finally:
            self.close()

    def close(self) -> None:
        """Stop streaming (from any thread), save the phone's recording if we started one."""
        if self._closed.is_set():
            return
        self._closed.set()
        if self._loop.is_running():
            try:
                self._run(self._shutdown(), timeout=self.options.connect_timeout_s + 5)
            except Exception as exc:  # noqa: BLE001 - closing must not raise
                log.warning("pupil-labs source did not shut down cleanly: %s", _why(exc))
        if not self._ended:
            # The stream task never got to say so (its shutdown hung): the stream still ends
            # with a status, so the session records why and saves.
            self._emit_status("ended", f"closed the link to {self.device_name}; the link did "
                              "not shut down in time; " + self._buffer.dropped_text())
        self._queue.put(_END)
        self._stop_loop()

    async def _shutdown(self) -> None:
        task = self._task
        if task is not None and not task.done():
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)
        if self.recording_id is not None:
            try:
                await self._stop_recording()
            except Exception as exc:  # noqa: BLE001
                log.warning("could not stop and save the recording on the phone: %s", _why(exc))
        # The library's RTSP readers tear down in tasks of their own: let them finish, or
        # they are destroyed pending when the loop stops.
        await _finish_other_tasks(timeout=2.0)

    # --- device events ---------------------------------------------------------------

    def send_event(self, name: str, t_ns: int | None = None) -> None:
        """Send a device event (host-clock time, default now) without blocking the caller."""
        if self._closed.is_set() or not self._loop.is_running():
            return
        t_phone = self.clock.to_phone(time.time_ns() if t_ns is None else t_ns)
        future = asyncio.run_coroutine_threadsafe(self._send_event(name, t_phone), self._loop)
        future.add_done_callback(self._count_event)

    def on_session_event(self, event: Any) -> None:
        """Mirror a session event on the phone's recording (called by the session, if it
        offers its events to the source): answers, plans, steps and the outcome."""
        if not self.options.send_session_events:
            return
        name = session_event_name(event)
        if name:
            self.send_event(name, int(getattr(event, "t_ns", 0)) or None)

    def _count_event(self, future) -> None:
        ok = not future.cancelled() and future.exception() is None
        self.stats["events_sent" if ok else "events_failed"] += 1
        if not ok and not future.cancelled():
            log.warning("device event not delivered: %s", future.exception())

    # --- connecting (event-loop thread) ---------------------------------------------

    async def _connect(self) -> None:
        o = self.options
        if o.address:
            self.address, self.port, self.device_name = o.address, o.port, f"{o.address}:{o.port}"
        else:
            found = await _discover(o.discovery_timeout_s, o.device_name)
            self.address, self.port = found.addresses[0], found.port
            self.device_name = _phone_name(found.name)
        try:
            status = await self._get_status(o.connect_timeout_s)
        except Exception as exc:  # noqa: BLE001
            raise PupilLabsError(
                f"could not reach the Companion app at http://{self.address}:{self.port}"
                f"/api/status ({_why(exc)}); check that the phone is on the same network as "
                "this computer, the Companion app is open with the glasses connected, and "
                "address/port match what the app shows under 'Stream'") from None
        self._adopt(status)
        self.clock = await self._measure_clock(status)
        if o.record:
            self.recording_id = await self._start_recording()

    def _adopt(self, status: Any) -> None:
        self.status = status
        version = str(status.hardware.version)
        self.hardware = DEVICE_NAME_BY_HARDWARE.get(version, f"glasses version {version}")
        self.scene_size: tuple[int, int] = SCENE_SIZE_BY_HARDWARE.get(version, (1600, 1200))
        self.device_name = status.phone.device_name or self.device_name

    async def _get_status(self, timeout: float):
        from pupil_labs.realtime_api import Device

        async with Device(self.address, self.port) as device:
            return await asyncio.wait_for(device.get_status(), timeout)

    async def _measure_clock(self, status: Any) -> ClockOffset:
        port = status.phone.time_echo_port
        if not self.options.clock_offset or port is None:
            return ClockOffset()
        from pupil_labs.realtime_api.time_echo import TimeOffsetEstimator

        estimator = TimeOffsetEstimator(status.phone.ip or self.address, port)
        try:
            estimates = await asyncio.wait_for(
                estimator.estimate(self.options.clock_measurements),
                self.options.connect_timeout_s)
        except Exception as exc:  # noqa: BLE001 - an unmeasured offset is not fatal
            log.warning("Time Echo failed (%s); using the phone's clock", _why(exc))
            return ClockOffset()
        return ClockOffset.from_estimates(estimates)

    async def _start_recording(self) -> str:
        from pupil_labs.realtime_api import Device

        try:
            async with Device(self.address, self.port) as device:
                return await asyncio.wait_for(device.recording_start(),
                                              self.options.connect_timeout_s)
        except Exception as exc:  # noqa: BLE001
            raise PupilLabsError(
                f"the Companion app at {self.address}:{self.port} refused to start a "
                f"recording ({_why(exc)}); check the wearer, workspace, battery and storage "
                "in the app, or set record = false") from None

    async def _stop_recording(self) -> None:
        from pupil_labs.realtime_api import Device

        async with Device(self.address, self.port) as device:
            await asyncio.wait_for(device.recording_stop_and_save(),
                                   self.options.connect_timeout_s)
        self.recording_id = None

    async def _send_event(self, name: str, t_phone_ns: int) -> None:
        from pupil_labs.realtime_api import Device

        async with Device(self.address, self.port) as device:
            await asyncio.wait_for(device.send_event(name, t_phone_ns),
                                   self.options.connect_timeout_s)

    # --- streaming and reconnecting (event-loop thread) -------------------------------

    def _describe(self) -> str:
        where = f"{self.device_name} ({self.hardware}) at {self.address}:{self.port}"
        rec = f"; recording {self.recording_id} on the phone" if self.recording_id else ""
        return f"connected to {where}; {self.clock.describe()}{rec}"

    async def _supervise(self) -> None:
        o = self.options
        self._task = asyncio.current_task()
        self._buffer = TimeOrderBuffer(int(o.reorder_window_ms * 1e6))
        self._emit_status("connected", self._describe())
        try:
            while not self._closed.is_set():
                reason = await self._run_link()
                self._drain(self._buffer.flush())
                if self._closed.is_set():
                    break
                self._emit_status("paused", f"lost the link to {self.device_name} at "
                                  f"{self.address}:{self.port}: {reason}; reconnecting for up "
                                  f"to {o.reconnect_timeout_s:g} s")
                lost_at = time.monotonic()
                tries = await self._reconnect()
                if tries is None:
                    self._emit_status("ended", f"{self.device_name} did not come back within "
                                      f"{o.reconnect_timeout_s:g} s; check that the phone is "
                                      "on, on this network, and the app is open; "
                                      + self._buffer.dropped_text())
                    return
                self.stats["reconnects"] += 1
                self._buffer.reset_kinds()
                self._emit_status("resumed", f"link to {self.device_name} back after "
                                  f"{time.monotonic() - lost_at:.1f} s ({tries} tries); "
                                  f"{self.clock.describe()}")
            self._emit_status("ended", f"closed the link to {self.device_name}; "
                              + self._buffer.dropped_text())
        except asyncio.CancelledError:
            self._drain(self._buffer.flush())
            self._emit_status("ended", f"closed the link to {self.device_name}; "
                              + self._buffer.dropped_text())
            raise
        except Exception as exc:  # noqa: BLE001 - the stream must end, not hang
            log.exception("pupil-labs source failed")
            self._emit_status("ended", f"the pupil-labs source failed: {_why(exc)}")
        finally:
            self._queue.put(_END)

    async def _run_link(self) -> str:
        """Stream until something says the link is gone; return what it was."""
        status = self.status
        gaze = status.direct_gaze_sensor()
        if gaze is None or not gaze.connected:
            return "the glasses are not connected to the phone (no gaze sensor)"
        self._last_gaze = time.monotonic()
        jobs = {asyncio.ensure_future(self._pump_gaze(gaze.url)): "gaze stream",
                asyncio.ensure_future(self._heartbeat()): "heartbeat",
                asyncio.ensure_future(self._watchdog()): "watchdog"}
        world = status.direct_world_sensor()
        if self.options.scene_video and world is not None and world.connected:
            jobs[asyncio.ensure_future(self._pump_frames(world.url))] = "scene video stream"
        events = status.direct_eye_events_sensor()
        if self.options.eye_events and events is not None and events.connected:
            jobs[asyncio.ensure_future(self._pump_eye_events(events.url))] = "eye-event stream"
        try:
            done, _ = await asyncio.wait(jobs, return_when=asyncio.FIRST_COMPLETED)
        finally:
            for job in jobs:
                job.cancel()
            await asyncio.gather(*jobs, return_exceptions=True)
            await asyncio.sleep(0.05)  # the RTSP readers' own teardown tasks run now
        job = next(iter(done))
        if job.cancelled():
            return f"the {jobs[job]} was cancelled"
        if job.exception() is not None:
            return f"the {jobs[job]} failed ({_why(job.exception())})"
        return job.result()

    async def _pump_gaze(self, url: str) -> str:
        from pupil_labs.realtime_api.streaming import receive_gaze_data

        async for datum in receive_gaze_data(url, log_level=_RTSP_LOG_LEVEL):
            self._last_gaze = time.monotonic()
            self._drain(self._buffer.push(gaze_to_sample(datum, self.clock)))
        return "the gaze stream closed"

    async def _pump_frames(self, url: str) -> str:
        from pupil_labs.realtime_api.streaming import receive_video_frames

        async for frame in receive_video_frames(url, log_level=_RTSP_LOG_LEVEL):
            self._drain(self._buffer.push(frame_to_scene(frame, self.clock)))
        return "the scene video stream closed"

    async def _pump_eye_events(self, url: str) -> str:
        from pupil_labs.realtime_api.streaming import receive_eye_events_data

        async for datum in receive_eye_events_data(url, log_level=_RTSP_LOG_LEVEL):
            event = eye_event_to_event(datum, self.clock)
            if event is not None:
                self._drain(self._buffer.push(event))
        return "the eye-event stream closed"

    async def _heartbeat(self) -> str:
        o = self.options
        while True:
            await asyncio.sleep(o.heartbeat_s)
            try:
                status = await self._get_status(max(o.heartbeat_s * 2, 1.0))
            except Exception as exc:  # noqa: BLE001
                return f"the Companion app stopped answering ({_why(exc)})"
            gaze = status.direct_gaze_sensor()
            if gaze is None or not gaze.connected:
                self.status = status
                return "the glasses were disconnected from the phone"

    async def _watchdog(self) -> str:
        limit = self.options.stall_timeout_s
        while True:
            await asyncio.sleep(min(0.25, limit / 4))
            silent = time.monotonic() - self._last_gaze
            if silent > limit:
                return f"no gaze for {silent:.1f} s"

    async def _reconnect(self) -> int | None:
        """Retry with exponential backoff; the number of tries, or None past the deadline."""
        o = self.options
        deadline = time.monotonic() + o.reconnect_timeout_s
        delay, tries = o.backoff_initial_s, 0
        while not self._closed.is_set():
            tries += 1
            if not o.address and tries % 3 == 0:
                await self._rediscover()
            try:
                status = await self._get_status(o.connect_timeout_s)
                gaze = status.direct_gaze_sensor()
                if gaze is not None and gaze.connected:
                    self._adopt(status)
                    self.clock = await self._measure_clock(status)
                    return tries
            except Exception as exc:  # noqa: BLE001
                log.info("reconnect try %d to %s:%s failed: %s", tries, self.address,
                         self.port, _why(exc))
            if time.monotonic() + delay > deadline:
                return None
            await asyncio.sleep(delay)
            delay = min(delay * 2, o.backoff_max_s)
        return None

    async def _rediscover(self) -> None:
        """A phone found by discovery may come back at a new address (DHCP, another access
        point): look for the same phone name again."""
        try:
            found = await _discover(min(2.0, self.options.discovery_timeout_s),
                                    self.device_name)
        except PupilLabsError:
            return
        if (found.addresses[0], found.port) != (self.address, self.port):
            log.info("%s is now at %s:%s", self.device_name, found.addresses[0], found.port)
            self.address, self.port = found.addresses[0], found.port

    def _drain(self, events: list) -> None:
        """Hand released events to the consumer. Scene frames are megabytes each: beyond
        `max_queued_frames` waiting, a frame is dropped and counted rather than let a
        stalled consumer fill the memory. Gaze samples are small and always kept."""
        for event in events:
            if isinstance(event, SceneFrame):
                with self._frames_lock:
                    if self._frames_queued >= self.options.max_queued_frames:
                        self.stats["frames_dropped_slow_consumer"] += 1
                        continue
                    self._frames_queued += 1
            self._queue.put(event)

    def _emit_status(self, status: str, message: str) -> None:
        self._ended = self._ended or status == "ended"
        if self.stats.get("dropped") != self._buffer.dropped:
            self.stats["dropped"] = dict(self._buffer.dropped)
        self._queue.put(SourceStatus(time.time_ns(), status, message))  # type: ignore[arg-type]

    # --- plumbing ------------------------------------------------------------------------

    def _run(self, coro, *, timeout: float):
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(timeout)

    def _run_loop(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_forever()
        finally:
            self._loop.run_until_complete(self._loop.shutdown_asyncgens())
            self._loop.close()

    def _stop_loop(self) -> None:
        if self._loop.is_running():
            self._loop.call_soon_threadsafe(self._loop.stop)
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=5)

    @classmethod
    def doctor(cls, **options: Any) -> list[str]:
        """Is the library there, and (with an address set) does the app answer? A quick
        HTTP GET of the status endpoint; without an address nothing is searched (mDNS
        discovery takes seconds)."""
        import importlib.util
        import json
        import urllib.request

        if importlib.util.find_spec("pupil_labs.realtime_api") is None:
            return ["pupil-labs-realtime-api is not installed: "
                    "pip install pupil-labs-realtime-api"]
        address, port = options.get("address"), options.get("port", 8080)
        if not address:
            return []
        url = f"http://{address}:{port}/api/status"
        try:
            with urllib.request.urlopen(url, timeout=2.0) as response:
                body = json.loads(response.read().decode("utf-8"))
        except Exception as exc:  # noqa: BLE001
            return [f"the Companion app does not answer at {url} ({_why(exc)}); check that "
                    "the phone is on this network with the app open, and the address/port "
                    "in [plugins.pupil-labs]"]
        sensors = [c.get("data", {}) for c in body.get("result", [])
                   if isinstance(c, dict) and c.get("model") == "Sensor"]
        if not any(s.get("sensor") == "gaze" and s.get("connected") for s in sensors):
            return [f"the Companion app at {address}:{port} answers, but no glasses are "
                    "connected to the phone; plug them in"]
        return []


def session_event_name(event: Any) -> str | None:
    """The device-event name for a session event, or None for events not worth mirroring."""
    kind = type(event).__name__
    if kind == "Answered":
        answer = getattr(getattr(event, "answer", None), "value", getattr(event, "answer", ""))
        return SESSION_EVENT_NAMES.get(str(answer))
    if kind == "StateChanged":
        new = getattr(getattr(event, "new", None), "value", getattr(event, "new", ""))
        return f"mindeye.state.{new}"
    if kind == "Outcome":
        return "mindeye.task_done" if getattr(event, "success", False) else "mindeye.task_failed"
    if kind in ("StepStarted", "StepFinished"):
        step = getattr(event, "step", None)
        verb = "started" if kind == "StepStarted" else "finished"
        return f"mindeye.step_{verb}.{getattr(step, 'skill', 'step')}"
    return None


async def _finish_other_tasks(timeout: float) -> None:
    others = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
    for task in others:
        task.cancel()
    if others:
        await asyncio.wait(others, timeout=timeout)


def _phone_name(service_name: str) -> str:
    """'PI monitor:<phone name>:<hardware id>._http._tcp.local.' -> '<phone name>'."""
    parts = service_name.split(":")
    return parts[1] if len(parts) > 2 else service_name


async def _discover(timeout_s: float, device_name: str | None = None):
    """The first Companion app found by mDNS (with that phone name, if given), or a
    PupilLabsError saying where we looked and what to check."""
    from pupil_labs.realtime_api.discovery import discover_devices

    seen: list[str] = []
    try:
        async for device in discover_devices(timeout_seconds=timeout_s):
            if device_name is None or _phone_name(device.name) == device_name:
                return device
            seen.append(_phone_name(device.name))
    except Exception as exc:  # noqa: BLE001 - e.g. no multicast-capable interface
        raise PupilLabsError(f"mDNS discovery of Pupil Labs devices failed ({_why(exc)}) on "
                             f"{_networks()}; set [plugins.pupil-labs] address to the phone's "
                             "IP instead") from None
    if seen:
        raise PupilLabsError(
            f"no Companion app named {device_name!r} found by mDNS within {timeout_s:g} s on "
            f"{_networks()}; found only {', '.join(map(repr, seen))}: check the name under "
            "[plugins.pupil-labs] device_name (the phone's name in the app's settings)")
    raise PupilLabsError(
        f"no Pupil Labs Companion app found by mDNS within {timeout_s:g} s on {_networks()}; "
        "check that the phone is on the same Wi-Fi as this computer, the Companion app is "
        "open with the glasses connected, and the network allows multicast (many campus "
        "networks do not) - or set [plugins.pupil-labs] address = \"<phone IP>\" (the app "
        "shows it under 'Stream')")


def _networks() -> str:
    """This computer's IPv4 networks, named for the error message ("eth0 192.0.2.2/24")."""
    try:
        import ifaddr

        nets = [f"{a.nice_name} {ip.ip}/{ip.network_prefix}"
                for a in ifaddr.get_adapters() for ip in a.ips
                if isinstance(ip.ip, str) and not ip.ip.startswith("127.")]
    except Exception:  # noqa: BLE001
        nets = []
    return "network " + ", ".join(nets) if nets else "this computer's networks (none but loopback)"


def _why(exc: BaseException) -> str:
    if isinstance(exc, asyncio.TimeoutError):
        return "timed out"
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


__all__ = ["PupilLabsSource", "PupilLabsError", "session_event_name"]
