import { describe, expect, it } from 'vitest';
import { agreementInfo } from '../../src/ui/annotate/agreementTable.js';
import { markStatus } from '../../src/ui/annotate/notices.js';
import { splitHint } from '../../src/ui/annotate/segments.js';
import { IDLE } from '../../src/ui/marking.js';

describe('segments panel', () => {
  it('tells which frames the typed name will label', () => {
    expect(splitHint([], 30, 92)).toEqual({ text: 'The name goes to the new segment 0–30.', placeholder: 'Name for frames 0–30' });
    const segs = [{ id: 1, name: 'Phrase 1', start_frame: 0, end_frame: 92 }];
    expect(splitHint(segs, 60, 92).text).toBe('The name goes to the new segment 60–92.');
    expect(splitHint(segs, 0, 92)).toEqual({ text: '', placeholder: 'Phrase 2' });
  });
});

describe('agreement panel', () => {
  it('lists the annotators and the frame step', () => {
    expect(agreementInfo({ annotators: ['ana', 'ben'], frame_step: 5 })).toBe('2 annotators: ana, ben · every 5 frames');
    expect(agreementInfo({ annotators: ['ana'] })).toBe('1 annotator: ana');
    expect(agreementInfo({})).toBe('0 annotators');
  });
});

describe('mark status', () => {
  it('shows the marking phases only', () => {
    expect(markStatus({ phase: 'started', start: 30, end: null, anchor: 30 })).toEqual({ kind: 'started', start: 30 });
    expect(markStatus({ phase: 'dragging', start: 10, end: 21, anchor: 10 })).toEqual({ kind: 'dragging', text: 'Selecting frames 10–21' });
    expect(markStatus(IDLE)).toBeNull();
    expect(markStatus({ phase: 'span', start: 1, end: 2 })).toBeNull();
  });
});
