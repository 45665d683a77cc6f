"""A tiny headless viser client (viser 1.1.x wire protocol) to drive the panel in tests.

- URL ``ws://HOST:PORT/``, subprotocol ``viser-v<viser.__version__>`` (else the server closes
  with 1002 "Version mismatch").
- client → server: one plain msgpack map per binary frame, ``{"type": <MessageClass>, ...fields}``.
- server → client: ``[u64 LE inner length][u64 LE compressed length][zstd(msgpack)][pad to 8][buffers]``
  with ``{"messages": [...], "binaryBufferLengths": [...]}``; arrays are ``{"__binary_index": i, "dtype": ...}``.
- GUI elements arrive as ``Gui<Kind>Message`` (uuid, value, container_uuid, props), changes as
  ``GuiUpdateMessage``; ``ReplayDoneMessage`` ends the initial replay.
- The server dispatches GUI callbacks only after the client's first ``ViewerCameraMessage``.
- A button press is ``{"type": "GuiUpdateMessage", "uuid": U, "updates": {"value": True}}``.
- Scene nodes arrive as ``<Kind>Message`` with a ``name`` and ``props``; ``SetPositionMessage``,
  ``SetSceneNodeVisibilityMessage`` and ``RemoveSceneNodeMessage`` change them (mirrored in ``scene``).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import msgspec.msgpack
import numpy as np
import zstandard
from websockets.sync.client import connect

_dctx = zstandard.ZstdDecompressor()


def decode_frame(raw: bytes) -> list[dict[str, Any]]:
    """The messages of one server → client frame."""
    n_inner = int.from_bytes(raw[0:8], "little")
    n_comp = int.from_bytes(raw[8:16], "little")
    payload = msgspec.msgpack.decode(_dctx.decompress(raw[16:16 + n_comp], max_output_size=n_inner))
    buffers, offset = [], 16 + n_comp
    for length in payload.get("binaryBufferLengths", ()):
        offset += (8 - offset % 8) % 8
        buffers.append(memoryview(raw)[offset:offset + length])
        offset += length

    def resolve(obj: Any) -> Any:
        if isinstance(obj, dict):
            if "__binary_index" in obj and "dtype" in obj:
                return np.frombuffer(buffers[obj["__binary_index"]], dtype=np.dtype(obj["dtype"]))
            return {k: resolve(v) for k, v in obj.items()}
        if isinstance(obj, list):
            return [resolve(v) for v in obj]
        return obj

    return [resolve(m) for m in payload["messages"]] if buffers else payload["messages"]


class ViserWsClient:
    """Keeps a mirror of the panel's GUI (uuid → type, value, props, container) from a reader thread."""

    def __init__(self, url: str, timeout: float = 15.0) -> None:
        import viser

        self.ws = connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None, open_timeout=timeout)
        self.gui: dict[str, dict[str, Any]] = {}
        self.scene: dict[str, dict[str, Any]] = {}  # node name -> type, visible, position
        self.replay_done = threading.Event()
        self.closed = False
        self._cv = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        if not self.replay_done.wait(timeout):
            raise TimeoutError("no ReplayDoneMessage from the panel")
        self.send({"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [3.0, 0.0, 1.0], "fov": 1.0,
                   "near": 0.01, "far": 100.0, "image_height": 480, "image_width": 640, "look_at": [0.0, 0.0, 0.7],
                   "up_direction": [0.0, 0.0, 1.0]})

    def send(self, message: dict[str, Any]) -> None:
        self.ws.send(msgspec.msgpack.encode(message))

    def _read(self) -> None:
        try:
            for raw in self.ws:
                if isinstance(raw, bytes):
                    for m in decode_frame(raw):
                        self._handle(m)
        except Exception:
            pass
        finally:
            with self._cv:
                self.closed = True
                self._cv.notify_all()

    def _handle(self, m: dict[str, Any]) -> None:
        kind = m.get("type", "")
        with self._cv:
            if kind == "ReplayDoneMessage":
                self.replay_done.set()
            elif kind.startswith("Gui") and "props" in m and "uuid" in m:
                self.gui[m["uuid"]] = {"type": kind[3:-7], "value": m.get("value"), "props": dict(m["props"]),
                                       "container": m.get("container_uuid")}
            elif kind == "GuiUpdateMessage" and m["uuid"] in self.gui:
                entry = self.gui[m["uuid"]]
                for k, v in m["updates"].items():
                    if k == "value":
                        entry["value"] = v
                    else:
                        entry["props"][k] = v
            elif kind == "GuiRemoveMessage":
                self.gui.pop(m["uuid"], None)
            else:
                self._scene(kind, m)
            self._cv.notify_all()

    def _scene(self, kind: str, m: dict[str, Any]) -> None:
        name = m.get("name")
        if not isinstance(name, str):
            return
        if "props" in m and kind.endswith("Message"):
            self.scene[name] = {"type": kind[:-7], "visible": True, "position": None}
        elif name in self.scene and kind == "SetPositionMessage":
            self.scene[name]["position"] = np.asarray(m["position"], dtype=float)
        elif name in self.scene and kind == "SetSceneNodeVisibilityMessage":
            self.scene[name]["visible"] = bool(m["visible"])
        elif kind == "RemoveSceneNodeMessage":
            self.scene.pop(name, None)

    def _match(self, label: str, kind: str | None, within: str | None) -> str | None:
        for uuid, e in self.gui.items():
            if e["props"].get("label") != label or (kind is not None and e["type"] != kind):
                continue
            if within is None or self._inside(e, within):
                return uuid
        return None

    def _inside(self, entry: dict[str, Any], folder: str) -> bool:
        container = entry["container"]
        while container in self.gui:
            parent = self.gui[container]
            if parent["props"].get("label") == folder:
                return True
            container = parent["container"]
        return False

    def find(self, label: str, kind: str | None = None, within: str | None = None, timeout: float = 10.0) -> str:
        """The uuid of the first element labelled ``label`` (of ``kind``, inside folder ``within``)."""
        with self._cv:
            self._cv.wait_for(lambda: self._match(label, kind, within) is not None or self.closed, timeout)
            uuid = self._match(label, kind, within)
        if uuid is None:
            have = sorted({(e["type"], e["props"].get("label")) for e in self.gui.values()}, key=str)
            raise KeyError(f"no GUI element {label!r} ({kind}, in {within}); have {have}")
        return uuid

    def entry(self, label: str, kind: str | None = None, within: str | None = None) -> dict[str, Any]:
        return self.gui[self.find(label, kind, within)]

    def click(self, label: str, within: str | None = None) -> None:
        self.send({"type": "GuiUpdateMessage", "uuid": self.find(label, "Button", within), "updates": {"value": True}})

    def set_value(self, label: str, value: Any, kind: str | None = None, within: str | None = None) -> None:
        uuid = self.find(label, kind, within)
        self.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": list(value) if isinstance(value, tuple) else value}})
        with self._cv:
            self.gui[uuid]["value"] = value

    def wait_for(self, predicate: Callable[[ViserWsClient], bool], timeout: float = 10.0) -> bool:
        with self._cv:
            return self._cv.wait_for(lambda: predicate(self), timeout)

    def value(self, label: str, kind: str | None = None, within: str | None = None) -> Any:
        uuid = self._match(label, kind, within)
        return None if uuid is None else self.gui[uuid]["value"]

    def close(self) -> None:
        self.ws.close()
        self._reader.join(2.0)

    def __enter__(self) -> ViserWsClient:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
