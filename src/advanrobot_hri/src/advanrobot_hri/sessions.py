"""Login sessions and the login rate limit. The clock is passed in (a function returning seconds), so tests can
move time; the server passes time.time (sessions expire in wall time: they concern people, not the robot)."""
import collections
import dataclasses
import secrets
import threading


@dataclasses.dataclass(frozen=True)
class Session:
    token: str
    username: str
    role: str
    expires_at: float   # unix time [s]

    @property
    def is_admin(self):
        return self.role == "admin"

    def public(self):
        return {"username": self.username, "role": self.role, "expires_at": self.expires_at}


class SessionStore:
    """Opaque random tokens (secrets.token_urlsafe) mapped to sessions that expire after ttl_s."""

    def __init__(self, ttl_s, clock, max_sessions=1000):
        self.ttl_s = float(ttl_s)
        self._clock = clock
        self._max_sessions = max_sessions
        self._sessions = {}
        self._lock = threading.Lock()

    def create(self, user):
        now = self._clock()
        session = Session(secrets.token_urlsafe(32), user.username, user.role, now + self.ttl_s)
        with self._lock:
            self._purge(now)
            if len(self._sessions) >= self._max_sessions:   # bounded: the oldest session goes first
                oldest = min(self._sessions.values(), key=lambda s: s.expires_at)
                del self._sessions[oldest.token]
            self._sessions[session.token] = session
        return session

    def lookup(self, token):
        """The live session for `token`, or None (unknown, revoked or expired)."""
        if not isinstance(token, str) or not token:
            return None
        now = self._clock()
        with self._lock:
            session = self._sessions.get(token)
            if session is None:
                return None
            if session.expires_at <= now:
                del self._sessions[token]
                return None
            return session

    def valid(self, session):
        return session is not None and self.lookup(session.token) is not None

    def revoke(self, token):
        with self._lock:
            self._sessions.pop(token, None)

    def __len__(self):
        with self._lock:
            self._purge(self._clock())
            return len(self._sessions)

    def _purge(self, now):
        for token in [t for t, s in self._sessions.items() if s.expires_at <= now]:
            del self._sessions[token]


class _Backoff:
    """Failures of one key: after `max_failures`, each less than `window_s` after the previous one (or after the
    end of the wait), the key waits window_s, then twice that after each further failure, up to `max_backoff_s`.
    Forgotten once it has been quiet for window_s past its last failure and its wait."""

    __slots__ = ("failures", "last", "until")

    def __init__(self):
        self.failures = 0
        self.last = 0.0
        self.until = 0.0


class LoginLimiter:
    """Failed logins throttled per (account, peer address) and per peer address, never per account alone: a
    wrong-password storm from one peer blocks that peer (and that account from that peer), while the right
    password from another peer still logs in. `peer` is the socket's address (or, behind a configured trusted
    proxy, the address the proxy reports); the account name is folded to lower case."""

    def __init__(self, max_failures, window_s, clock, peer_max_failures=None, max_backoff_s=3600.0,
                 max_keys=10000):
        self.max_failures = int(max_failures)
        self.peer_max_failures = int(peer_max_failures if peer_max_failures is not None else 4 * max_failures)
        self.window_s = float(window_s)
        self.max_backoff_s = max(float(max_backoff_s), self.window_s)
        self._clock = clock
        self._max_keys = max_keys
        self._keys = collections.OrderedDict()
        self._lock = threading.Lock()

    @staticmethod
    def _pair(account, peer):
        return ("account", str(account).lower(), peer)

    def retry_after(self, account, peer):
        """Seconds until `account` may be tried again from `peer` (0 when it may be tried now)."""
        now = self._clock()
        with self._lock:
            live = [self._live(key, now) for key in (self._pair(account, peer), ("peer", peer))]
        return max([0.0] + [b.until - now for b in live if b is not None])

    def failed(self, account, peer):
        now = self._clock()
        with self._lock:
            for key, limit in ((self._pair(account, peer), self.max_failures), (("peer", peer),
                                                                                  self.peer_max_failures)):
                backoff = self._live(key, now) or _Backoff()   # forgotten after a quiet window
                backoff.failures += 1
                backoff.last = now
                if backoff.failures >= limit:
                    backoff.until = now + min(self.max_backoff_s, self.window_s * 2 ** min(backoff.failures - limit,
                                                                                         32))
                self._keys[key] = backoff
                self._keys.move_to_end(key)
            while len(self._keys) > self._max_keys:
                self._keys.popitem(last=False)

    def succeeded(self, account, peer):
        """The peer knew a password: its own failures and that account's from it are cleared."""
        with self._lock:
            self._keys.pop(self._pair(account, peer), None)
            self._keys.pop(("peer", peer), None)

    def _live(self, key, now):
        backoff = self._keys.get(key)
        if backoff is not None and now > max(backoff.last, backoff.until) + self.window_s:
            del self._keys[key]
            return None
        return backoff
