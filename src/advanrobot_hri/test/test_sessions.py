from advanrobot_hri import sessions, users


class Clock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


USER = users.User("op", "operator", "scrypt$")


def test_session_expires_after_ttl():
    clock = Clock()
    store = sessions.SessionStore(60.0, clock)
    session = store.create(USER)
    assert session.expires_at == 1060.0
    assert store.lookup(session.token) == session
    clock.t = 1059.9
    assert store.valid(session)
    clock.t = 1060.0
    assert store.lookup(session.token) is None
    assert len(store) == 0


def test_revoke_and_unknown_tokens():
    store = sessions.SessionStore(60.0, Clock())
    session = store.create(USER)
    assert store.lookup("nope") is None and store.lookup(None) is None and store.lookup("") is None
    store.revoke(session.token)
    assert store.lookup(session.token) is None


def test_store_is_bounded():
    store = sessions.SessionStore(60.0, Clock(), max_sessions=3)
    tokens = [store.create(USER).token for _ in range(5)]
    assert len(store) == 3
    assert store.lookup(tokens[-1]) is not None


def test_login_limiter_per_account_and_peer_and_window():
    clock = Clock()
    limiter = sessions.LoginLimiter(3, 60.0, clock)
    for _ in range(3):
        assert limiter.retry_after("admin", "a") == 0
        limiter.failed("admin", "a")
        clock.t += 1.0
    assert limiter.retry_after("admin", "a") == 59.0    # the last failure + the window
    assert limiter.retry_after("ADMIN", "a") == 59.0    # account names folded
    assert limiter.retry_after("admin", "b") == 0       # the storm from a does not lock admin out from b
    assert limiter.retry_after("operator", "a") == 0    # nor a's other accounts, below the peer limit (12)
    clock.t += 59.0
    assert limiter.retry_after("admin", "a") == 0
    limiter.failed("admin", "b")
    limiter.succeeded("admin", "b")
    assert limiter.retry_after("admin", "b") == 0


def test_login_backoff_doubles_then_caps_then_is_forgotten():
    clock = Clock()
    limiter = sessions.LoginLimiter(2, 10.0, clock, max_backoff_s=35.0)
    waits = []
    for _ in range(5):
        limiter.failed("admin", "a")
        waits.append(limiter.retry_after("admin", "a"))
        clock.t += max(waits[-1], 0.5)
    assert waits == [0.0, 10.0, 20.0, 35.0, 35.0]
    clock.t += 35.0 + 10.0 + 1.0   # quiet for a window after the wait: forgotten
    limiter.failed("admin", "a")
    assert limiter.retry_after("admin", "a") == 0


def test_login_limiter_per_peer_over_all_accounts():
    clock = Clock()
    limiter = sessions.LoginLimiter(3, 60.0, clock, peer_max_failures=4)
    for name in ("u1", "u2", "u3", "u4"):
        assert limiter.retry_after(name, "a") == 0
        limiter.failed(name, "a")
    assert limiter.retry_after("u5", "a") == 60.0       # a tries account after account: the peer waits
    assert limiter.retry_after("u5", "b") == 0
