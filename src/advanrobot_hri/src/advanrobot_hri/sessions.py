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


class LoginLimiter:
    """At most `max_failures` failed logins per client address within `window_s`; then refused until the oldest
    failure leaves the window. A success clears that address's failures."""

    def __init__(self, max_failures, window_s, clock, max_addresses=10000):
        self.max_failures = int(max_failures)
        self.window_s = float(window_s)
        self._clock = clock
        self._max_addresses = max_addresses
        self._failures = collections.OrderedDict()
        self._lock = threading.Lock()

    def retry_after(self, address):
        """Seconds until `address` may try again (0 when it may try now)."""
        now = self._clock()
        with self._lock:
            failures = self._recent(address, now)
            if len(failures) < self.max_failures:
                return 0.0
            return max(0.0, failures[0] + self.window_s - now)

    def failed(self, address):
        now = self._clock()
        with self._lock:
            failures = self._recent(address, now)
            failures.append(now)
            self._failures[address] = failures
            self._failures.move_to_end(address)
            while len(self._failures) > self._max_addresses:
                self._failures.popitem(last=False)

    def succeeded(self, address):
        with self._lock:
            self._failures.pop(address, None)

    def _recent(self, address, now):
        failures = collections.deque(t for t in self._failures.get(address, ()) if t > now - self.window_s)
        if failures:
            self._failures[address] = failures
        else:
            self._failures.pop(address, None)
        return failures
