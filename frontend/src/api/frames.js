/**
 * Parser for the EMSF binary frames format served by GET /api/takes/{id}/frames/.
 *
 * Layout (little-endian):
 *   0..3    ASCII "EMSF"
 *   4..7    uint32 version (1)
 *   8..11   uint32 H, length of the JSON header in bytes
 *   12..    H bytes of UTF-8 JSON, space padded so that 12 + H is a multiple of 4
 *   12+H..  Float32 positions, T * P * 3, frame-major (frame, point, xyz)
 *
 * Pure data in, plain object out: no three.js, no DOM.
 */

export const FRAMES_MAGIC = 'EMSF';
export const FRAMES_VERSION = 1;
const PREAMBLE_BYTES = 12;

export class FramesFormatError extends Error {
  constructor(message) {
    super(message);
    this.name = 'FramesFormatError';
  }
}

function fail(message) {
  throw new FramesFormatError(`Invalid frames data: ${message}`);
}

function toArrayBuffer(input) {
  if (input instanceof ArrayBuffer) return { buffer: input, offset: 0, length: input.byteLength };
  if (ArrayBuffer.isView(input)) {
    return { buffer: input.buffer, offset: input.byteOffset, length: input.byteLength };
  }
  fail(`expected an ArrayBuffer, got ${input === null ? 'null' : typeof input}`);
}

/**
 * @param {ArrayBuffer|Uint8Array} input
 * @returns {{version:number, header:object, frames:number, points:number, fps:number,
 *   names:string[], parents:number[], endSite:boolean[], units:string, up:string,
 *   source:string, free:boolean[]|null, positions:Float32Array}}
 *   `free` is null for streams written before the header had it (it is optional in version 1).
 */
export function parseFrames(input) {
  const { buffer, offset, length } = toArrayBuffer(input);
  if (length < PREAMBLE_BYTES) {
    fail(`buffer is ${length} bytes, shorter than the ${PREAMBLE_BYTES}-byte preamble`);
  }
  const view = new DataView(buffer, offset, length);
  const magic = String.fromCharCode(
    view.getUint8(0),
    view.getUint8(1),
    view.getUint8(2),
    view.getUint8(3),
  );
  if (magic !== FRAMES_MAGIC) {
    fail(`wrong magic ${JSON.stringify(magic)}, expected "${FRAMES_MAGIC}"`);
  }
  const version = view.getUint32(4, true);
  if (version !== FRAMES_VERSION) {
    fail(`unsupported version ${version}, this viewer reads version ${FRAMES_VERSION}`);
  }
  const headerLength = view.getUint32(8, true);
  const dataStart = PREAMBLE_BYTES + headerLength;
  if (dataStart > length) {
    fail(`header claims ${headerLength} bytes but only ${length - PREAMBLE_BYTES} follow the preamble`);
  }
  if (dataStart % 4 !== 0) {
    fail(`header length ${headerLength} leaves the float data unaligned (12 + H must be a multiple of 4)`);
  }

  let header;
  try {
    const text = new TextDecoder('utf-8', { fatal: true }).decode(
      new Uint8Array(buffer, offset + PREAMBLE_BYTES, headerLength),
    );
    header = JSON.parse(text);
  } catch (err) {
    fail(`header is not valid UTF-8 JSON (${err.message})`);
  }
  if (header === null || typeof header !== 'object' || Array.isArray(header)) {
    fail('header is not a JSON object');
  }

  const frames = header.frames;
  const points = header.points;
  if (!Number.isInteger(frames) || frames < 0) fail(`"frames" must be a non-negative integer, got ${frames}`);
  if (!Number.isInteger(points) || points < 0) fail(`"points" must be a non-negative integer, got ${points}`);
  const fps = Number(header.fps);
  if (!(fps > 0) || !Number.isFinite(fps)) fail(`"fps" must be a positive number, got ${header.fps}`);
  if (header.layout !== undefined && header.layout !== 'positions') {
    fail(`unsupported layout ${JSON.stringify(header.layout)}, expected "positions"`);
  }

  const names = checkArray(header.names, points, 'names', (v) => typeof v === 'string');
  const parents = checkArray(
    header.parents,
    points,
    'parents',
    (v, i) => Number.isInteger(v) && v >= -1 && v < points && v !== i,
  );
  const endSite =
    header.end_site === undefined
      ? new Array(points).fill(false)
      : checkArray(header.end_site, points, 'end_site', (v) => typeof v === 'boolean');
  const free =
    header.free === undefined || header.free === null
      ? null
      : checkArray(header.free, points, 'free', (v) => typeof v === 'boolean');

  const floatCount = frames * points * 3;
  const needed = dataStart + floatCount * 4;
  if (length < needed) {
    fail(
      `short buffer: ${frames} frames x ${points} points need ${needed} bytes, got ${length}` +
        ` (${Math.floor((length - dataStart) / (points * 12 || 1))} complete frames)`,
    );
  }
  if (length > needed) {
    fail(`${length - needed} unexpected trailing bytes after the position data`);
  }

  // Float32Array needs a 4-byte aligned offset into its buffer; copy when the caller
  // handed us an unaligned view (rare: fetch() buffers always start at 0).
  let positions;
  if ((offset + dataStart) % 4 === 0) {
    positions = new Float32Array(buffer, offset + dataStart, floatCount);
  } else {
    positions = new Float32Array(buffer.slice(offset + dataStart, offset + needed));
  }
  if (!isLittleEndianHost()) {
    positions = new Float32Array(floatCount);
    for (let i = 0; i < floatCount; i += 1) positions[i] = view.getFloat32(dataStart + i * 4, true);
  }

  return {
    version,
    header,
    frames,
    points,
    fps,
    names,
    parents,
    endSite,
    free,
    units: typeof header.units === 'string' ? header.units : '',
    up: typeof header.up === 'string' ? header.up.toLowerCase() : 'y',
    source: typeof header.source === 'string' ? header.source : 'captured',
    positions,
  };
}

function checkArray(value, expected, key, isValid) {
  if (!Array.isArray(value)) fail(`"${key}" must be an array`);
  if (value.length !== expected) fail(`"${key}" has ${value.length} entries, expected ${expected} (one per point)`);
  for (let i = 0; i < value.length; i += 1) {
    if (!isValid(value[i], i)) fail(`"${key}"[${i}] is invalid: ${JSON.stringify(value[i])}`);
  }
  return value;
}

let littleEndian;
function isLittleEndianHost() {
  if (littleEndian === undefined) littleEndian = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;
  return littleEndian;
}

/** Build an EMSF buffer; used by tests and handy for fixtures. */
export function encodeFrames(header, positions) {
  let json = JSON.stringify(header);
  let bytes = new TextEncoder().encode(json);
  const pad = (4 - ((PREAMBLE_BYTES + bytes.length) % 4)) % 4;
  if (pad) {
    json += ' '.repeat(pad);
    bytes = new TextEncoder().encode(json);
  }
  const out = new ArrayBuffer(PREAMBLE_BYTES + bytes.length + positions.length * 4);
  const view = new DataView(out);
  for (let i = 0; i < 4; i += 1) view.setUint8(i, FRAMES_MAGIC.charCodeAt(i));
  view.setUint32(4, FRAMES_VERSION, true);
  view.setUint32(8, bytes.length, true);
  new Uint8Array(out, PREAMBLE_BYTES, bytes.length).set(bytes);
  const dataStart = PREAMBLE_BYTES + bytes.length;
  for (let i = 0; i < positions.length; i += 1) view.setFloat32(dataStart + i * 4, positions[i], true);
  return out;
}
