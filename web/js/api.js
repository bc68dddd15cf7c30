// The HTTP client of the service (api/openapi.yaml). Every call has a timeout, so the page never hangs.
// A call resolves to { ok: true, data } or { ok: false, error: { code, message, field, status } }.

async function call(method, path, body, timeoutMs) {
  const ctl = new AbortController();
  const timer = setTimeout(() => ctl.abort(), timeoutMs);
  try {
    const res = await fetch(path, {
      method,
      headers: body === undefined ? {} : { 'content-type': 'application/json' },
      body: body === undefined ? undefined : JSON.stringify(body),
      signal: ctl.signal,
    });
    const text = await res.text();
    let data = null;
    try {
      data = text ? JSON.parse(text) : null;
    } catch {
      data = null;
    }
    if (res.ok && data !== null) return { ok: true, data };
    const e = data && data.error ? data.error : {};
    let message = e.message || text.trim() || res.statusText || 'unknown error';
    if (res.status === 503) {
      const after = res.headers.get('retry-after');
      message = `The service is busy${after ? ` (retry after ${after} s)` : ''}: ${message}`;
    } else if (res.ok) {
      message = 'The service sent a reply that is not JSON.';
    }
    return { ok: false, error: { status: res.status, code: e.code || `http_${res.status}`, message, field: e.field || null } };
  } catch (err) {
    const timedOut = err && err.name === 'AbortError';
    return {
      ok: false,
      error: {
        status: 0,
        code: timedOut ? 'timeout' : 'network',
        message: timedOut
          ? `No answer from the service within ${Math.round(timeoutMs / 1000)} s.`
          : 'Could not reach the service (is hdwa serve running?).',
        field: null,
      },
    };
  } finally {
    clearTimeout(timer);
  }
}

export const getScenarios = () => call('GET', 'v1/scenarios', undefined, 15000);
export const getObjectives = () => call('GET', 'v1/objectives', undefined, 15000);
export const simulate = (request) => call('POST', 'v1/simulate', request, 120000);
export const plan = (request) => call('POST', 'v1/plan', request, 30000);
export const fleet = (request) => call('POST', 'v1/fleet', request, 300000);
