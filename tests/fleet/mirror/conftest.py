import asyncio
import json
import urllib.error
import urllib.request

import numpy as np
import pytest

from agritwin.fleet.mirror.field_layout import FieldLayout, RowLine
from agritwin.fleet.mirror.server import MirrorServer, ServerParams
from agritwin.fleet.mirror.state import MirrorState

TOKEN = "s3cret-token"


def small_layout() -> FieldLayout:
    rows = tuple(RowLine(i, np.array([[0.0, i * 0.75], [10.0, i * 0.75]]), 10.0) for i in range(4))
    return FieldLayout("test", np.array([[-2, -2], [12, -2], [12, 5], [-2, 5]], float), rows, 0.75)


@pytest.fixture
def server():
    srv = MirrorServer(MirrorState(small_layout()), token=TOKEN,
                       params=ServerParams(port=0, status_interval_s=0.5)).start()
    yield srv
    srv.close()


def get(url: str, headers=None):
    """(status, body bytes) of a GET."""
    req = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, resp.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


def state(srv) -> dict:
    status, body = get(srv.url + "api/state", {"Authorization": f"Bearer {TOKEN}"})
    assert status == 200
    return json.loads(body)


def run(coro, timeout=30):
    return asyncio.run(asyncio.wait_for(coro, timeout))
