"""The team token and the signed requests between a robot process and the networked server.

Without DDS security every peer on the domain can publish anything, so a robot proves who it is: each
request it sends carries its robot name, a session id (random per robot process), a sequence number
that only grows, and an HMAC-SHA256 over all of it keyed by the team token. The server accepts a
robot's first valid ``register`` as that robot's session and then only requests of that session with a
new sequence number: a peer without the token cannot forge one, and a recorded one cannot be replayed.
The token comes from a file (``--token-file``) or the environment (``LIVE_BT_TEAM_TOKEN``).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
from pathlib import Path
from typing import Any

from ..errors import LiveBtError
from .validation import Rejected

TOKEN_ENV = "LIVE_BT_TEAM_TOKEN"
TOKEN_FILE_ENV = "LIVE_BT_TEAM_TOKEN_FILE"
MIN_TOKEN_CHARS = 16


def load_token(token_file: str | os.PathLike | None = None) -> bytes:
    """The team token: ``token_file``, else $LIVE_BT_TEAM_TOKEN_FILE, else $LIVE_BT_TEAM_TOKEN (at least 16 chars)."""
    path = token_file or os.environ.get(TOKEN_FILE_ENV)
    if path:
        try:
            text = Path(path).read_text(encoding="utf-8").strip()
        except OSError as exc:
            raise LiveBtError(f"{path}: cannot read the team token ({exc.strerror})") from None
        where = str(path)
    else:
        text = os.environ.get(TOKEN_ENV, "").strip()
        where = f"${TOKEN_ENV}"
        if not text:
            raise LiveBtError(f"no team token: put one in a file and pass --token-file FILE, or set {TOKEN_ENV} "
                              f"(e.g. `python -c 'import secrets; print(secrets.token_hex(32))'`); every process "
                              "of the mission uses the same token")
    if len(text) < MIN_TOKEN_CHARS:
        raise LiveBtError(f"{where}: the team token has {len(text)} characters; at least {MIN_TOKEN_CHARS} needed")
    return text.encode("utf-8")


def _digest(token: bytes, fields: dict[str, Any]) -> str:
    body = json.dumps(fields, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hmac.new(token, body.encode("utf-8"), hashlib.sha256).hexdigest()


class RequestSigner:
    """A robot process's side: ``sign(fields)`` adds robot, session, seq and auth to a request."""

    def __init__(self, token: bytes, robot: str):
        self.token, self.robot = token, robot
        self.session = secrets.token_hex(8)
        self.seq = 0

    def sign(self, fields: dict[str, Any]) -> dict[str, Any]:
        self.seq += 1
        req = {**fields, "robot": self.robot, "session": self.session, "seq_no": self.seq}
        req["auth"] = _digest(self.token, req)
        return req


class RequestVerifier:
    """The server's side: one registered session per robot; see the module docstring."""

    def __init__(self, token: bytes, team: list[str]):
        self.token = token
        self.team = set(team)
        self.sessions: dict[str, str] = {}        # robot -> its registered session
        self._last: dict[str, int] = {}            # robot -> last sequence number accepted
        self.claimants: dict[str, set[str]] = {}   # robot -> other sessions refused

    def verify(self, req: dict[str, Any]) -> str:
        """The robot a request comes from, or Rejected (bad_auth, second_claimant, replay, unregistered)."""
        auth, robot, session, seq = req.get("auth"), req.get("robot"), req.get("session"), req.get("seq_no")
        if not (isinstance(auth, str) and isinstance(session, str) and isinstance(seq, int)):
            raise Rejected("bad_auth", "request without auth, session and seq_no")
        fields = {k: v for k, v in req.items() if k != "auth"}
        try:
            expected = _digest(self.token, fields)
        except ValueError:
            raise Rejected("malformed", "request with a non-finite number") from None
        if not hmac.compare_digest(auth, expected):
            raise Rejected("bad_auth", f"request for '{str(robot)[:40]}' not signed with the team token")
        if robot not in self.team:
            raise Rejected("unknown_robot", f"'{str(robot)[:40]}' is not in the mission (team: {sorted(self.team)})")
        assert isinstance(robot, str)
        known = self.sessions.get(robot)
        if known is None:
            if req.get("op") != "register":
                raise Rejected("unregistered", f"'{robot}' sent {str(req.get('op'))[:40]!r} before registering")
            self.sessions[robot] = session
        elif known != session:
            self.claimants.setdefault(robot, set()).add(session)
            raise Rejected("second_claimant", f"a second process claims to be '{robot}' (session {session[:16]}; "
                                              f"'{robot}' is session {known})")
        if seq <= self._last.get(robot, 0):
            raise Rejected("replay", f"'{robot}' request number {seq} already seen")
        self._last[robot] = seq
        return robot
