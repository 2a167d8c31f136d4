import { describe, expect, it } from 'vitest';
import { apiFieldErrors, collectParams, initialRaw, paramsToQuery, parseField, parseNumbers, toRaw } from '../src/ui/params.js';

const fields = [
  { name: 'low_take', kind: 'take', required: true },
  { name: 'takes', kind: 'takes', required: false },
  { name: 'alphas', kind: 'numbers', required: false, default: [-0.5, 1.5] },
  { name: 'k', kind: 'number', required: false, default: 12 },
  { name: 'align', kind: 'boolean', required: false, default: true },
  { name: 'method', kind: 'choice', required: false, choices: ['linear', 'slerp'], default: 'slerp' },
  { name: 'extra', kind: 'object', required: false },
  { name: 'prefix', kind: 'string', required: false },
];

describe('params parsing', () => {
  it('parses comma-separated numbers', () => {
    expect(parseNumbers('-0.5, 0.25  1.5;2e-1')).toEqual({ value: [-0.5, 0.25, 1.5, 0.2] });
    expect(parseNumbers('1, x')).toEqual({ error: '"x" is not a number.' });
    expect(parseNumbers(' ')).toEqual({ value: [] });
  });

  it('parses each kind', () => {
    expect(parseField(fields[0], '3')).toEqual({ value: 3 });
    expect(parseField(fields[0], '')).toEqual({ error: 'This field is required.' });
    expect(parseField(fields[1], ['1', '2'])).toEqual({ value: [1, 2] });
    expect(parseField(fields[3], 'abc')).toEqual({ error: 'Enter a number.' });
    expect(parseField(fields[3], '')).toEqual({ omit: true });
    expect(parseField(fields[4], false)).toEqual({ value: false });
    expect(parseField(fields[5], 'cubic').error).toMatch(/linear, slerp/);
    expect(parseField(fields[6], '{"C": 1}')).toEqual({ value: { C: 1 } });
    expect(parseField(fields[6], '{bad').error).toMatch(/^Invalid JSON/);
  });

  it('reads a list of names from commas or a JSON list', () => {
    const joints = { name: 'joints', kind: 'strings', required: false };
    expect(parseField(joints, 'RightArm, RightForeArm ,')).toEqual({ value: ['RightArm', 'RightForeArm'] });
    expect(parseField(joints, '["Hips", "Spine"]')).toEqual({ value: ['Hips', 'Spine'] });
    expect(parseField(joints, ' , ')).toEqual({ omit: true });
    expect(parseField(joints, '')).toEqual({ omit: true });
    expect(toRaw(joints, ['A', 'B'])).toBe('A, B');
  });

  it('collects params and errors', () => {
    const raw = initialRaw(fields);
    raw.low_take = '11';
    const { params, errors, ok } = collectParams(fields, raw);
    expect(ok).toBe(true);
    expect(errors).toEqual({});
    expect(params).toEqual({ low_take: 11, alphas: [-0.5, 1.5], k: 12, align: true, method: 'slerp' });
    expect(collectParams(fields, { ...raw, low_take: '', k: 'x' }).errors).toEqual({ low_take: ['This field is required.'], k: ['Enter a number.'] });
  });

  it('prefills from the query string over defaults', () => {
    const q = new URLSearchParams('type=interpolate&low_take=3&takes=1,2,2&alphas=0.5,1.5&align=false&extra=%7B%22a%22%3A1%7D');
    const raw = initialRaw(fields, q);
    expect(raw.low_take).toBe('3');
    expect(raw.takes).toEqual(['1', '2']);
    expect(raw.alphas).toBe('0.5,1.5');
    expect(raw.align).toBe(false);
    expect(raw.extra).toBe('{"a":1}');
    expect(raw.k).toBe('12');
    expect(toRaw(fields[6], { a: 1 })).toBe('{\n  "a": 1\n}');
  });

  it('round-trips params through the launcher query string', () => {
    const qs = paramsToQuery('interpolate', { low_take: 3, alphas: [-0.5, 1.5], align: true, extra: { a: 1 } });
    const q = new URLSearchParams(qs);
    expect(q.get('type')).toBe('interpolate');
    const { params } = collectParams(fields, initialRaw(fields, q));
    expect(params.low_take).toBe(3);
    expect(params.alphas).toEqual([-0.5, 1.5]);
    expect(params.extra).toEqual({ a: 1 });
  });

  it('splits API field errors per parameter', () => {
    const { byField, general } = apiFieldErrors(
      { params: { low_take: ['Invalid pk "99" - object does not exist.'], non_field_errors: ['must differ'], alphas: { 0: ['bad'] }, zzz: ['?'] }, type: ['unknown'] },
      fields.map((f) => f.name),
    );
    expect(byField.low_take).toEqual(['Invalid pk "99" - object does not exist.']);
    expect(byField.alphas).toEqual(['item 1: bad']);
    expect(general).toEqual(['must differ', 'zzz: ?', 'type: unknown']);
    expect(apiFieldErrors({ params: ['must be an object'] }, []).general).toEqual(['must be an object']);
  });
});
