import { describe, expect, it } from 'vitest';
import { apiErrorFromBody } from '../src/api/http.js';
import { jobResultTake, waitForJob } from '../src/ui/jobs.js';
import { checkTypedSpan } from '../src/ui/marking.js';
import { errorMessages } from '../src/ui/errors.js';
import { initialJobType, menuJobTypes } from '../src/ui/params.js';
import { canAnnotate, canRunJobs, canUpload, parseRoles } from '../src/ui/roles.js';
import { deformableVersions, spineViewUseful } from '../src/ui/spine.js';
import { surveyPayload } from '../src/ui/surveyForm.js';
import { checkUploadFile, describeLimits, formatBytes, nameFromFile, readLimits, uploadErrors, uploadOutcome } from '../src/ui/upload.js';

describe('roles from the page', () => {
  it('parses the template list and lets admin do everything', () => {
    expect(parseRoles('laban_expert, researcher,')).toEqual(['laban_expert', 'researcher']);
    expect(canAnnotate(['laban_expert'])).toBe(true);
    expect(canAnnotate(['researcher', 'viewer'])).toBe(false);
    expect(canAnnotate('admin')).toBe(true);
    expect(canRunJobs(['viewer'])).toBe(false);
    expect(canRunJobs(['laban_expert'])).toBe(false);
    expect(canUpload(['researcher'])).toBe(true);
    expect(canRunJobs([])).toBe(false);
  });
});

describe('upload form', () => {
  const limits = readLimits({ maxBytes: '1048576', syncMaxBytes: '1024', extensions: '.bvh,.c3d' });
  it('reads and states the server limits', () => {
    expect(limits).toEqual({ maxBytes: 1048576, syncMaxBytes: 1024, extensions: ['.bvh', '.c3d'] });
    expect(readLimits({}).maxBytes).toBe(200 * 1024 * 1024);
    expect(describeLimits(readLimits({}))).toBe('BVH or C3D, up to 200 MB; files over 16 MB are imported by a background job.');
    expect(formatBytes(1536)).toBe('1.5 KB');
    expect(formatBytes(512)).toBe('512 B');
  });
  it('checks the file before sending it', () => {
    expect(checkUploadFile(null, limits)).toMatch(/Choose a BVH or C3D file/);
    expect(checkUploadFile({ name: 'notes.txt', size: 10 }, limits)).toBe('notes.txt is not a .bvh or .c3d file.');
    expect(checkUploadFile({ name: 'WALK.BVH', size: 10 }, limits)).toBeNull();
    expect(checkUploadFile({ name: 'a.c3d', size: 0 }, limits)).toBe('a.c3d is empty.');
    expect(checkUploadFile({ name: 'big.c3d', size: 2 * 1048576 }, limits)).toBe('big.c3d is 2 MB; the limit is 1 MB.');
    expect(nameFromFile('walk_01.bvh')).toBe('walk_01');
  });
  it('tells a take from a background import job', () => {
    expect(uploadOutcome(201, { id: 5, name: 'w' })).toEqual({ kind: 'take', take: { id: 5, name: 'w' } });
    expect(uploadOutcome(202, { job: 9, id: 9, type: 'import' })).toEqual({ kind: 'job', job: 9 });
  });
  it('puts the API field errors next to their fields', () => {
    const err = apiErrorFromBody(400, 'Bad Request', { error: { code: 'invalid_file', message: 'no MOTION', fields: { file: ['no MOTION'], intensity: ['"x" is not a valid choice.'] } } }, '/api/takes/');
    expect(uploadErrors(err)).toEqual({ byField: { file: ['no MOTION'], intensity: ['"x" is not a valid choice.'] }, general: [] });
    const big = apiErrorFromBody(413, 'Too Large', { error: { code: 'too_large', message: 'the upload is 3 bytes; the limit is 2 bytes' } }, '/api/takes/');
    expect(uploadErrors(big).byField.file).toEqual(['the upload is 3 bytes; the limit is 2 bytes']);
    expect(uploadErrors(apiErrorFromBody(500, 'Server Error', null, '/x')).general).toEqual(['Request failed: 500 Server Error']);
  });
});

describe('typed annotation span', () => {
  it('refuses an end before the start instead of clamping it', () => {
    expect(checkTypedSpan('120', '50', 195).error).toMatch(/end \(50\) must come after the start \(120\)/);
    expect(checkTypedSpan('120', '120', 195).error).toMatch(/must come after/);
    expect(checkTypedSpan('10', '500', 195).error).toMatch(/at most 195/);
    expect(checkTypedSpan('', '5', 195).error).toMatch(/start must be a whole frame/);
    expect(checkTypedSpan('195', '196', 195).error).toMatch(/from 0 to 194/);
    expect(checkTypedSpan('120', '121', 195)).toEqual({ start: 120, end: 121 });
    expect(checkTypedSpan('0', '195', 195)).toEqual({ start: 0, end: 195 });
  });
});

