import { describe, expect, it } from 'vitest';
import { minimapModel, playheadLeft, rulerModel, timelineModel, zoomModel } from '../../src/ui/annotate/lanes.js';
import { initialState } from '../../src/ui/annotate/model.js';
import {
  MIN_SPAN,
  ZOOM_STEP,
  centreView,
  clampView,
  dragEdge,
  followFrame,
  fullView,
  inView,
  loopJump,
  neighbourAnnotation,
  scrollView,
  snapEdge,
  spanStyle,
  viewTicks,
  xToViewFrame,
  zoomView,
} from '../../src/ui/annotate/view.js';

// The 18-minute CMU take at 120 fps.
const LONG = 18 * 60 * 120;

describe('the timeline view window', () => {
  it('zooms about an anchor that stays where it was on the track', () => {
    const v = zoomView(fullView(1000), 1000, 2, 250);
    expect(v).toEqual({ start: 125, end: 625 });
    // the anchor's place: (250 - 0) / 1000 before, (250 - 125) / 500 after
    expect((250 - v.start) / (v.end - v.start)).toBeCloseTo(0.25, 12);
    const out = zoomView(v, 1000, 1 / 2, 250);
    expect(out).toEqual({ start: 0, end: 1000 });
  });
  it('reaches single frames on an 18-minute take in a few dozen steps, and no further', () => {
    let v = fullView(LONG);
    let steps = 0;
    while (v.end - v.start > MIN_SPAN && steps < 100) {
      v = zoomView(v, LONG, ZOOM_STEP, 60_000);
      steps += 1;
    }
    expect(steps).toBeLessThan(30);
    expect(v.end - v.start).toBe(MIN_SPAN);
    expect(v.start).toBeLessThanOrEqual(60_000);
    expect(v.end).toBeGreaterThan(60_000);
    // a further zoom stays at MIN_SPAN frames
    expect(zoomView(v, LONG, ZOOM_STEP, 60_000).end - zoomView(v, LONG, ZOOM_STEP, 60_000).start).toBe(MIN_SPAN);
    // at that zoom a pointer on a 800 px track lands on one frame per 100 px
    expect(xToViewFrame(0, 800, v, LONG)).toBe(Math.floor(v.start));
    expect(xToViewFrame(799, 800, v, LONG)).toBe(Math.floor(v.start + (799 / 800) * MIN_SPAN));
  });
  it('keeps the view inside the take when scrolling or centring', () => {
    const v = { start: 100, end: 200 };
    expect(scrollView(v, 1000, -500)).toEqual({ start: 0, end: 100 });
    expect(scrollView(v, 1000, 5000)).toEqual({ start: 900, end: 1000 });
    expect(centreView(v, 1000, 500)).toEqual({ start: 450, end: 550 });
    expect(clampView({ start: -5, end: 3 }, 1000)).toEqual({ start: 0, end: MIN_SPAN });
    expect(clampView({ start: 0, end: 50 }, 4)).toEqual({ start: 0, end: 4 });
  });
  it('pages along with the playhead and leaves a visible frame alone', () => {
    const v = { start: 100, end: 200 };
    expect(followFrame(v, 1000, 150)).toBe(v);
    expect(followFrame(v, 1000, 200)).toEqual({ start: 200, end: 300 });
    expect(followFrame(v, 1000, 40)).toEqual({ start: 0, end: 100 });
    expect(followFrame(v, 1000, 990)).toEqual({ start: 900, end: 1000 });
  });
  it('snaps a dragged edge to the nearest frame boundary and keeps one frame', () => {
    const v = { start: 100, end: 110 }; // 10 frames over 1000 px: 100 px a frame
    expect(snapEdge(349, 1000, v, 500)).toBe(103);
    expect(snapEdge(351, 1000, v, 500)).toBe(104);
    expect(snapEdge(-5000, 1000, fullView(500), 500)).toBe(0);
    expect(snapEdge(5000, 1000, fullView(500), 500)).toBe(500);
    const span = { start_frame: 10, end_frame: 20 };
    expect(dragEdge(span, 'start', 4, 100)).toEqual({ start_frame: 4, end_frame: 20 });
    expect(dragEdge(span, 'start', 25, 100)).toEqual({ start_frame: 19, end_frame: 20 });
    expect(dragEdge(span, 'end', 31, 100)).toEqual({ start_frame: 10, end_frame: 31 });
    expect(dragEdge(span, 'end', 2, 100)).toEqual({ start_frame: 10, end_frame: 11 });
    expect(dragEdge(span, 'end', 400, 100)).toEqual({ start_frame: 10, end_frame: 100 });
  });
  it('places spans in the view, clipped, and says which are in it', () => {
    const v = { start: 100, end: 200 };
    expect(spanStyle(125, 150, v)).toBe('left:25.000%;width:25.000%');
    expect(spanStyle(0, 150, v)).toBe('left:-1.000%;width:51.000%');
    expect(inView(0, 100, v)).toBe(false);
    expect(inView(0, 101, v)).toBe(true);
    expect(inView(200, 300, v)).toBe(false);
  });
  it('puts ruler ticks on round frames inside the view only', () => {
    expect(viewTicks({ start: 1003, end: 1013 }, 120).map((t) => t.frame)).toEqual([1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012]);
    expect(viewTicks({ start: 0, end: LONG }, 120, 12).map((t) => t.frame).slice(0, 3)).toEqual([0, 18000, 36000]);
    const ticks = rulerModel(LONG, 120, 12, { start: 1003, end: 1013 });
    expect(ticks[0]).toMatchObject({ frame: 1003, style: 'left:0%' });
  });
  it('hides the playhead outside the view and puts it mid-cell inside', () => {
    expect(playheadLeft(99, { start: 100, end: 110 })).toBeNull();
    expect(playheadLeft(110, { start: 100, end: 110 })).toBeNull();
    expect(playheadLeft(104, { start: 100, end: 110 })).toContain('* 0.45000');
  });
  it('finds the next and previous annotation from the playhead', () => {
    const anns = [
      { id: 1, start_frame: 50 },
      { id: 2, start_frame: 10 },
      { id: 3, start_frame: 90 },
    ];
    expect(neighbourAnnotation(anns, 10, 1).id).toBe(1);
    expect(neighbourAnnotation(anns, 50, -1).id).toBe(2);
    expect(neighbourAnnotation(anns, 90, 1)).toBeNull();
    expect(neighbourAnnotation(anns, 10, -1)).toBeNull();
  });
  it('loops back to the start at the end of the loop (or from outside it)', () => {
    const loop = { start: 20, end: 30 };
    expect(loopJump(loop, 25)).toBeNull();
    expect(loopJump(loop, 29)).toBeNull();
    expect(loopJump(loop, 30)).toBe(20);
    expect(loopJump(loop, 0)).toBe(20);
    expect(loopJump(null, 30)).toBeNull();
  });
});

