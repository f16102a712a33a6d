"""The HTTP side's guard, an ASGI middleware in front of the whole app (no rospy, no FastAPI): what a client on the
shop's Wi-Fi, or a page from another site in a phone's browser, must not get past.

- Host: every request and websocket must name an allowed host (DNS rebinding: a hostile page whose name resolves
  to the robot gets 400 / a refused handshake).
- Origin: a websocket handshake and every state-changing call (POST, PUT, PATCH, DELETE) that carries an Origin
  header must come from an allowed origin (cross-site request forgery and websocket hijacking: browsers always
  send Origin on those, and attach the cookie whatever the page). Clients that send no Origin are not browsers
  and hold no ambient credentials a foreign page could borrow; they still need a session.
- Body size: a request body larger than max_body_bytes is refused with 413 from its Content-Length, or as soon
  as a streamed body passes the limit, before anything parses it (memory stays flat).
- Security headers on every response (CSP without inline script, no framing, no sniffing, no referrer)."""
import json

CSP = ("default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
       "connect-src 'self'{websockets}; font-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; "
       "frame-ancestors 'none'")


def security_headers(allowed_origins):
    """The headers added to every response. connect-src names the websocket origins too: 'self' covers ws/wss
    only in CSP level 3 browsers (older Safari on the staff's phones would refuse the link)."""
    websockets = "".join(" " + origin.replace("http", "ws", 1) for origin in allowed_origins)
    return (
        (b"content-security-policy", CSP.format(websockets=websockets).encode()),
        (b"x-frame-options", b"DENY"),
        (b"x-content-type-options", b"nosniff"),
        (b"referrer-policy", b"no-referrer"),
        (b"cross-origin-opener-policy", b"same-origin"),
    )
STATE_CHANGING = frozenset({"POST", "PUT", "PATCH", "DELETE"})
CLOSE_POLICY = 1008


def _header(scope, name):
    """The first value of header `name` (bytes, lower case) as text, or None."""
    for key, value in scope.get("headers", ()):
        if key == name:
            return value.decode("latin-1")
    return None


def normalise_host(value):
    """A Host header in the form allowed_hosts holds (lower case), or None when it is malformed."""
    if value is None:
        return None
    value = value.strip().lower()
    if not value or any(c in value for c in "/\\@?#% \t") or value.endswith("."):
        return None
    return value


class HttpGuard:
    def __init__(self, app, allowed_origins, allowed_hosts, max_body_bytes):
        self.app = app
        self.allowed_origins = frozenset(allowed_origins)
        self.allowed_hosts = frozenset(allowed_hosts)
        self.max_body_bytes = int(max_body_bytes)
        self.headers = security_headers(allowed_origins)

    def refusal(self, scope):
        """Why this request or handshake is refused (text), or None when its Host and Origin are allowed."""
        host = normalise_host(_header(scope, b"host"))
        if host not in self.allowed_hosts:
            return (f"Host {host!r} is not one of this robot's names; add its origin to ~allowed_origins "
                    f"(now {sorted(self.allowed_origins)})")
        origin = _header(scope, b"origin")
        checked = scope["type"] == "websocket" or scope.get("method") in STATE_CHANGING
        if checked and origin is not None and origin.strip().lower() not in self.allowed_origins:
            return f"requests from pages of {origin!r} are not allowed; allowed origins: {sorted(self.allowed_origins)}"
        return None

    async def __call__(self, scope, receive, send):
        if scope["type"] == "websocket":
            if self.refusal(scope) is not None:
                # before websocket.accept a close is a 403 on the handshake
                await send({"type": "websocket.close", "code": CLOSE_POLICY})
                return
            await self.app(scope, receive, send)
            return
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message):
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _v in message.get("headers", ())}
                message = dict(message, headers=list(message.get("headers", ())) + [
                    (k, v) for k, v in self.headers if k not in present])
            await send(message)

        refusal = self.refusal(scope)
        if refusal is not None:
            status = 400 if refusal.startswith("Host") else 403
            await _reply(send_with_headers, status, refusal)
            return
        length = _header(scope, b"content-length")
        if length is not None:
            if not length.strip().isdigit():
                await _reply(send_with_headers, 400, "Content-Length is not a number")
                return
            if int(length) > self.max_body_bytes:
                await _reply(send_with_headers, 413, self._too_large())
                return
        body, more = [], True
        received = 0
        while more:   # the whole body, bounded, before the app sees any of it
            message = await receive()
            if message["type"] != "http.request":   # the client left
                return
            chunk = message.get("body", b"")
            received += len(chunk)
            if received > self.max_body_bytes:
                await _reply(send_with_headers, 413, self._too_large())
                return
            body.append(chunk)
            more = message.get("more_body", False)
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": b"".join(body), "more_body": False}
            return await receive()

        await self.app(scope, replay, send_with_headers)

    def _too_large(self):
        return f"request body larger than {self.max_body_bytes} bytes (~max_incoming_bytes)"


async def _reply(send, status, detail):
    body = json.dumps({"detail": detail}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": body})
