import { describe, expect, it } from 'vitest';
import { apiErrorFromBody } from '../src/api/http.js';
import { checkUploadFile, describeLimits, readLimits, uploadErrors } from '../src/ui/upload.js';

describe('upload of TRC and ASF/AMC files', () => {
  const limits = readLimits({ maxBytes: '1048576', syncMaxBytes: '1024', extensions: '.bvh,.c3d,.trc,.amc' });
  it('states every type the server takes', () => {
    expect(describeLimits(limits)).toBe(
      'BVH, C3D, TRC or AMC (with its ASF), up to 1 MB; files over 1 KB are imported by a background job (an AMC with its ASF is always imported at once).',
    );
  });
  it('sends a TRC alone and an AMC only with its ASF', () => {
    expect(checkUploadFile({ name: 'walk.trc', size: 10 }, limits)).toBeNull();
    expect(checkUploadFile({ name: '07_01.amc', size: 10 }, limits)).toBe('07_01.amc holds motion only: choose its skeleton (.asf) too.');
    expect(checkUploadFile({ name: '07_01.amc', size: 10 }, limits, { asf: { name: '07.asf', size: 5 } })).toBeNull();
    expect(checkUploadFile({ name: '07_01.amc', size: 10 }, limits, { asf: { name: '07.bvh', size: 5 } })).toMatch(/07.bvh is not an .asf file/);
    expect(checkUploadFile({ name: '07.asf', size: 10 }, limits)).toMatch(/skeleton without motion: choose its .amc/);
  });
  it('puts the server asf-field error next to the skeleton field', () => {
    const err = apiErrorFromBody(400, 'Bad Request', { error: { code: 'invalid', message: 'x', fields: { asf: ['required with an .amc file'] } } }, '/api/takes/');
    expect(uploadErrors(err).byField).toEqual({ asf: ['required with an .amc file'] });
  });
});
