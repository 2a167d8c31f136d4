import { describe, expect, it } from 'vitest';
import { ApiError, apiErrorFromBody } from '../src/api/http.js';
import { describeError, errorMessages, fieldDetail } from '../src/ui/errors.js';

describe('describeError', () => {
  it('adds the field errors of an API error to its message', () => {
    const err = apiErrorFromBody(400, 'Bad Request', { error: { code: 'invalid', message: 'Invalid input.', fields: { end_frame: ['must be after start_frame'], space: ['out of range', 'not a number'] } } }, '/api/annotations/');
    expect(describeError(err)).toBe('Invalid input. (end_frame: must be after start_frame; space: out of range; space: not a number)');
  });
  it('reads a job’s params and form-wide errors without a key prefix', () => {
    const err = new ApiError('Invalid parameters.', { code: 'invalid', fields: { params: { c: ['must be in [0, 2]'] }, non_field_errors: ['take is not a spine take'] } });
    expect(describeError(err)).toBe('Invalid parameters. (c: must be in [0, 2]; take is not a spine take)');
  });
  it('names the error code when there are no fields, but not the generic one', () => {
    expect(describeError(new ApiError('The panel is closed.', { code: 'conflict', status: 409 }))).toBe('The panel is closed. (conflict)');
    expect(describeError(new ApiError('Something failed.'))).toBe('Something failed.');
    expect(describeError(apiErrorFromBody(502, 'Bad Gateway', null, '/x'))).toBe('Request failed: 502 Bad Gateway (http_502)');
  });
  it('words anything else that was thrown', () => {
    expect(describeError(new Error('boom'))).toBe('boom');
    expect(describeError('plain text')).toBe('plain text');
    expect(describeError(null)).toBe('null');
    expect(describeError({ code: 7 })).toBe('[object Object]'); // a numeric code (DOMException) is not an API code
  });
  it('flattens nested field errors into readable lines', () => {
    expect(fieldDetail({ alphas: { 2: ['too big'] } })).toBe('alphas: item 3: too big');
    expect(fieldDetail(null)).toBe('');
    expect(fieldDetail({})).toBe('');
    expect(errorMessages({ a: ['x', { b: 'y' }] })).toEqual(['a: x', 'a: b: y']);
  });
});
