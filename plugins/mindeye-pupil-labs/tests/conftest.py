import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from pupil_companion_server import CompanionServer  # noqa: E402


@pytest.fixture
def companion():
    server = CompanionServer()
    yield server
    server.close()


@pytest.fixture(scope="session")
def mdns_on_loopback():
    """Skip where multicast DNS does not work on 127.0.0.1 (some CI sandboxes). Checked with
    zeroconf alone, not with the code under test: announce a service, then query it."""
    import asyncio
    import socket
    import uuid

    from zeroconf import ServiceInfo
    from zeroconf.asyncio import AsyncServiceInfo, AsyncZeroconf

    async def check() -> bool:
        # unique per run: two test runs on one machine at once must not collide on the name
        name = f"mindeye mdns check {uuid.uuid4().hex[:8]}._http._tcp.local."
        announcer = AsyncZeroconf(interfaces=["127.0.0.1"])
        asker = AsyncZeroconf(interfaces=["127.0.0.1"])
        info = ServiceInfo("_http._tcp.local.", name, port=9,
                           addresses=[socket.inet_aton("127.0.0.1")], server="check.local.")
        try:
            await announcer.async_register_service(info)
            query = AsyncServiceInfo("_http._tcp.local.", name)
            return bool(await query.async_request(asker.zeroconf, 1500))
        finally:
            await announcer.async_unregister_service(info)
            await announcer.async_close()
            await asker.async_close()

    try:
        ok = asyncio.run(check())
    except OSError:
        ok = False
    if not ok:
        pytest.skip("multicast DNS does not work on 127.0.0.1 here")
