import { describe, expect, it } from 'vitest';
import { pickVideoTake, viewerTimeOfTakeFrame } from '../src/ui/viewerVideo.js';
import { frameAt, takeTime } from '../src/viewer/timing.js';

describe('the viewer page reference video', () => {
  it('plays the video of the first take that has one', () => {
    const takes = [{ id: 1 }, { id: 2 }, { id: 3 }];
    expect(pickVideoTake(takes, [null, { url: '/v/2' }, { url: '/v/3' }])).toEqual({ take: { id: 2 }, video: { url: '/v/2' } });
    expect(pickVideoTake(takes, [null, null, null])).toBeNull();
    expect(pickVideoTake(takes, [{}, null, { url: '/v/3' }]).take.id).toBe(3); // no url: no video
  });

  it("puts the viewer's clock where the take shows the video's frame, offset and rate applied", () => {
    for (const timing of [{ offset: 0, rate: 1 }, { offset: 0.5, rate: 1 }, { offset: -0.25, rate: 2 }]) {
      const actor = { fps: 30, frames: 120, timing };
      for (const frame of [0, 7, 57, 119]) {
        const t = viewerTimeOfTakeFrame(frame, actor);
        expect(frameAt(takeTime(t, timing), actor.frames, actor.fps)).toBe(frame);
      }
    }
    expect(viewerTimeOfTakeFrame(30, { fps: 30, frames: 60 })).toBeCloseTo(1.0, 12); // no timing yet
  });
});
