// REST client of the HRI server (contract: JSON, errors as {"detail": "..."}).

export class ApiError extends Error {
  constructor(status, detail) {
    super(detail);
    this.status = status;
  }
}

/** FastAPI's 422 detail is a list of {loc, msg}; make it one readable sentence. */
export function detailText(detail, status) {
  if (typeof detail === 'string' && detail) return detail;
  if (Array.isArray(detail)) {
    return detail.map((d) => {
      const where = Array.isArray(d.loc) ? d.loc.filter((p) => p !== 'body').join('.') : '';
      return where ? `${where}: ${d.msg}` : String(d.msg ?? JSON.stringify(d));
    }).join('; ');
  }
  return `the server answered ${status}`;
}

export class Api {
  constructor(base = '') {
    this.base = base;
    this.token = sessionStorage.getItem('advanrobot_token') || '';
    this.onUnauthorized = null;
  }

  setToken(token) {
    this.token = token || '';
    if (token) sessionStorage.setItem('advanrobot_token', token);
    else sessionStorage.removeItem('advanrobot_token');
  }

  async request(method, path, body, {timeoutMs = 10000, quiet401 = false} = {}) {
    const headers = {Accept: 'application/json'};
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const ctrl = new AbortController();
    const timer = setTimeout(() => ctrl.abort(), timeoutMs);
    let resp;
    try {
      resp = await fetch(this.base + path, {method, headers, credentials: 'same-origin', signal: ctrl.signal,
        body: body === undefined ? undefined : JSON.stringify(body)});
    } catch (err) {
      throw new ApiError(0, err.name === 'AbortError'
        ? `the robot did not answer within ${timeoutMs / 1000} s (${method} ${path}); check the Wi-Fi and retry`
        : `cannot reach the robot (${method} ${path}); check the Wi-Fi and retry`);
    } finally {
      clearTimeout(timer);
    }
    if (resp.status === 204) return null;
    let data = null;
    const text = await resp.text();
    try {
      data = text ? JSON.parse(text) : null;
    } catch {
      data = {detail: text};
    }
    if (!resp.ok) {
      let detail = detailText(data && data.detail, resp.status);
      if (resp.status === 429) {
        const wait = resp.headers.get('Retry-After');
        if (wait) detail += ` (try again in ${wait} s)`;
      }
      if (resp.status === 401 && !quiet401 && this.onUnauthorized) this.onUnauthorized(detail);
      throw new ApiError(resp.status, detail);
    }
    return data;
  }

  get(path, opts) { return this.request('GET', path, undefined, opts); }
  post(path, body, opts) { return this.request('POST', path, body, opts); }
  put(path, body, opts) { return this.request('PUT', path, body, opts); }
  del(path, opts) { return this.request('DELETE', path, undefined, opts); }
}
