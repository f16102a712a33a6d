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


def test_login_limiter_per_address_and_window():
    clock = Clock()
    limiter = sessions.LoginLimiter(3, 60.0, clock)
    for _ in range(3):
        assert limiter.retry_after("a") == 0
        limiter.failed("a")
        clock.t += 1.0
    assert limiter.retry_after("a") == 57.0
    assert limiter.retry_after("b") == 0
    clock.t += 57.0
    assert limiter.retry_after("a") == 0
    limiter.failed("b")
    limiter.succeeded("b")
    assert limiter.retry_after("b") == 0