describe('job results and polling', () => {
  it('finds the take a job made', () => {
    expect(jobResultTake({ take: 28, model: 1 })).toBe('28');
    expect(jobResultTake({ takes: [14], imported: 1 })).toBe('14');
    expect(jobResultTake({ takes: [] })).toBeNull();
    expect(jobResultTake(null)).toBeNull();
  });
  it('polls until the job finishes, surviving a failed request', async () => {
    const answers = [{ state: 'queued' }, new Error('net'), { state: 'running', progress: 0.5 }, { state: 'succeeded', result: { take: 3 } }];
    const seen = [];
    const job = await waitForJob(9, {
      getJob: async () => {
        const a = answers.shift();
        if (a instanceof Error) throw a;
        return a;
      },
      onUpdate: (j) => seen.push(j.state),
      sleep: async () => {},
    });
    expect(job.state).toBe('succeeded');
    expect(seen).toEqual(['queued', 'running', 'succeeded']);
  });
});

describe('waitForJob gives up', () => {
  it('stops at once on a client error such as a deleted job, and keeps retrying a 429', async () => {
    const gone = Object.assign(new Error('not found'), { status: 404 });
    await expect(waitForJob(9, { getJob: async () => { throw gone; }, sleep: async () => {} })).rejects.toBe(gone);
    const answers = [Object.assign(new Error('slow down'), { status: 429 }), { state: 'succeeded' }];
    const job = await waitForJob(9, { getJob: async () => { const a = answers.shift(); if (a instanceof Error) throw a; return a; }, sleep: async () => {} });
    expect(job.state).toBe('succeeded');
  });
  it('asks less often as a job runs on', async () => {
    const waits = [];
    let n = 0;
    await waitForJob(9, { getJob: async () => ({ state: ++n < 40 ? 'running' : 'succeeded' }), sleep: async (ms) => waits.push(ms) });
    expect(waits.slice(0, 10).every((ms) => ms === 1000)).toBe(true);
    expect(waits.at(-1)).toBe(10000);
  });
});

describe('launcher menu', () => {
  const types = [
    { type: 'import', fields: [{ name: 'upload' }, { name: 'path' }] },
    { type: 'positions', fields: [] },
    { type: 'bands', fields: [] },
    { type: 'interpolate', fields: [] },
    { type: 'survey_generate', fields: [] },
  ];
  it('keeps internal types out and opens on a user-facing one', () => {
    const menu = menuJobTypes(types);
    expect(menu.map((t) => t.type)).toEqual(['bands', 'interpolate']);
    expect(initialJobType(menu).type).toBe('interpolate');
    expect(initialJobType(menuJobTypes(types, 'bands'), 'bands').type).toBe('bands');
  });
  it('shows an internal type the URL names, without its server-only fields', () => {
    const menu = menuJobTypes(types, 'import');
    expect(menu.map((t) => t.type)).toEqual(['import', 'bands', 'interpolate']);
    expect(menu[0].fields.map((f) => f.name)).toEqual(['path']);
  });
});

describe('readable API errors', () => {
  it('never shows raw JSON for a list item error', () => {
    expect(errorMessages({ 2: ['Ensure this value is less than or equal to 2.0.'] })).toEqual(['item 3: Ensure this value is less than or equal to 2.0.']);
    expect(errorMessages(['a', 'b'])).toEqual(['a', 'b']);
    expect(errorMessages('one')).toEqual(['one']);
  });
  it('survey alphas out of [-2, 2] are caught before the POST', () => {
    const raw = { name: 'W', low_take: '1', high_take: '2', alphas: '-1, 0.5, 3', controls: 'both', questions_per_segment: '2', attention_checks: '0', factor: 'weight', pole: 'strong' };
    expect(surveyPayload(raw).errors.alphas).toEqual(['α = 3 is outside [-2, 2].']);
    expect(surveyPayload({ ...raw, alphas: '-2, 2' }).payload.alphas).toEqual([-2, 2]);
  });
});

describe('spine view links', () => {
  const c3dPlain = { id: 5, kind: 'markers', joints: ['LASI', 'RASI'], provenance: {} };
  const c3dTrunk = { id: 6, kind: 'markers', joints: ['C7', 'T10', 'LASI'], provenance: {} };
  it('offers the spine view only where it leads somewhere', () => {
    expect(spineViewUseful({ id: 1, kind: 'skeleton', joints: ['Hips'] })).toBe(true);
    expect(spineViewUseful(c3dPlain)).toBe(false);
    expect(spineViewUseful(c3dTrunk)).toBe(true);
    expect(spineViewUseful({ ...c3dPlain, provenance: { type: 'spine_reconstruct' } })).toBe(true);
  });
  it('lists the deformable takes made from a take, newest first', () => {
    const takes = [
      { id: 25, source_takes: [11], provenance: { type: 'spine_reconstruct', rigid_take: 11 } },
      { id: 30, source_takes: [11], provenance: { type: 'interpolate' } },
      { id: 28, source_takes: [25], provenance: { type: 'spine_exaggerate', rigid_take: 11 } },
      { id: 40, source_takes: [12], provenance: { type: 'spine_reconstruct' } },
    ];
    expect(deformableVersions(takes, 11).map((t) => t.id)).toEqual([28, 25]);
    expect(deformableVersions(takes, '12').map((t) => t.id)).toEqual([40]);
    expect(deformableVersions(undefined, 1)).toEqual([]);
  });
});
