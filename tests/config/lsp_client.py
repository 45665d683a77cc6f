"""A minimal Language Server Protocol client over stdio (JSON-RPC with Content-Length headers),
enough to drive the real ``yaml-language-server``: initialise, open a document, collect the
diagnostics it publishes, ask for completions. Server-to-client requests (configuration,
capability registration, progress) are answered so the server proceeds."""

from __future__ import annotations

import json
import queue
import subprocess
import threading
import time
from typing import Any

SETTINGS = {"yaml": {"validate": True, "completion": True, "hover": True, "schemaStore": {"enable": False},
                     "format": {"enable": False}}}


class LspClient:
    def __init__(self, command: list[str]) -> None:
        self.proc = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self._id = 0
        self._responses: dict[int, Any] = {}
        self.notifications: queue.Queue[dict[str, Any]] = queue.Queue()
        self._cond = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _send(self, message: dict[str, Any]) -> None:
        body = json.dumps({"jsonrpc": "2.0", **message}).encode()
        assert self.proc.stdin is not None
        self.proc.stdin.write(f"Content-Length: {len(body)}\r\n\r\n".encode() + body)
        self.proc.stdin.flush()

    def _read(self) -> None:
        out = self.proc.stdout
        assert out is not None
        while True:
            length = 0
            while True:
                line = out.readline()
                if not line:
                    return
                if line in (b"\r\n", b"\n"):
                    break
                if line.lower().startswith(b"content-length:"):
                    length = int(line.split(b":")[1])
            msg = json.loads(out.read(length))
            if "method" in msg and "id" in msg:  # a request from the server
                self._send({"id": msg["id"], "result": self._answer(msg)})
            elif "method" in msg:
                self.notifications.put(msg)
            else:
                with self._cond:
                    self._responses[msg["id"]] = msg
                    self._cond.notify_all()

    @staticmethod
    def _answer(msg: dict[str, Any]) -> Any:
        if msg["method"] == "workspace/configuration":
            return [SETTINGS.get(item.get("section", ""), SETTINGS) if item.get("section") else SETTINGS
                    for item in msg["params"]["items"]]
        return None

    def request(self, method: str, params: Any, timeout: float = 30.0) -> Any:
        self._id += 1
        rid = self._id
        self._send({"id": rid, "method": method, "params": params})
        deadline = time.monotonic() + timeout
        with self._cond:
            while rid not in self._responses:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no answer to {method} in {timeout} s")
                self._cond.wait(left)
            msg = self._responses.pop(rid)
        if "error" in msg:
            raise RuntimeError(f"{method}: {msg['error']}")
        return msg.get("result")

    def notify(self, method: str, params: Any) -> None:
        self._send({"method": method, "params": params})

    def initialize(self, root_uri: str) -> None:
        self.request("initialize", {"processId": None, "rootUri": root_uri,
                                    "workspaceFolders": [{"uri": root_uri, "name": "root"}],
                                    "capabilities": {"workspace": {"configuration": True},
                                                     "textDocument": {"publishDiagnostics": {},
                                                                      "completion": {"completionItem": {"snippetSupport": False}}}}})
        self.notify("initialized", {})
        self.notify("workspace/didChangeConfiguration", {"settings": SETTINGS})

    def open(self, uri: str, text: str) -> None:
        self.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "yaml", "version": 1, "text": text}})

    def diagnostics(self, uri: str, timeout: float = 30.0, *, non_empty: bool = True) -> list[dict[str, Any]]:
        """The next diagnostics published for ``uri`` (the first non-empty set when asked)."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no diagnostics for {uri} in {timeout} s")
            try:
                msg = self.notifications.get(timeout=left)
            except queue.Empty:
                continue
            if msg["method"] == "textDocument/publishDiagnostics" and msg["params"]["uri"] == uri:
                if msg["params"]["diagnostics"] or not non_empty:
                    return msg["params"]["diagnostics"]

    def completion(self, uri: str, line: int, character: int) -> list[str]:
        result = self.request("textDocument/completion", {"textDocument": {"uri": uri}, "position": {"line": line, "character": character}})
        items = result.get("items", []) if isinstance(result, dict) else (result or [])
        return [i["label"] for i in items]

    def close(self) -> None:
        try:
            self.request("shutdown", None, timeout=5.0)
            self.notify("exit", None)
        except (TimeoutError, RuntimeError, BrokenPipeError):
            pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
