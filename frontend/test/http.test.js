import { afterEach, describe, expect, it, vi } from 'vitest';
import { ApiError, getCookie, request, toQuery } from '../src/api/http.js';
import { getFrames, getTake, listTakes } from '../src/api/takes.js';
import { encodeFrames } from '../src/api/frames.js';

function respond(status, body, type = 'application/json') {
  const payload = body instanceof ArrayBuffer ? body : JSON.stringify(body);
  return new Response(payload, { status, headers: { 'Content-Type': type } });
}

afterEach(() => {
  vi.unstubAllGlobals();
});

describe('api', () => {
  it('sends same-origin credentials and no CSRF header on GET', async () => {
    const fetch = vi.fn(async () => respond(200, { id: 1 }));
    vi.stubGlobal('fetch', fetch);
    vi.stubGlobal('document', { cookie: 'csrftoken=abc' });
    expect(await getTake(1)).toEqual({ id: 1 });
    const [url, init] = fetch.mock.calls[0];
    expect(url).toBe('/api/takes/1/');
    expect(init.credentials).toBe('same-origin');
    expect(init.headers['X-CSRFToken']).toBeUndefined();
  });

  it('sends the csrftoken cookie as X-CSRFToken on unsafe methods', async () => {
    const fetch = vi.fn(async () => respond(200, {}));
    vi.stubGlobal('fetch', fetch);
    vi.stubGlobal('document', { cookie: 'sessionid=x; csrftoken=tok%3D1; other=y' });
    await request('/api/takes/1/', { method: 'PATCH', body: { name: 'n' } });
    const init = fetch.mock.calls[0][1];
    expect(init.headers['X-CSRFToken']).toBe('tok=1');
    expect(init.body).toBe('{"name":"n"}');
  });

  it('throws an ApiError carrying the API error shape', async () => {
    vi.stubGlobal('fetch', async () =>
      respond(404, { error: { code: 'not_found', message: 'Take 9 does not exist.', fields: {} } }),
    );
    const err = await getTake(9).catch((e) => e);
    expect(err).toBeInstanceOf(ApiError);
    expect(err.message).toBe('Take 9 does not exist.');
    expect(err.code).toBe('not_found');
    expect(err.status).toBe(404);
  });

  it('falls back to the status line for non-JSON errors', async () => {
    vi.stubGlobal('fetch', async () => new Response('<h1>oops</h1>', { status: 502, statusText: 'Bad Gateway' }));
    await expect(listTakes()).rejects.toThrow(/502/);
  });

  it('builds list queries without empty filters', async () => {
    const fetch = vi.fn(async () => respond(200, { count: 0, next: null, previous: null, results: [] }));
    vi.stubGlobal('fetch', fetch);
    await listTakes({ page: 2, content: 'walk', style: '', ordering: '-fps' });
    expect(fetch.mock.calls[0][0]).toBe('/api/takes/?page=2&content=walk&ordering=-fps');
    expect(toQuery({})).toBe('');
  });

  it('fetches frames as binary and parses them', async () => {
    const buf = encodeFrames(
      { frames: 1, points: 1, fps: 30, names: ['Hips'], parents: [-1], end_site: [false], units: 'm', up: 'y', source: 'captured', layout: 'positions' },
      [1, 2, 3],
    );
    const fetch = vi.fn(async () => respond(200, buf, 'application/octet-stream'));
    vi.stubGlobal('fetch', fetch);
    const f = await getFrames(5);
    expect(fetch.mock.calls[0][0]).toBe('/api/takes/5/frames/');
    expect(Array.from(f.positions)).toEqual([1, 2, 3]);
  });

  it('refuses ids that would escape the take URL', () => {
    expect(() => getTake('../users')).toThrow(/Invalid take id/);
  });

  it('reads cookies by exact name', () => {
    expect(getCookie('csrftoken', 'xcsrftoken=1; csrftoken=2')).toBe('2');
    expect(getCookie('missing', 'a=1')).toBeNull();
  });
});
