/** Small DOM-free formatting helpers shared by the pages. */

/** 83.4 -> "1:23.4"; 3723 -> "1:02:03.0" */
export function formatClock(seconds, decimals = 1) {
  // Rounded to the shown precision before splitting into h/m/s: 59.99994 s (frame 1800 at
  // 30.00003 fps) must read 1:00.0, not 0:60.0.
  const scale = 10 ** Math.max(0, decimals);
  const s = Math.round(Math.max(0, Number(seconds) || 0) * scale) / scale;
  const h = Math.floor(s / 3600);
  const m = Math.floor((s % 3600) / 60);
  const rest = s - h * 3600 - m * 60;
  const width = decimals > 0 ? 3 + decimals : 2;
  const sec = rest.toFixed(decimals).padStart(width, '0');
  return h > 0 ? `${h}:${String(m).padStart(2, '0')}:${sec}` : `${m}:${sec}`;
}

export function formatFps(fps) {
  const n = Number(fps);
  if (!Number.isFinite(n)) return '—';
  return Number.isInteger(n) ? String(n) : n.toFixed(2).replace(/0+$/, '').replace(/\.$/, '');
}

export function formatCount(n) {
  return Number.isFinite(Number(n)) ? Number(n).toLocaleString('en-US') : '—';
}

/** Badge text for a take's source, or '' for captured data (the normal case). */
export function sourceBadge(source) {
  const s = String(source || '').toLowerCase();
  return s && s !== 'captured' ? s : '';
}

/** "1,2, 3,,x" -> ["1","2","3"]: ids in order, de-duplicated, junk dropped. */
export function parseIdList(text) {
  const out = [];
  for (const part of String(text || '').split(',')) {
    const id = part.trim();
    if (/^[A-Za-z0-9_-]+$/.test(id) && !out.includes(id)) out.push(id);
  }
  return out;
}

export function viewerUrl(ids) {
  return `/viewer/?takes=${ids.map((id) => encodeURIComponent(id)).join(',')}`;
}
