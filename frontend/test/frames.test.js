import { describe, expect, it } from 'vitest';
import { encodeFrames, FramesFormatError, parseFrames } from '../src/api/frames.js';

/** Builds an EMSF buffer byte by byte, independently of encodeFrames. */
function handBuilt({ magic = 'EMSF', version = 1, header, floats, padTo4 = true, truncate = 0 }) {
  let json = JSON.stringify(header);
  if (padTo4) while ((12 + json.length) % 4 !== 0) json += ' ';
  const headerBytes = new TextEncoder().encode(json);
  const total = 12 + headerBytes.length + floats.length * 4 - truncate;
  const buf = new ArrayBuffer(total);
  const bytes = new Uint8Array(buf);
  const view = new DataView(buf);
  for (let i = 0; i < 4; i += 1) bytes[i] = magic.charCodeAt(i);
  view.setUint32(4, version, true);
  view.setUint32(8, headerBytes.length, true);
  bytes.set(headerBytes, 12);
  const start = 12 + headerBytes.length;
  floats.forEach((v, i) => {
    if (start + i * 4 + 4 <= total) view.setFloat32(start + i * 4, v, true);
  });
  return buf;
}

const header = {
  frames: 2,
  points: 3,
  fps: 30.0,
  names: ['Hips', 'Spine', 'Spine_End'],
  parents: [-1, 0, 1],
  end_site: [false, false, true],
  units: 'cm',
  up: 'y',
  source: 'synthetic',
  layout: 'positions',
};
// frame t, point p, axis k -> 100t + 10p + k
const floats = [];
for (let t = 0; t < 2; t += 1) for (let p = 0; p < 3; p += 1) for (let k = 0; k < 3; k += 1) floats.push(100 * t + 10 * p + k);

describe('parseFrames', () => {
  it('reads the header and frame-major positions of a hand-built buffer', () => {
    const f = parseFrames(handBuilt({ header, floats }));
    expect(f.version).toBe(1);
    expect(f.frames).toBe(2);
    expect(f.points).toBe(3);
    expect(f.fps).toBe(30);
    expect(f.names).toEqual(['Hips', 'Spine', 'Spine_End']);
    expect(f.parents).toEqual([-1, 0, 1]);
    expect(f.endSite).toEqual([false, false, true]);
    expect(f.units).toBe('cm');
    expect(f.up).toBe('y');
    expect(f.source).toBe('synthetic');
    expect(f.positions).toBeInstanceOf(Float32Array);
    expect(f.positions.length).toBe(18);
    // frame 1, point 2, z
    expect(f.positions[(1 * 3 + 2) * 3 + 2]).toBe(122);
    expect(Array.from(f.positions)).toEqual(floats);
  });

  it('accepts a Uint8Array view at a non-zero offset', () => {
    const raw = new Uint8Array(handBuilt({ header, floats }));
    const padded = new Uint8Array(raw.length + 3);
    padded.set(raw, 3);
    const f = parseFrames(padded.subarray(3));
    expect(Array.from(f.positions)).toEqual(floats);
  });

  it('round-trips through encodeFrames', () => {
    const f = parseFrames(encodeFrames(header, floats));
    expect(Array.from(f.positions)).toEqual(floats);
    expect(f.names).toEqual(header.names);
  });

  it('keeps NaN for missing samples', () => {
    const withGap = floats.slice();
    withGap[4] = Number.NaN;
    expect(Number.isNaN(parseFrames(handBuilt({ header, floats: withGap })).positions[4])).toBe(true);
  });

  it('rejects a wrong magic', () => {
    expect(() => parseFrames(handBuilt({ magic: 'EMSX', header, floats }))).toThrow(/wrong magic "EMSX"/);
  });

  it('rejects an unsupported version', () => {
    expect(() => parseFrames(handBuilt({ version: 2, header, floats }))).toThrow(/unsupported version 2/);
  });

  it('rejects a buffer shorter than the preamble', () => {
    expect(() => parseFrames(new ArrayBuffer(7))).toThrow(/shorter than the 12-byte preamble/);
  });

  it('rejects a short buffer with missing position data', () => {
    expect(() => parseFrames(handBuilt({ header, floats, truncate: 8 }))).toThrow(/short buffer/);
  });

  it('rejects a header longer than the buffer', () => {
    const buf = handBuilt({ header, floats });
    new DataView(buf).setUint32(8, 10_000, true);
    expect(() => parseFrames(buf)).toThrow(/header claims 10000 bytes/);
  });

  it('rejects an unpadded header that misaligns the floats', () => {
    const odd = { ...header, units: 'cmx' };
    let json = JSON.stringify(odd);
    if ((12 + json.length) % 4 === 0) odd.units = 'cmxy';
    expect(() => parseFrames(handBuilt({ header: odd, floats, padTo4: false }))).toThrow(/unaligned/);
  });

  it('rejects names or parents that do not match the point count', () => {
    expect(() => parseFrames(handBuilt({ header: { ...header, names: ['a'] }, floats }))).toThrow(/"names" has 1 entries, expected 3/);
    expect(() => parseFrames(handBuilt({ header: { ...header, parents: [-1, 0, 7] }, floats }))).toThrow(/"parents"\[2\]/);
  });

  it('rejects a header that is not JSON', () => {
    const buf = handBuilt({ header, floats });
    new Uint8Array(buf)[12] = 0x7a; // "{" -> "z"
    expect(() => parseFrames(buf)).toThrow(/not valid UTF-8 JSON/);
  });

  it('throws FramesFormatError so callers can tell format errors apart', () => {
    expect(() => parseFrames(new ArrayBuffer(0))).toThrow(FramesFormatError);
  });
});
