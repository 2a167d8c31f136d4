import { describe, expect, it } from 'vitest';
import {
  anyFilter,
  bulkSummary,
  choiceLabel,
  deletePrompt,
  duplicateTakeId,
  editChanges,
  editErrors,
  facetOptions,
  filtersFromQuery,
  formValues,
  queryFromFilters,
  TAKE_FILTERS,
} from '../src/ui/takeEdit.js';

describe('takes page filters in the URL', () => {
  it('reads every filter from the query, blank when absent, trimmed', () => {
    const f = filtersFromQuery(new URLSearchParams('search=%20walk%20&performer=Ann&kind=markers&page=2'));
    expect(f).toEqual({ search: 'walk', content: '', style: '', performer: 'Ann', session: '', intensity: '', source: '', kind: 'markers' });
    expect(Object.keys(filtersFromQuery(''))).toEqual(TAKE_FILTERS);
    expect(filtersFromQuery('?search=run').search).toBe('run');
  });

  it('writes only the filters set and round-trips', () => {
    const q = queryFromFilters({ search: 'walk', content: '', intensity: 'high', session: '  ' });
    expect(q.toString()).toBe('search=walk&intensity=high');
    expect(filtersFromQuery(q)).toEqual(filtersFromQuery('search=walk&intensity=high'));
    const kept = queryFromFilters({ kind: 'skeleton' }, new URLSearchParams('for=annotate'));
    expect(kept.toString()).toBe('for=annotate&kind=skeleton');
  });

  it('knows whether any filter is set', () => {
    expect(anyFilter(filtersFromQuery(''))).toBe(false);
    expect(anyFilter({ search: ' ' })).toBe(false);
    expect(anyFilter({ search: 'x' })).toBe(true);
  });
});

describe('facet suggestions', () => {
  it('offers values and names with their counts, once each', () => {
    const facets = {
      content: [{ value: 'walk', count: 12 }, { value: 'run', count: 3 }, { value: 'walk', count: 1 }, { value: '', count: 2 }],
      performer: [{ id: 4, name: 'Ann', count: 2 }],
    };
    expect(facetOptions(facets, 'content')).toEqual([
      { value: 'walk', label: 'walk · 12' },
      { value: 'run', label: 'run · 3' },
    ]);
    expect(facetOptions(facets, 'performer')).toEqual([{ value: 'Ann', label: 'Ann · 2' }]);
    const counted = { intensity: [{ value: 'high', count: 3 }] };
    expect(choiceLabel(counted, 'intensity', 'high')).toBe('high · 3');
    expect(choiceLabel(counted, 'intensity', 'low')).toBe('low · 0');
    expect(choiceLabel(null, 'intensity', 'low')).toBe('low');
    expect(facetOptions(null, 'style')).toEqual([]);
    expect(facetOptions({ style: 'oops' }, 'style')).toEqual([]);
  });
});

describe('the edit form of one take', () => {
  const take = { id: 3, name: 'walk 1', performer: 'Ann', session: null, content: 'walk', style: '', intensity: 'neutral', labels: { lab: 'nyu' } };

  it('shows the take as text, labels as JSON', () => {
    expect(formValues(take)).toEqual({ name: 'walk 1', performer: 'Ann', session: '', content: 'walk', style: '', intensity: 'neutral', labels: '{"lab":"nyu"}' });
    expect(formValues({ performer: { name: 'Bob' } }).performer).toBe('Bob');
  });

  it('sends only what changed; a blank performer unlinks', () => {
    const values = { ...formValues(take), performer: '', intensity: 'high', labels: '{"lab": "nyu", "x": 1}' };
    expect(editChanges(values, { original: take })).toEqual({ changes: { performer: '', intensity: 'high', labels: { lab: 'nyu', x: 1 } }, errors: {} });
    expect(editChanges(formValues(take), { original: take })).toEqual({ changes: {}, errors: {} });
  });

  it('refuses a blank name, labels that are not an object and overlong text', () => {
    const { errors } = editChanges({ ...formValues(take), name: ' ', labels: '[1]', content: 'x'.repeat(101) }, { original: take });
    expect(Object.keys(errors).sort()).toEqual(['content', 'labels', 'name']);
    expect(editChanges({ ...formValues(take), labels: '{bad' }, { original: take }).errors.labels[0]).toMatch(/JSON/);
    expect(editChanges({ ...formValues(take), intensity: 'extreme' }, { original: take }).errors.intensity[0]).toMatch(/low, neutral, high/);
  });
});

describe('the bulk edit form', () => {
  it('sets the filled fields only, never the name', () => {
    expect(editChanges({ name: 'same', intensity: 'high', performer: '', style: ' active ' }, { bulk: true })).toEqual({ changes: { intensity: 'high', style: 'active' }, errors: {} });
  });

  it('asks for at least one field and checks the ones filled', () => {
    expect(editChanges({}, { bulk: true }).errors.general[0]).toMatch(/at least one field/);
    expect(editChanges({ labels: '"text"' }, { bulk: true }).errors).toEqual({ labels: ['labels must be a JSON object, e.g. {"session": "A"}'] });
  });

  it('says what it will do', () => {
    expect(bulkSummary(10, { intensity: 'high' })).toBe('Set intensity to high on the 10 selected takes.');
    expect(bulkSummary(1, { performer: 'Ann', style: 'active', labels: { a: 1 } })).toBe('Set performer to Ann, style to active and labels to {"a":1} on the 1 selected take.');
  });

  it("reads the API's field errors, inside set or beside it", () => {
    expect(editErrors({ fields: { set: { intensity: ['"extreme" is not a valid choice.'] } } })).toEqual({ intensity: ['"extreme" is not a valid choice.'] });
    expect(editErrors({ message: 'no take you may edit has id 9', fields: { ids: ['no take you may edit has id 9'], missing: [9] } })).toEqual({ general: ['no take you may edit has id 9'] });
    expect(editErrors({ message: 'no performer has id 99', fields: { performer: ['no performer has id 99'] } })).toEqual({ performer: ['no performer has id 99'] });
    expect(editErrors({ message: 'Network error', fields: {} })).toEqual({ general: ['Network error'] });
  });
});

describe('deleting and duplicates', () => {
  it('names the takes to delete', () => {
    expect(deletePrompt(['walk 1'])).toMatch(/^Delete the take “walk 1”\?/);
    const many = deletePrompt(['a', 'b', 'c', 'd', 'e', 'f', 'g', 'h']);
    expect(many).toMatch(/^Delete 8 takes: “a”, “b”, “c”, “d”, “e”, “f” and 2 more\?/);
  });

  it("finds the existing take in a 409 duplicate_take", () => {
    expect(duplicateTakeId({ code: 'duplicate_take', fields: { take: [12] } })).toBe('12');
    expect(duplicateTakeId({ code: 'invalid_file', fields: { take: [12] } })).toBeNull();
    expect(duplicateTakeId({ code: 'duplicate_take', fields: {} })).toBeNull();
  });
});
