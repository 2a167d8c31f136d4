import { describe, expect, it } from 'vitest';
import { VideoLink, frameAtVideoTime, hasFootage, nudgeSync, offsetLabel, videoTime } from '../../src/ui/annotate/video.js';

describe('take frames and video time', () => {
  it('seeks the middle of the frame and reads every frame back, with offset and rate', () => {
    for (const sync of [{ offset_s: 0, rate: 1 }, { offset_s: 1.25, rate: 1 }, { offset_s: -0.4, rate: 0.5 }, { offset_s: 3, rate: 2.002 }]) {
      for (const fps of [24, 29.97, 30, 120]) {
        for (let f = 0; f < 3000; f += 13) expect(frameAtVideoTime(videoTime(f, fps, sync), fps, sync, 100000)).toBe(f);
      }
    }
    expect(videoTime(0, 30, { offset_s: 0.5, rate: 1 })).toBeCloseTo(0.5 + 1 / 60, 12);
    expect(videoTime(30, 30, { offset_s: 0, rate: 2 })).toBeCloseTo(2 + 1 / 30, 12);
  });
  it('clamps a video time outside the take to its first or last frame', () => {
    expect(frameAtVideoTime(-5, 30, { offset_s: 0, rate: 1 }, 100)).toBe(0);
    expect(frameAtVideoTime(50, 30, { offset_s: 0, rate: 1 }, 100)).toBe(99);
    expect(frameAtVideoTime(1.0, 30, { offset_s: 1.0, rate: 1 }, 100)).toBe(0);
  });
  it('says when a frame has no footage', () => {
    const sync = { offset_s: -1, rate: 1 }; // the video starts one second into the take
    expect(hasFootage(0, 30, sync, 10)).toBe(false);
    expect(hasFootage(30, 30, sync, 10)).toBe(true);
    expect(hasFootage(400, 30, sync, 10)).toBe(false);
  });
  it('nudges the offset by take frames and the rate within range', () => {
    expect(nudgeSync({ offset_s: 0, rate: 1 }, { frames: 1 }, 30)).toEqual({ offset_s: 0.033333333, rate: 1 });
    let sync = { offset_s: 0, rate: 1 };
    for (let i = 0; i < 3; i += 1) sync = nudgeSync(sync, { frames: 1 }, 30);
    expect(sync.offset_s).toBe(0.1); // three frames on the grid, no drift
    expect(nudgeSync({ offset_s: 0.01, rate: 1 }, { frames: 1 }, 30).offset_s).toBeCloseTo(0.01 + 1 / 30, 9);
    expect(nudgeSync({ offset_s: 0.5, rate: 2 }, { frames: -10 }, 20)).toEqual({ offset_s: -0.5, rate: 2 });
    expect(nudgeSync({ offset_s: 0, rate: 1 }, { rate: 0.001 }, 30)).toEqual({ offset_s: 0, rate: 1.001 });
    expect(nudgeSync({ offset_s: 0, rate: 0.3 }, { rate: -1 }, 30).rate).toBe(0.25);
    expect(offsetLabel({ offset_s: 0.5, rate: 1 }, 30)).toBe('+0.500 s (+15 frames)');
    expect(offsetLabel({ offset_s: -1 / 30, rate: 1 }, 30)).toBe('−0.033 s (−1 frame)');
  });
});

/** A stand-in for an HTMLVideoElement: the properties and events VideoLink uses. */
class FakeVideo extends EventTarget {
  constructor() {
    super();
    this.currentTime = 0;
    this.paused = true;
    this.ended = false;
    this.duration = 10;
    this.playbackRate = 1;
  }
  play() {
    this.paused = false;
    this.dispatchEvent(new Event('play'));
    return Promise.resolve();
  }
  pause() {
    this.paused = true;
    this.dispatchEvent(new Event('pause'));
  }
  finishSeek(playedOn = 0) {
    this.currentTime += playedOn;
    this.dispatchEvent(new Event('seeked'));
  }
}

describe('the video link', () => {
  const make = () => {
    const video = new FakeVideo();
    const calls = [];
    const link = new VideoLink(video, {
      fps: 30,
      frameCount: 300,
      sync: { offset_s: 0.5, rate: 1 },
      onScrub: (f) => calls.push(['scrub', f]),
      onPlay: () => calls.push(['play']),
      onPause: () => calls.push(['pause']),
    });
    return { video, calls, link };
  };
  it('seeks the video to the frame of the 3D view and does not take its own seek for a scrub', () => {
    const { video, calls, link } = make();
    link.followViewer(60, false);
    expect(video.currentTime).toBeCloseTo(0.5 + 60.5 / 30, 9);
    video.finishSeek();
    expect(calls).toEqual([]);
  });
  it('tells a user’s seek from a pending one of its own while paused', () => {
    const { video, calls, link } = make();
    link.followViewer(60, false); // our seek, not finished yet
    video.currentTime = 2.0; // the user drags the video's own bar meanwhile
    video.finishSeek();
    expect(calls).toEqual([['scrub', 45]]);
  });
  it('takes a seek the user makes for a scrub to the frame the video shows', () => {
    const { video, calls } = make();
    video.currentTime = 2.0;
    video.finishSeek();
    expect(calls).toEqual([['scrub', 45]]); // (2.0 - 0.5) * 30
  });
  it('plays along, corrects drift without pausing the 3D view, and tells the user’s play and pause apart', () => {
    const { video, calls, link } = make();
    link.followViewer(30, true, 2);
    expect(video.paused).toBe(false);
    expect(video.playbackRate).toBe(2);
    link.followViewer(90, true, 2); // 2 s of drift: a seek of ours while playing
    video.finishSeek(0.3); // the video played on before the seek ended
    expect(calls).toEqual([]);
    link.followViewer(91, false); // the 3D view paused: the video pauses, silently
    expect(video.paused).toBe(true);
    expect(calls).toEqual([]);
    video.play(); // the user's own play button
    video.pause();
    expect(calls).toEqual([['play'], ['pause']]);
    video.ended = true;
    video.dispatchEvent(new Event('pause')); // the footage ran out: the 3D view plays on
    expect(calls).toHaveLength(2);
    link.dispose();
    video.play();
    expect(calls).toHaveLength(2);
  });
});
