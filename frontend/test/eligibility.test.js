import { describe, expect, it } from 'vitest';
import { describeNeeds, inputNeeds, rankTakes, spineJobCanUse, takeEligibility } from '../src/ui/eligibility.js';
import { noSpineAdvice, spineViewUseful, takesWithSpine } from '../src/ui/spine.js';

const take = (id, name, source = 'captured', extra = {}) => ({ id, name, source, kind: 'skeleton', capabilities: ['skeleton'], ...extra });

describe('rankTakes', () => {
  it('puts exact names, then prefixes, then source takes before generated ones', () => {
    const takes = [
      take(1, 'walk high → interpolate α 1.5', 'generated'),
      take(2, 'run high'),
      take(3, 'high kick'),
      take(4, 'high', 'generated'),
      take(5, 'high jump', 'generated'),
      take(6, 'wave high', 'synthetic'),
    ];
    expect(rankTakes(takes, 'High').map((t) => t.id)).toEqual([4, 3, 5, 2, 6, 1]);
  });

  it('keeps the server order within a group and sorts source takes first without a query', () => {
    const takes = [take(1, 'a', 'generated'), take(2, 'b'), take(3, 'c', 'generated'), take(4, 'd', 'synthetic')];
    expect(rankTakes(takes, '').map((t) => t.id)).toEqual([2, 4, 1, 3]);
    expect(rankTakes(takes, '  ').map((t) => t.id)).toEqual([2, 4, 1, 3]);
  });

  it('puts takes an input cannot use after every usable one', () => {
    const needs = { kind: ['skeleton', 'markers'], requires: ['deformable_spine'] };
    const takes = [
      take(1, 'high', 'captured'),
      take(2, 'high spine', 'generated', { capabilities: ['skeleton', 'spine_data', 'deformable_spine'] }),
    ];
    expect(rankTakes(takes, 'high', needs).map((t) => t.id)).toEqual([2, 1]);
  });

  it('does not mutate its input and survives junk', () => {
    const takes = [take(1, 'b', 'generated'), take(2, 'a')];
    rankTakes(takes, 'a');
    expect(takes.map((t) => t.id)).toEqual([1, 2]);
    expect(rankTakes(null, 'x')).toEqual([]);
  });
});

describe('takeEligibility', () => {
  const spine = { kind: ['skeleton', 'markers'], requires: ['deformable_spine'] };
  it('needs the kind and every required capability', () => {
    expect(takeEligibility(take(1, 'a', 'captured', { capabilities: ['skeleton', 'captured_spine', 'deformable_spine'] }), spine)).toEqual({ ok: true });
    const bandai = takeEligibility(take(2, 'bandai', 'captured', { capabilities: ['skeleton', 'standard_joints'] }), spine);
    expect(bandai.ok).toBe(false);
    expect(bandai.reason).toMatch(/deformable spine/);
    const markers = takeEligibility({ id: 3, kind: 'markers', capabilities: ['markers'] }, { kind: ['skeleton'], requires: [] });
    expect(markers.ok).toBe(false);
    expect(markers.reason).toMatch(/markers only/);
  });

  it('accepts anything without needs, and does not judge a record without capabilities', () => {
    expect(takeEligibility({ id: 1, kind: 'markers' }, null).ok).toBe(true);
    expect(takeEligibility({ id: 1, kind: 'skeleton' }, spine).ok).toBe(true);
  });

  it('reads an input from a job type record and says what it accepts', () => {
    const type = { type: 'spine_train', inputs: { takes: { kind: ['skeleton', 'markers'], requires: ['captured_spine'] } } };
    expect(inputNeeds(type, 'takes')).toEqual({ kind: ['skeleton', 'markers'], requires: ['captured_spine'] });
    expect(inputNeeds(type, 'c')).toBeNull();
    expect(inputNeeds({ type: 'old' }, 'take')).toBeNull();
    expect(describeNeeds(inputNeeds(type, 'takes'))).toMatch(/^needs a deformable spine in its own data/);
    expect(describeNeeds({ kind: ['skeleton'], requires: [] })).toBe('only skeleton takes');
    expect(describeNeeds({ kind: ['skeleton', 'markers'], requires: [] })).toBe('');
  });
});

describe('spine links', () => {
  it('show only for takes a spine job can use', () => {
    expect(spineJobCanUse({ capabilities: ['skeleton', 'standard_joints'] })).toBe(true);
    expect(spineJobCanUse({ capabilities: ['markers', 'standard_joints', 'captured_spine', 'deformable_spine'] })).toBe(true);
    expect(spineJobCanUse({ capabilities: ['skeleton'] })).toBe(false);
    expect(spineJobCanUse({ capabilities: ['markers'] })).toBe(false);
    expect(spineViewUseful({ kind: 'skeleton', joints: ['Hips'], capabilities: ['skeleton'] })).toBe(false);
    // A record from a server without capabilities keeps the old heuristics.
    expect(spineViewUseful({ kind: 'skeleton', joints: ['Hips'] })).toBe(true);
  });

  it('explain a take without spine data by what its capabilities allow', () => {
    const rigid = noSpineAdvice({ kind: 'skeleton', capabilities: ['skeleton', 'standard_joints'] });
    expect(rigid).toMatchObject({ title: 'No deformable spine yet', reconstruct: true, captured: false });
    const cmu = noSpineAdvice({ kind: 'skeleton', capabilities: ['skeleton', 'standard_joints', 'captured_spine', 'deformable_spine'] });
    expect(cmu).toMatchObject({ reconstruct: true, captured: true });
    const none = noSpineAdvice({ kind: 'skeleton', capabilities: ['skeleton'] });
    expect(none).toMatchObject({ title: 'No spine job can use this take', reconstruct: false, captured: false });
    expect(none.lines.join(' ')).toMatch(/known rigs/);
    expect(noSpineAdvice({ kind: 'markers', capabilities: ['markers'] }).lines.join(' ')).toMatch(/trunk markers/);
  });

  it('list the takes with spine data, without the one shown', () => {
    const takes = [
      { id: 1, capabilities: ['skeleton', 'spine_data', 'deformable_spine'] },
      { id: 2, capabilities: ['skeleton', 'captured_spine', 'deformable_spine'] },
      { id: 3, capabilities: ['skeleton', 'spine_data', 'deformable_spine'] },
    ];
    expect(takesWithSpine(takes, 3).map((t) => t.id)).toEqual([1]);
  });
});
