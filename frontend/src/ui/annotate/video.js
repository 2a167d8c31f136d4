/**
 * The take's reference video beside the 3D view (issue 21): the maths that maps take frames to
 * video time and back (pure), the panel (upload, offset and rate nudges) and the link that keeps
 * the video and the MotionViewer on the same frame both ways.
 *
 * Sync: take frame f shows at video time offset + rate * f / fps (offset_s and rate as the API
 * stores them). The video is sought to the middle of the frame's time, offset + rate * (f + 0.5)
 * / fps, so that rounding never lands on the neighbouring video frame; a video time t maps
 * back to the frame whose interval holds it, floor((t - offset) / rate * fps).
 */
import { el, setChildren } from '../dom.js';

/** The codec as people name it (the API gives the container's code). */
export const CODEC_NAMES = { avc1: 'H.264', avc3: 'H.264', av01: 'AV1', vp09: 'VP9', V_VP8: 'VP8', V_VP9: 'VP9', V_AV1: 'AV1' };

/** Video time (s) at which take frame `frame` is shown (its middle). */
export function videoTime(frame, fps, sync) {
  const rate = sync?.rate > 0 ? sync.rate : 1;
  return (sync?.offset_s ?? 0) + (rate * (frame + 0.5)) / (fps || 30);
}

/** The take frame shown at video time `t`, clamped to the take. */
export function frameAtVideoTime(t, fps, sync, frameCount) {
  const rate = sync?.rate > 0 ? sync.rate : 1;
  const f = Math.floor((((t - (sync?.offset_s ?? 0)) / rate) * (fps || 30)) + 1e-6);
  return Math.min(Math.max(f, 0), Math.max(frameCount - 1, 0));
}

/** Whether take frame `frame` falls inside the footage (a video of `duration` seconds). */
export function hasFootage(frame, fps, sync, duration) {
  const t = videoTime(frame, fps, sync);
  return t >= 0 && !(Number.isFinite(duration) && duration > 0 && t > duration);
}

/** The sync moved by `frames` take frames of offset and `rate` of rate, kept in range. */
export function nudgeSync(sync, { frames = 0, rate = 0 } = {}, fps = 30) {
  const r = Math.min(Math.max(Math.round(((sync?.rate ?? 1) + rate) * 10000) / 10000, 0.25), 4);
  const perSecond = fps || 30;
  let offset = sync?.offset_s ?? 0;
  if (frames) {
    // Counted in take frames: an offset on the frame grid stays exactly on it.
    const k = (offset * perSecond) / r;
    const base = Math.abs(k - Math.round(k)) < 1e-3 ? Math.round(k) : k;
    offset = ((base + frames) * r) / perSecond;
  }
  return { offset_s: Math.round(Math.min(Math.max(offset, -3600), 3600) * 1e9) / 1e9, rate: r };
}

/** "+0.500 s (15 frames at 30 fps)": the offset as the panel says it. */
export function offsetLabel(sync, fps) {
  const s = sync?.offset_s ?? 0;
  const frames = Math.round((s / (sync?.rate || 1)) * (fps || 30));
  const sign = s > 0 ? '+' : s < 0 ? '−' : '';
  const fsign = frames > 0 ? '+' : frames < 0 ? '−' : '';
  return `${sign}${Math.abs(s).toFixed(3)} s (${fsign}${Math.abs(frames)} frame${Math.abs(frames) === 1 ? '' : 's'})`;
}

/**
 * Draws the panel. `v`: {video: metadata|null, canUpload, busy, status}; `on`: upload(file),
 * nudge({frames, rate}), setOffset(seconds), setRate(rate), remove().
 * The <video> element is kept across redraws (its playback state lives in it).
 */