describe('the timeline model in a zoomed view', () => {
  const state = () => {
    const s = initialState();
    Object.assign(s, { frameCount: 1000, fps: 100, me: { username: 'ann', roles: ['laban_expert'] }, canAnnotate: true, canSegment: true });
    s.annotations = [
      { id: 1, annotator: 'ann', take: 1, start_frame: 10, end_frame: 20, body_region: 'whole_body', space: 0.5, weight: 0, time: 0, flow: 0 },
      { id: 2, annotator: 'bob', take: 1, start_frame: 500, end_frame: 600, body_region: 'whole_body', space: 0, weight: 0, time: 0, flow: 0 },
    ];
    s.segments = [{ id: 7, name: 'Phrase 1', start_frame: 0, end_frame: 400, created_by: 'ann' }];
    return s;
  };
  it('draws what is in the view, with edge handles only on what the user may change', () => {
    const s = state();
    s.view = { start: 0, end: 100 };
    const m = timelineModel(s, 0);
    const blocks = m.regions[0].blocks;
    expect(blocks.find((b) => b.id === 1)).toMatchObject({ visible: true, editable: true, style: expect.stringContaining('left:10.000%;width:10.000%') });
    expect(blocks.find((b) => b.id === 2)).toMatchObject({ visible: false, editable: false });
    expect(m.segments[0]).toMatchObject({ editable: true, visible: true });
    expect(m.zoom).toMatchObject({ zoomed: true, first: 0, last: 99 });
    expect(m.minimap.window).toBe('left:0.000%;width:10.000%');
  });
  it('draws a dragged edge where the pointer left it before the server answers', () => {
    const s = state();
    s.edgeDrag = { kind: 'annotation', id: 1, edge: 'end', span: { start_frame: 10, end_frame: 40 } };
    const b = timelineModel(s, 0).regions[0].blocks.find((x) => x.id === 1);
    expect(b.style).toContain('left:1.000%;width:3.000%');
  });
  it('marks the loop on the ruler and the looped segment', () => {
    const s = state();
    s.loop = { start: 0, end: 400 };
    const m = timelineModel(s, 0);
    expect(m.loop).toMatchObject({ label: 'Loop 0–400', style: 'left:0.000%;width:40.000%' });
    expect(m.segments[0].looped).toBe(true);
  });
  it('says what the zoom shows', () => {
    expect(zoomModel(fullView(1000), 1000).label).toBe('whole take (1000 frames)');
    expect(zoomModel({ start: 100.5, end: 108.5 }, 1000).label).toBe('frames 100–108 of 1000 (8.0 in view)');
    expect(minimapModel(state(), fullView(1000)).marks).toHaveLength(2);
  });
});
