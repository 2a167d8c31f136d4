import { describe, expect, it } from 'vitest';
import { panelLock, panelName } from '../src/ui/panels.js';

const expert = { username: 'ann', roles: ['laban_expert'] };
const closed = { id: 2, name: 'Wave', takes: [4], experts: ['ann', 'bob'], is_open: false, created_at: '2026-12-17T10:00:00Z', closed_at: '2026-12-17T12:00:00Z' };
const mine = (id, extra = {}) => ({ id, annotator: 'ann', panel: 2, created_at: '2026-12-17T11:00:00Z', ...extra });

describe('panel locks on the annotate page', () => {
  it('freezes an expert’s annotations made under a closed panel and refuses new ones', () => {
    const lock = panelLock({ panels: [closed], takeId: '4', me: expert, annotations: [mine(1), { id: 9, annotator: 'bob', panel: 2 }] });
    expect(lock.blocked).toBe(closed);
    expect([...lock.frozen.keys()]).toEqual([1]); // bob's are not ann's to edit anyway
  });

  it('lets the expert add annotations while another panel of theirs on the take is open', () => {
    const open = { id: 3, name: 'Round 2', takes: [4], experts: ['ann'], is_open: true, created_at: '2026-12-17T13:00:00Z', closed_at: null };
    const lock = panelLock({ panels: [closed, open], takeId: 4, me: expert, annotations: [mine(1), mine(5, { panel: 3, created_at: '2026-12-17T14:00:00Z' })] });
    expect(lock.blocked).toBeNull();
    expect([...lock.frozen.keys()]).toEqual([1]);
  });

  it('freezes an annotation made during a closed panel it does not carry (two panels), not later ones', () => {
    const lock = panelLock({ panels: [closed], takeId: 4, me: expert, annotations: [mine(1, { panel: null }), mine(7, { panel: null, created_at: '2026-12-18T09:00:00Z' })] });
    expect([...lock.frozen.keys()]).toEqual([1]);
  });

  it('locks nothing for admins, other takes or panels the user does not sit on', () => {
    expect(panelLock({ panels: [closed], takeId: 4, me: { username: 'root', roles: ['admin'] }, annotations: [] }).blocked).toBeNull();
    expect(panelLock({ panels: [closed], takeId: 5, me: expert, annotations: [] }).blocked).toBeNull();
    expect(panelLock({ panels: [closed], takeId: 4, me: { username: 'cy', roles: ['laban_expert'] }, annotations: [] }).blocked).toBeNull();
  });

  it('names a closed panel with its close time', () => {
    expect(panelName(closed)).toBe('Panel “Wave” (closed 2026-12-17 12:00 UTC)');
  });
});