export function renderVideoPanel(root, v, fps, on) {
  const existing = root.querySelector('#an-video');
  const video = v.video;
  const player =
    video &&
    (existing && existing.dataset.src === video.url
      ? existing
      : el('video', { id: 'an-video', src: video.url, dataset: { src: video.url }, preload: 'auto', muted: true, playsinline: true, controls: true, 'aria-label': 'Reference video' }));
  if (player) player.muted = true;
  const upload = v.canUpload
    ? el(
        'label',
        { class: 'btn btn-small', id: 'video-upload-label', title: 'MP4 (H.264, AV1, VP9) or WebM (VP8, VP9, AV1); checked by content' },
        video ? 'Replace video…' : 'Upload video…',
        el('input', { type: 'file', id: 'video-file', class: 'sr-only', accept: 'video/mp4,video/webm,.mp4,.webm', onchange: (e) => {
          const file = e.target.files?.[0];
          e.target.value = '';
          if (file) on.upload(file);
        } }),
      )
    : null;
  const sync = video
    ? el(
        'div',
        { class: 'video-sync' },
        el('div', { class: 'video-sync-row' },
          el('span', { class: 'field-label', text: 'Offset' }),
          v.canUpload ? el('button', { type: 'button', class: 'btn btn-small', id: 'video-offset-back', title: 'Video one take frame earlier (Shift: 10)', text: '−1 f', onclick: (e) => on.nudge({ frames: e.shiftKey ? -10 : -1 }) }) : null,
          el('span', { class: 'video-offset', id: 'video-offset', text: offsetLabel(video, fps) }),
          v.canUpload ? el('button', { type: 'button', class: 'btn btn-small', id: 'video-offset-fwd', title: 'Video one take frame later (Shift: 10)', text: '+1 f', onclick: (e) => on.nudge({ frames: e.shiftKey ? 10 : 1 }) }) : null,
        ),
        el('div', { class: 'video-sync-row' },
          el('span', { class: 'field-label', text: 'Rate' }),
          v.canUpload
            ? el('input', { type: 'number', id: 'video-rate', step: '0.001', min: '0.25', max: '4', value: String(video.rate), 'aria-label': 'Video seconds per take second', onchange: (e) => on.setRate(Number(e.target.value)) })
            : el('span', { id: 'video-rate', text: String(video.rate) }),
          el('span', { class: 'muted', text: 'video s per take s' }),
        ),
        el('div', { class: 'muted video-meta', text: `${video.original_name || 'video'} · ${CODEC_NAMES[video.codec] ?? video.codec} · ${(video.size / 1e6).toFixed(1)} MB${video.duration_s ? ` · ${video.duration_s.toFixed(1)} s` : ''}` }),
      )
    : null;
  setChildren(
    root,
    el('div', { class: 'panel-head' }, el('h2', { id: 'video-title', text: 'Reference video' }), el('span', { class: 'spacer' }), upload),
    player ? el('div', { class: 'video-frame' }, player, el('div', { class: 'video-nofootage', id: 'video-nofootage', hidden: true, text: 'No footage at this frame' })) : el('p', { class: 'muted', id: 'video-none', text: v.canUpload ? 'No video for this take yet: upload the session footage to annotate beside it.' : 'No reference video for this take.' }),
    sync,
    el('div', { class: 'muted video-status', id: 'video-status', role: 'status', text: v.status ?? '' }),
  );
  return player;
}

/**
 * Keeps `video` and the viewer on one frame. The page calls followViewer(frame, playing, speed)
 * on each of the viewer's frames; a seek the user makes on the video (its controls) calls
 * onScrub(frame), its play and pause buttons onPlay() / onPause().
 */
export class VideoLink {
  constructor(video, { fps, frameCount, sync, onScrub, onPlay, onPause }) {
    this.video = video;
    this.fps = fps;
    this.frameCount = frameCount;
    this.sync = sync;
    // What this link asked of the video, so that its events are told from the user's.
    this.expect = null;
    this.expectAt = 0;
    this.ownPlay = false;
    this.ownPause = false;
    this.handlers = {
      seeked: () => {
        // One seeked ends every seek asked since the last (a new seek aborts the one before).
        // Ours lands where we asked; while playing, the video may have played on meanwhile.
        const pending = this.expect !== null && performance.now() - this.expectAt < 5000;
        const ours = pending && (Math.abs(video.currentTime - this.expect) < 0.004 || !video.paused);
        this.expect = null;
        if (!ours) onScrub(frameAtVideoTime(video.currentTime, this.fps, this.sync, this.frameCount));
      },
      play: () => {
        if (this.ownPlay) this.ownPlay = false;
        else onPlay();
      },
      pause: () => {
        if (this.ownPause) this.ownPause = false;
        else if (!video.ended) onPause();
      },
    };
    for (const [type, fn] of Object.entries(this.handlers)) video.addEventListener(type, fn);
  }

  setSync(sync) {
    this.sync = sync;
  }

  /** The video follows the viewer: plays along (drift above 0.15 s corrected) or seeks. */
  followViewer(frame, playing, speed = 1) {
    const v = this.video;
    const target = videoTime(frame, this.fps, this.sync);
    const inside = target >= 0 && !(v.duration > 0 && target > v.duration);
    if (playing && inside) {
      v.playbackRate = Math.min(Math.max(speed * (this.sync?.rate || 1), 0.0625), 16);
      if (Math.abs(v.currentTime - target) > 0.15) this.seek(target);
      if (v.paused) {
        this.ownPlay = true;
        v.play()?.catch(() => {
          this.ownPlay = false;
        });
      }
    } else {
      if (!v.paused) {
        this.ownPause = true;
        v.pause();
      }
      if (Math.abs(v.currentTime - target) > 0.002) this.seek(Math.max(target, 0));
    }
    return inside;
  }

  seek(t) {
    this.expect = t;
    this.expectAt = performance.now();
    this.video.currentTime = t;
  }

  dispose() {
    for (const [type, fn] of Object.entries(this.handlers)) this.video.removeEventListener(type, fn);
  }
}
